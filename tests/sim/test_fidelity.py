"""Joint accelerations under `LoadedRobot.step` match the rigid-body model (issue 10's measurement).

One 2 ms step from random moving states, against Pinocchio's ABA with armature, viscous
damping and sliding friction (`hcp_bench.sim.fidelity`). Targets: median 2 %, p90 5 %, both
without friction and with the robots' real friction and damping. CI runs 2 test robots of
each of five types; `pytest -m slow` runs the issue's 30.
"""

import pytest

from hcp_bench.robots.bank import load_bank
from hcp_bench.sim.fidelity import acceleration_errors, summary, without_friction

TYPES = ("A", "E", "I", "J", "fetch_like")
MEDIAN_TARGET, P90_TARGET = 0.02, 0.05


def _robots(per_type):
    bank = load_bank()
    return [spec for kind in TYPES for spec in bank.group(f"{kind}/test")[:per_type]]


def _check(specs):
    figures = summary(acceleration_errors(specs))
    assert figures["samples"] >= 4 * len(specs)  # few samples are left out as stopping
    assert figures["median"] <= MEDIAN_TARGET, figures
    assert figures["p90"] <= P90_TARGET, figures
    return figures


@pytest.mark.parametrize("case", ["without friction", "real friction and damping"])
def test_accelerations_match_the_rigid_body_model(case):
    specs = _robots(2)
    _check([without_friction(spec) for spec in specs] if case == "without friction" else specs)


def test_without_friction_keeps_armature_and_masses():
    spec = _robots(1)[0]
    plain = without_friction(spec)
    assert plain.friction == (0.0,) * spec.dof and set(plain.damping) == {0.01}
    assert plain.armature == spec.armature and plain.mass_scale == spec.mass_scale


@pytest.mark.slow
@pytest.mark.parametrize("case", ["without friction", "real friction and damping"])
def test_accelerations_match_the_rigid_body_model_on_30_robots(case):
    specs = _robots(6)
    figures = _check([without_friction(spec) for spec in specs] if case == "without friction" else specs)
    print(case, figures)
