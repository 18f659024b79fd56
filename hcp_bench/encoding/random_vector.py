"""The random-vector baseline ("+random", SEED C.1): U[0, 1) entries fixed per robot id.

It has the size of the dynamics vector and carries no information about the robot beyond
its identity, which is what the baseline controls for.
"""

from __future__ import annotations

import hashlib

import numpy as np

from hcp_bench.encoding.dynamics import DYNAMICS_DIM
from hcp_bench.robots.spec import RobotSpec


def random_encoding(spec_or_id: RobotSpec | str, dim: int = DYNAMICS_DIM) -> np.ndarray:
    robot_id = spec_or_id.robot_id if isinstance(spec_or_id, RobotSpec) else str(spec_or_id)
    seed = int.from_bytes(hashlib.sha256(robot_id.encode()).digest()[:8], "little")
    return np.random.default_rng(seed).random(dim)
