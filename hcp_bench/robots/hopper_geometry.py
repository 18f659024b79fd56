"""Where a hopper stands: simulator-free geometry shared by the env, the renderer and tests."""

from __future__ import annotations

from hcp_bench.robots.spec import RobotSpec

ROOT_JOINTS = ("rootx", "rootz", "rooty")
"""The hopper's planar root: prismatic x, prismatic z (the torso centre's height), pitch."""
FOOT_HEIGHT = 0.1
"""Height of the foot's axis when the hopper stands on the ground (Gym's)."""


def standing_height(spec: RobotSpec) -> float:
    """Height of the torso's centre (the `rootz` joint) when the hopper stands straight."""
    lengths = spec.link_lengths
    return FOOT_HEIGHT + lengths["leg"] + lengths["thigh"] + lengths["torso"] / 2
