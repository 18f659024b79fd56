"""The documented parameter ranges of the robot families (reference sections 1 and 2).

Each range is used three ways: sampling draws from it, `RobotSpec` validation checks against
its *allowed* bounds, and the dynamics encoding scales by it.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Range:
    """A closed interval [low, high] of a physical quantity."""

    low: float
    high: float

    def contains(self, value: float, tolerance: float = 1e-9) -> bool:
        return self.low - tolerance <= value <= self.high + tolerance

    def scale(self, value: float) -> float:
        """Maps `low` to 0 and `high` to 1 (linearly beyond them)."""
        return (value - self.low) / (self.high - self.low)

    def __str__(self) -> str:
        return f"[{self.low:g}, {self.high:g}]"


@dataclass(frozen=True)
class DynamicsRanges:
    """Ranges of the per-joint and per-link dynamics of one robot family.

    `sampled` ranges are what training robots are drawn from (and what the dynamics encoding
    scales by); `allowed` ranges are what a valid `RobotSpec` may hold, wider where a study
    goes beyond training (the damping stress test reaches 50).
    """

    damping: Range
    friction: Range
    armature: Range
    mass_scale: Range
    allowed_damping: Range

    def allowed(self, field: str) -> Range:
        return self.allowed_damping if field == "damping" else getattr(self, field)


MANIPULATOR_DYNAMICS = DynamicsRanges(
    damping=Range(0.01, 30.0),
    friction=Range(0.0, 10.0),
    armature=Range(0.01, 4.0),
    mass_scale=Range(0.25, 4.0),
    allowed_damping=Range(0.01, 50.0),
)

HOPPER_DYNAMICS = DynamicsRanges(
    damping=Range(0.01, 5.0),
    friction=Range(0.0, 2.0),
    armature=Range(0.1, 2.0),
    mass_scale=Range(0.25, 2.0),
    allowed_damping=Range(0.01, 5.0),
)

FAMILY_DYNAMICS = {"manipulator": MANIPULATOR_DYNAMICS, "hopper": HOPPER_DYNAMICS}


def _around(nominal: float, delta: float) -> Range:
    return Range(round(nominal - delta, 6), round(nominal + delta, 6))


# Manipulator segment lengths (SEED Table 2): nominal +- delta, metres.
MANIPULATOR_NOMINAL_LENGTHS = {
    "l0": 0.290,
    "l1_1": 0.119,
    "l1_2": 0.140,
    "l2": 0.263,
    "l3_1": 0.120,
    "l3_2": 0.127,
    "l4": 0.275,
    "l5_1": 0.096,
    "l5_2": 0.076,
    "l6": 0.049,
}
_MANIPULATOR_LENGTH_DELTAS = {
    "l0": 0.10,
    "l1_1": 0.05,
    "l1_2": 0.07,
    "l2": 0.12,
    "l3_1": 0.06,
    "l3_2": 0.06,
    "l4": 0.12,
    "l5_1": 0.04,
    "l5_2": 0.03,
    "l6": 0.02,
}
MANIPULATOR_LENGTHS = {
    name: _around(nominal, _MANIPULATOR_LENGTH_DELTAS[name]) for name, nominal in MANIPULATOR_NOMINAL_LENGTHS.items()
}

# Type J keeps these stubs at a fixed 0.02 m (its collinear offsets are collapsed).
COLLAPSED_STUB_LENGTH = 0.02
COLLAPSED_SEGMENTS = ("l1_1", "l3_1", "l5_1")

# Hopper segment lengths (SEED Table 5), metres.
HOPPER_NOMINAL_LENGTHS = {"torso": 0.40, "thigh": 0.45, "leg": 0.50, "foot": 0.39}
HOPPER_LENGTHS = {
    "torso": _around(0.40, 0.10),
    "thigh": _around(0.45, 0.10),
    "leg": _around(0.50, 0.15),
    "foot": _around(0.39, 0.10),
}
