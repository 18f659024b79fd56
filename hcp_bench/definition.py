"""The numbers that define the benchmark, in one place (reference sections 1-4).

A leaderboard row means what these numbers say: a change to one of them is another benchmark
(a new env version), so the tests pin each. The task numbers live here and the envs import
them; the robot families' dynamics ranges live in `robots.ranges` (sampling, validation and the
dynamics vector use them) and the episode lengths in `envs.registration` (the registered time
limits). The rest are read where they live only when `definition_rows` runs, because their
modules load PyBullet or sit above the envs: the control periods (`sim.settings.PhysicsSettings`,
which owns the 2 ms step, and the hopper env's), the hopper's test length and the test protocol
(`runner`), and the leaderboard's bootstrap (`leaderboard.build.iqm_interval`, its resamples and
default seed). So importing this module loads neither PyBullet nor torch; rendering the table
(`definition_table`, Markdown for the docs) loads PyBullet.
"""

from __future__ import annotations

import inspect
from typing import NamedTuple

import numpy as np

from hcp_bench.benchmark_version import BENCHMARK_VERSION as _BENCHMARK_VERSION
from hcp_bench.envs.registration import EPISODE_STEPS, HOPPER_EPISODE_STEPS
from hcp_bench.robots.ranges import FAMILY_DYNAMICS

BENCHMARK_VERSION = _BENCHMARK_VERSION
"""The benchmark's version (`hcp_bench.benchmark_version`), here beside what it versions."""

# -- the manipulator tasks (reference 2) ---------------------------------------------------------
SUCCESS_DISTANCE = 0.02
"""m: success, and the reward's sign, is the point of interest within this distance of the goal."""
ACTION_PENALTY = 0.1
"""beta of the reward `sgn(eps - |poi - goal|) - beta |a|^2`, over the robot's real action entries."""
OBSERVATION_NOISE = 0.02
"""rad and rad/s: U[-this, this] added to each joint angle and velocity of the observation only."""

START_BOX = (np.array([0.3, -0.2, 0.5]), np.array([0.6, 0.2, 0.7]))
"""m, (low, high): the reacher's start end-effector position, reached by inverse kinematics."""
GOAL_BOX = (np.array([0.3, -0.3, -0.1]), np.array([0.6, 0.3, 0.3]))
"""m, (low, high): the reacher's goal, each axis drawn independently."""

TABLE_CENTRE = np.array([0.6, 0.0])
"""m: x, y of the peg-insertion hole's centre (the fixed hole)."""
TABLE_TOP = 0.05
"""m: height of the table top."""
HOLE_SIZE = 0.04
"""m: side of the square hole."""
HOLE_DEPTH = 0.10
"""m: depth of the hole."""
TARGET_DEPTH = 0.05
"""m: the peg's goal below the table top (success needs the peg more than 0.03 m in)."""
RANDOM_HOLE_RANGE = 0.1
"""m: half-width of the cube, centred on the fixed position, that the random hole moves in."""

FAMILIES = ("manipulator", "hopper")
DYNAMICS_QUANTITIES = {"damping": "N m s/rad", "friction": "N m", "armature": "kg m²", "mass_scale": "x default"}
"""The dynamics the families' robots differ in, with their units."""


class DefinitionRow(NamedTuple):
    """One line of the definition: what it is, its value as the docs print it, and where it lives."""

    quantity: str
    value: str
    source: str


