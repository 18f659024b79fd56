"""Hardware encodings: HCP-E (kinematic), ground-truth dynamics and lengths, and random vectors."""

from __future__ import annotations

import numpy as np

from hcp_bench.encoding.dynamics import DYNAMICS_DIM, dynamics_encoding
from hcp_bench.encoding.kinematic import (
    KINEMATIC_DIM,
    TOOL_POSE_DIM,
    KinematicEncoder,
    kinematic_encoder,
    kinematic_encoding,
)
from hcp_bench.encoding.kinematic import VARIANTS as KINEMATIC_VARIANTS
from hcp_bench.encoding.lengths import LENGTHS_DIM, lengths_encoding
from hcp_bench.encoding.random_vector import random_encoding
from hcp_bench.robots.spec import RobotSpec

ENCODING_KINDS = (*KINEMATIC_VARIANTS, "dynamics", "lengths", "random")


def encode(spec: RobotSpec, kind: str, tool: str = "gripper") -> np.ndarray:
    """The `kind` vector of `spec` (one of `ENCODING_KINDS`; `kinematic_world` at q = 0)."""
    if kind in KINEMATIC_VARIANTS:
        return kinematic_encoding(spec, variant=kind, tool=tool)
    if kind == "dynamics":
        return dynamics_encoding(spec)
    if kind == "lengths":
        return lengths_encoding(spec)
    if kind == "random":
        return random_encoding(spec)
    raise ValueError(f"kind: expected one of {list(ENCODING_KINDS)}, got {kind!r}")


__all__ = [
    "DYNAMICS_DIM",
    "ENCODING_KINDS",
    "KINEMATIC_DIM",
    "KINEMATIC_VARIANTS",
    "LENGTHS_DIM",
    "TOOL_POSE_DIM",
    "KinematicEncoder",
    "dynamics_encoding",
    "encode",
    "kinematic_encoder",
    "kinematic_encoding",
    "lengths_encoding",
    "random_encoding",
]
