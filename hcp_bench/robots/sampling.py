"""Sampling random robots of a type with the distributions of the reference.

Damping, armature and mass scale are bimodal where their range spans 1 (half the draws below 1,
half above, as the authors' generator does), friction is uniform, segment lengths are uniform in
their ranges. Values are floored to 1e-6 so that a spec is exactly what its JSON says.
"""

from __future__ import annotations

import math

import numpy as np

from hcp_bench.robots.ranges import FAMILY_DYNAMICS, Range
from hcp_bench.robots.spec import RobotSpec
from hcp_bench.robots.types import robot_type

RESOLUTION = 1e-6


def sample_robots(
    robot_type_name: str,
    n: int,
    seed: int,
    *,
    id_prefix: str | None = None,
    vary_lengths: bool = True,
    damping: Range | None = None,
) -> list[RobotSpec]:
    """Draws `n` robots of one type; the same arguments always give the same robots.

    `id_prefix` names them `PREFIX-0000`, `PREFIX-0001`, ... (default `TYPE-sSEED`).
    `vary_lengths=False` keeps nominal lengths (dynamics-only studies); `damping` overrides the
    damping range (the damping stress test).
    """
    kind = robot_type(robot_type_name)
    if n < 0:
        raise ValueError(f"n: expected a count >= 0, got {n}")
    rng = np.random.default_rng(seed)
    dynamics = FAMILY_DYNAMICS[kind.family]
    damping = damping or dynamics.damping
    prefix = id_prefix or f"{kind.name}-s{seed}"
    robots = []
    for index in range(n):
        lengths = {
            name: _draw_uniform(rng, r) if vary_lengths else _nominal(r) for name, r in kind.length_ranges.items()
        }
        robots.append(
            RobotSpec(
                robot_id=f"{prefix}-{index:04d}",
                family=kind.family,
                robot_type=kind.name,
                link_lengths=lengths,
                damping=[_draw_bimodal(rng, damping) for _ in range(kind.dof)],
                friction=[_draw_uniform(rng, dynamics.friction) for _ in range(kind.dof)],
                armature=[_draw_bimodal(rng, dynamics.armature) for _ in range(kind.dof)],
                mass_scale={link: _draw_bimodal(rng, dynamics.mass_scale) for link in kind.mass_links},
            )
        )
    return robots


def uniform_robot(
    robot_type_name: str,
    robot_id: str,
    *,
    damping: float,
    friction: float,
    armature: float,
    lengths: dict[str, float] | None = None,
) -> RobotSpec:
    """One robot with the same damping, friction and armature on every joint and mass scale 1:
    a fixed robot for calibration and benchmarks. `lengths` default to the middle of the
    type's ranges (for the manipulators, their nominal lengths)."""
    kind = robot_type(robot_type_name)
    if lengths is None:
        lengths = {name: (r.low + r.high) / 2 for name, r in kind.length_ranges.items()}
    return RobotSpec(
        robot_id=robot_id,
        family=kind.family,
        robot_type=kind.name,
        link_lengths=lengths,
        damping=(damping,) * kind.dof,
        friction=(friction,) * kind.dof,
        armature=(armature,) * kind.dof,
        mass_scale={link: 1.0 for link in kind.mass_links},
    )


def _floor(value: float) -> float:
    return math.floor(value / RESOLUTION) * RESOLUTION if value >= 0 else value


def _draw_uniform(rng: np.random.Generator, r: Range) -> float:
    if r.low == r.high:
        return r.low
    return round(max(r.low, _floor(rng.uniform(r.low, r.high))), 6)


def _draw_bimodal(rng: np.random.Generator, r: Range) -> float:
    """Half the draws from [low, 1), half from [1, high], where the range spans 1."""
    if r.low < 1.0 < r.high:
        part = Range(r.low, 1.0) if rng.random() < 0.5 else Range(1.0, r.high)
        return _draw_uniform(rng, part)
    return _draw_uniform(rng, r)


def _nominal(r: Range) -> float:
    return round((r.low + r.high) / 2, 6)
