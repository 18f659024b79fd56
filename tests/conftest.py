import dataclasses

import pybullet
import pytest

from hcp_bench.robots.bank import load_bank
from hcp_bench.robots.ranges import MANIPULATOR_NOMINAL_LENGTHS
from hcp_bench.robots.spec import RobotSpec
from hcp_bench.robots.types import robot_type
from hcp_bench.sim import PhysicsSettings, connect


@pytest.fixture(scope="session")
def bank():
    return load_bank()


@pytest.fixture
def client():
    client_id = connect(PhysicsSettings())
    yield client_id
    pybullet.disconnect(client_id)


def nominal_spec(kind: str = "I", **changes) -> RobotSpec:
    """A robot of `kind` with nominal lengths, light damping, no friction, small armature."""
    t = robot_type(kind)
    lengths = {name: (r.low + r.high) / 2 for name, r in t.length_ranges.items()}
    if kind not in ("J", "fetch_like", "hopper"):
        assert lengths == pytest.approx(MANIPULATOR_NOMINAL_LENGTHS)
    low_armature = 0.1 if t.family == "hopper" else 0.01
    spec = RobotSpec(
        robot_id=f"test-{kind}",
        family=t.family,
        robot_type=kind,
        link_lengths=lengths,
        damping=[0.01] * t.dof,
        friction=[0.0] * t.dof,
        armature=[low_armature] * t.dof,
        mass_scale={link: 1.0 for link in t.mass_links},
    )
    return dataclasses.replace(spec, **changes)
