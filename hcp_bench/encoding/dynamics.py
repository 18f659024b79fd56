"""The ground-truth dynamics vector (the "+dynamics" baselines, SEED C.1).

Damping, friction and armature per actuated joint (chain order) and the mass scale per link,
each padded to 7 entries and scaled so that its family's training range maps to [0, 1]:
28 numbers. Robots beyond the training range (the damping stress test) map beyond 1.
"""

from __future__ import annotations

import numpy as np

from hcp_bench.robots.ranges import FAMILY_DYNAMICS
from hcp_bench.robots.spec import RobotSpec
from hcp_bench.robots.types import MAX_JOINTS

DYNAMICS_FIELDS = ("damping", "friction", "armature", "mass_scale")
DYNAMICS_DIM = MAX_JOINTS * len(DYNAMICS_FIELDS)


def dynamics_encoding(spec: RobotSpec) -> np.ndarray:
    ranges = FAMILY_DYNAMICS[spec.family]
    parts = []
    for field in DYNAMICS_FIELDS:
        values = getattr(spec, field)
        values = list(values.values()) if field == "mass_scale" else list(values)
        scaled = np.zeros(MAX_JOINTS)
        scaled[: len(values)] = [getattr(ranges, field).scale(v) for v in values]
        parts.append(scaled)
    return np.concatenate(parts)
