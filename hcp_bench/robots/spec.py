"""`RobotSpec`: one robot, as simulator-free data.

A spec names the robot's type and holds every randomised parameter: segment lengths, and per
actuated joint (in chain order) damping, dry friction and armature, plus a mass scale per link.
It is validated on construction and round-trips through JSON.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

from hcp_bench.robots.ranges import FAMILY_DYNAMICS
from hcp_bench.robots.types import RobotType, robot_type

PER_JOINT_FIELDS = ("damping", "friction", "armature")


@dataclass(frozen=True)
class RobotSpec:
    """A robot of the hcp-bench families. Raises `ValueError` on any invalid value."""

    robot_id: str
    """Stable identifier, e.g. `E-test-0042`; run directories and leaderboards name robots by it."""
    family: str
    """`manipulator` or `hopper`."""
    robot_type: str
    """`A`..`J`, `fetch_like` or `hopper`."""
    link_lengths: Mapping[str, float]
    """Segment name -> length in metres (empty for `fetch_like`, whose lengths are nominal)."""
    damping: tuple[float, ...]
    """Viscous damping per actuated joint, N m s / rad."""
    friction: tuple[float, ...]
    """Dry (Coulomb) friction per actuated joint, N m."""
    armature: tuple[float, ...]
    """Armature (reflected rotor inertia) per actuated joint, kg m^2."""
    mass_scale: Mapping[str, float]
    """Link name -> factor on the link's default mass and inertia."""

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "link_lengths", MappingProxyType({k: float(v) for k, v in dict(self.link_lengths).items()}))
        set_(self, "mass_scale", MappingProxyType({k: float(v) for k, v in dict(self.mass_scale).items()}))
        for name in PER_JOINT_FIELDS:
            set_(self, name, tuple(float(v) for v in getattr(self, name)))
        self._validate()

    @property
    def type(self) -> RobotType:
        return robot_type(self.robot_type)

    @property
    def dof(self) -> int:
        return self.type.dof

    @property
    def actuated_joints(self) -> tuple[str, ...]:
        return self.type.actuated_joints

    @property
    def torque_limits(self) -> tuple[float, ...]:
        return self.type.torque_limits

    def _validate(self) -> None:
        if not isinstance(self.robot_id, str) or not self.robot_id:
            raise ValueError(f"robot_id: expected a non-empty string, got {self.robot_id!r}")
        kind = robot_type(self.robot_type)
        if self.family != kind.family:
            raise ValueError(
                f"family: {self.family!r} does not match robot type {self.robot_type!r} (allowed: {kind.family!r})"
            )
        _check_names("link_lengths", self.link_lengths, tuple(kind.length_ranges))
        for name, value in self.link_lengths.items():
            allowed = kind.length_ranges[name]
            if not allowed.contains(value):
                raise ValueError(f"link_lengths[{name!r}]: {value!r} m is outside the allowed range {allowed}")
        dynamics = FAMILY_DYNAMICS[kind.family]
        for name in PER_JOINT_FIELDS:
            values = getattr(self, name)
            if len(values) != kind.dof:
                raise ValueError(
                    f"{name}: expected {kind.dof} values (one per actuated joint of type "
                    f"{kind.name}), got {len(values)}"
                )
            allowed = dynamics.allowed(name)
            for joint, value in zip(kind.actuated_joints, values):
                if not allowed.contains(value):
                    raise ValueError(f"{name}[{joint}]: {value!r} is outside the allowed range {allowed}")
        _check_names("mass_scale", self.mass_scale, kind.mass_links)
        for link, value in self.mass_scale.items():
            if not dynamics.mass_scale.contains(value):
                raise ValueError(f"mass_scale[{link!r}]: {value!r} is outside the allowed range {dynamics.mass_scale}")

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-ready data; `RobotSpec.from_dict` reverses it exactly."""
        return {
            "robot_id": self.robot_id,
            "family": self.family,
            "robot_type": self.robot_type,
            "link_lengths": dict(self.link_lengths),
            "damping": list(self.damping),
            "friction": list(self.friction),
            "armature": list(self.armature),
            "mass_scale": dict(self.mass_scale),
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> RobotSpec:
        expected = {"robot_id", "family", "robot_type", "link_lengths", *PER_JOINT_FIELDS, "mass_scale"}
        missing = expected - set(data)
        unknown = set(data) - expected
        if missing or unknown:
            raise ValueError(f"robot spec: missing fields {sorted(missing)}, unknown fields {sorted(unknown)}")
        return cls(**{key: data[key] for key in expected})

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), sort_keys=True)

    @classmethod
    def from_json(cls, text: str) -> RobotSpec:
        return cls.from_dict(json.loads(text))

    def __hash__(self) -> int:
        return hash(self.to_json())

    def __reduce__(self):
        """Pickles (and deep-copies) through `to_dict`: the read-only mappings cannot be pickled,
        and Gymnasium copies an env's spec, process pools and Ray send specs to workers."""
        return (RobotSpec.from_dict, (self.to_dict(),))


def _check_names(field: str, values: Mapping[str, float], expected: tuple[str, ...]) -> None:
    if set(values) != set(expected):
        raise ValueError(f"{field}: expected the names {list(expected)}, got {sorted(values)}")