def definition_rows() -> list[DefinitionRow]:
    """Every number that defines the benchmark, read from the module that uses it."""
    from hcp_bench.envs.hopper import HopperEnv
    from hcp_bench.leaderboard.build import BOOTSTRAP_RESAMPLES, iqm_interval
    from hcp_bench.runner.evaluation import HOPPER_TEST_STEPS
    from hcp_bench.runner.plan import PROTOCOLS
    from hcp_bench.sim.settings import PhysicsSettings

    manipulator, hopper = PhysicsSettings(), HopperEnv.default_physics
    paper = PROTOCOLS["paper"]
    seed = inspect.signature(iqm_interval).parameters["seed"].default
    here = "hcp_bench.definition"
    rows = [
        DefinitionRow("control rate, manipulators", _rate(manipulator), "hcp_bench.sim.settings.PhysicsSettings"),
        DefinitionRow("control rate, hopper", _rate(hopper), "hcp_bench.envs.hopper.HopperEnv.default_physics"),
        DefinitionRow(
            "episode length, manipulators", f"{EPISODE_STEPS} steps", "hcp_bench.envs.registration.EPISODE_STEPS"
        ),
        DefinitionRow(
            "episode length, hopper",
            f"{HOPPER_EPISODE_STEPS} steps (training), {HOPPER_TEST_STEPS} steps (test)",
            "hcp_bench.envs.registration.HOPPER_EPISODE_STEPS, hcp_bench.runner.evaluation.HOPPER_TEST_STEPS",
        ),
        DefinitionRow("success distance", f"{SUCCESS_DISTANCE:g} m", f"{here}.SUCCESS_DISTANCE"),
        DefinitionRow("action penalty beta", f"{ACTION_PENALTY:g}", f"{here}.ACTION_PENALTY"),
        DefinitionRow(
            "observation noise",
            f"U[{-OBSERVATION_NOISE:g}, {OBSERVATION_NOISE:g}] on each joint angle and velocity",
            f"{here}.OBSERVATION_NOISE",
        ),
        DefinitionRow("reacher start box", _box(START_BOX), f"{here}.START_BOX"),
        DefinitionRow("reacher goal box", _box(GOAL_BOX) + ", each axis independent", f"{here}.GOAL_BOX"),
        DefinitionRow(
            "peg hole",
            f"{HOLE_SIZE:g} x {HOLE_SIZE:g} x {HOLE_DEPTH:g} m at x {TABLE_CENTRE[0]:g}, y {TABLE_CENTRE[1]:g}, "
            f"table top z {TABLE_TOP:g}; goal {TARGET_DEPTH:g} m below the top",
            f"{here}.HOLE_SIZE, HOLE_DEPTH, TABLE_CENTRE, TABLE_TOP, TARGET_DEPTH",
        ),
        DefinitionRow(
            "random hole box",
            f"+-{RANDOM_HOLE_RANGE:g} m on each axis around the fixed hole",
            f"{here}.RANDOM_HOLE_RANGE",
        ),
    ]
    for family in FAMILIES:
        ranges = FAMILY_DYNAMICS[family]
        for quantity, unit in DYNAMICS_QUANTITIES.items():
            rows.append(
                DefinitionRow(
                    f"{quantity.replace('_', ' ')}, {family}",
                    f"{getattr(ranges, quantity)} {unit}",
                    f"hcp_bench.robots.ranges.FAMILY_DYNAMICS[{family!r}].{quantity}",
                )
            )
    rows += [
        DefinitionRow(
            "test protocol",
            f"{paper.test_trials} trials x {paper.test_robots} robots",
            "hcp_bench.runner.plan.PROTOCOLS['paper']",
        ),
        DefinitionRow(
            "bootstrap", f"{BOOTSTRAP_RESAMPLES} resamples, seed {seed}", "hcp_bench.leaderboard.build.iqm_interval"
        ),
    ]
    return rows


def definition_table() -> str:
    """The definition as a Markdown table (quantity, value, where it lives), for the docs."""
    lines = ["| quantity | value | where it lives |", "|---|---|---|"]
    lines += [f"| {row.quantity} | {row.value} | `{row.source}` |" for row in definition_rows()]
    return "\n".join(lines) + "\n"


def _rate(physics) -> str:
    return f"{1.0 / physics.control_period:g} Hz ({physics.substeps} x {physics.time_step * 1000:g} ms)"


def _box(box: tuple[np.ndarray, np.ndarray]) -> str:
    return ", ".join(f"{axis} [{low:g}, {high:g}]" for axis, low, high in zip("xyz", *box))
