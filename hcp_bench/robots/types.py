"""The robot types: which joints each manipulator type keeps, and the hopper.

Type letters follow the reference (section 1): A-I are the nine training types of the paper,
J and `fetch_like` are never trained and serve zero-shot tests. A removed joint becomes a
fixed joint at angle 0.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

from hcp_bench.robots.ranges import (
    COLLAPSED_SEGMENTS,
    COLLAPSED_STUB_LENGTH,
    HOPPER_LENGTHS,
    MANIPULATOR_LENGTHS,
    Range,
)

MANIPULATOR_JOINTS = ("j0", "j1", "j2", "j3", "j4", "j5", "j6")
MANIPULATOR_LINKS = ("l0", "l1", "l2", "l3", "l4", "l5", "l6")
HOPPER_JOINTS = ("thigh_joint", "leg_joint", "foot_joint")
HOPPER_LINKS = ("torso", "thigh", "leg", "foot")

SAWYER_TORQUE_LIMITS = dict(zip(MANIPULATOR_JOINTS, (80.0, 80.0, 40.0, 40.0, 9.0, 9.0, 9.0)))
FETCH_TORQUE_LIMITS = dict(zip(MANIPULATOR_JOINTS, (33.82, 131.76, 76.94, 66.18, 29.35, 25.7, 7.36)))
HOPPER_TORQUE_LIMIT = 200.0  # Gym's gear 200 on a control range of [-1, 1]

MAX_JOINTS = 7  # encodings and observations pad to this many actuated joints


@dataclass(frozen=True)
class RobotType:
    """One robot type: its family, joints, length parameters and template."""

    name: str
    family: str
    """`manipulator` or `hopper`."""
    actuated_joints: tuple[str, ...]
    """Names of the actuated joints in chain order."""
    torque_limits: tuple[float, ...]
    """N m, per actuated joint."""
    length_ranges: Mapping[str, Range]
    """Segment name -> the range its length is sampled from (a point range if fixed)."""
    mass_links: tuple[str, ...]
    """Links whose mass (and inertia) a spec scales."""
    template: str
    """File name of the xacro template under `robots_urdf/`."""
    trained: bool
    """Whether the paper trains on this type (A-I); J and fetch_like are zero-shot only."""
    description: str
    template_arguments: Mapping[str, str] = field(default_factory=dict)
    """Fixed xacro arguments of this type (the arm variant, collapsed offsets)."""

    @property
    def dof(self) -> int:
        return len(self.actuated_joints)


def _manipulator(name: str, removed: tuple[str, ...], description: str, **kwargs) -> RobotType:
    actuated = tuple(j for j in MANIPULATOR_JOINTS if j not in removed)
    return RobotType(
        name=name,
        family="manipulator",
        actuated_joints=actuated,
        torque_limits=tuple(SAWYER_TORQUE_LIMITS[j] for j in actuated),
        length_ranges=MappingProxyType(dict(kwargs.pop("length_ranges", MANIPULATOR_LENGTHS))),
        mass_links=MANIPULATOR_LINKS,
        template="manipulator.urdf.xacro",
        trained=kwargs.pop("trained", True),
        description=description,
        template_arguments=MappingProxyType(dict(kwargs.pop("template_arguments", {"arm": "sawyer"}))),
    )


_J_LENGTHS = {
    name: Range(COLLAPSED_STUB_LENGTH, COLLAPSED_STUB_LENGTH) if name in COLLAPSED_SEGMENTS else r
    for name, r in MANIPULATOR_LENGTHS.items()
}

ROBOT_TYPES: Mapping[str, RobotType] = MappingProxyType(
    {
        t.name: t
        for t in (
            _manipulator("A", ("j2", "j4"), "5 DOF: no upper-arm roll, no forearm roll"),
            _manipulator("B", ("j2", "j6"), "5 DOF: no upper-arm roll, no wrist roll"),
            _manipulator("C", ("j4", "j6"), "5 DOF: no forearm roll, no wrist roll"),
            _manipulator("D", ("j4", "j5"), "5 DOF: no forearm roll, no wrist pitch"),
            _manipulator("E", ("j2",), "6 DOF: no upper-arm roll"),
            _manipulator("F", ("j1",), "6 DOF: no shoulder pitch"),
            _manipulator("G", ("j4",), "6 DOF: no forearm roll"),
            _manipulator("H", ("j5",), "6 DOF: no wrist pitch"),
            _manipulator("I", (), "7 DOF: the full Sawyer-like arm"),
            _manipulator(
                "J",
                ("j2", "j4"),
                "5 DOF, never trained: type A's joints with the collinear offsets collapsed",
                length_ranges=_J_LENGTHS,
                trained=False,
                template_arguments={"arm": "sawyer", "collapsed": "true"},
            ),
            RobotType(
                name="fetch_like",
                family="manipulator",
                actuated_joints=MANIPULATOR_JOINTS,
                torque_limits=tuple(FETCH_TORQUE_LIMITS.values()),
                length_ranges=MappingProxyType({}),
                mass_links=MANIPULATOR_LINKS,
                template="manipulator.urdf.xacro",
                trained=False,
                description="7 DOF, never trained: a Fetch-like arm with nominal dimensions",
                template_arguments=MappingProxyType({"arm": "fetch_like"}),
            ),
            RobotType(
                name="hopper",
                family="hopper",
                actuated_joints=HOPPER_JOINTS,
                torque_limits=(HOPPER_TORQUE_LIMIT,) * len(HOPPER_JOINTS),
                length_ranges=MappingProxyType(dict(HOPPER_LENGTHS)),
                mass_links=HOPPER_LINKS,
                template="hopper.urdf.xacro",
                trained=True,
                description="planar hopper with Gym's geometry, randomised lengths and dynamics",
            ),
        )
    }
)

TRAINING_TYPES = tuple(name for name in "ABCDEFGHI")
MANIPULATOR_TYPES = tuple(name for name, t in ROBOT_TYPES.items() if t.family == "manipulator")


def robot_type(name: str) -> RobotType:
    """The `RobotType` called `name`; a `ValueError` lists the known types otherwise."""
    try:
        return ROBOT_TYPES[name]
    except KeyError:
        known = ", ".join(ROBOT_TYPES)
        raise ValueError(f"unknown robot type {name!r}; known types: {known}") from None
