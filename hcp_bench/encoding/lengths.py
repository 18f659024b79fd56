"""The true link lengths (the "+ true parameters" baselines, e.g. `ppo-dyn` on the hopper).

Each length of the robot's type, in the type's order, scaled so that its sampling range maps
to [0, 1] (a length the type fixes maps to 0.5), padded to `LENGTHS_DIM` entries: 10 for the
manipulators (l0 ... l6), 4 for the hopper (torso, thigh, leg, foot), zeros for types without
sampled lengths.
"""

from __future__ import annotations

import numpy as np

from hcp_bench.robots.spec import RobotSpec
from hcp_bench.robots.types import ROBOT_TYPES, robot_type

LENGTHS_DIM = max(len(robot_type(name).length_ranges) for name in ROBOT_TYPES)


def lengths_encoding(spec: RobotSpec) -> np.ndarray:
    ranges = robot_type(spec.robot_type).length_ranges
    vector = np.zeros(LENGTHS_DIM)
    for slot, (name, span) in enumerate(ranges.items()):
        length = spec.link_lengths[name]
        vector[slot] = 0.5 if span.high == span.low else span.scale(length)
    return vector
