"""`HardwareObservation`: adds the robot's hardware vector to a Dict observation as `hardware`.

Kinds: `kinematic` (HCP-E at q = 0, once per robot), `kinematic_world` (the authors' HCP-E,
recomputed every step from the current joint angles), `tool_pose` (the tool point's world
position and frame rotation at the current angles, 6 numbers), `dynamics`, `lengths` (the true
link lengths), `random`, or `robot_index` (the robot's position in the env's pool). Vector kinds combine with `+`, in
order: `kinematic_world+dynamics` (`hcp-e-dyn`: the authors' HCP-E and the dynamics, 48 + 28
numbers), `lengths+dynamics` (the true parameters).
"""

from __future__ import annotations

from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces

from hcp_bench.encoding import (
    DYNAMICS_DIM,
    ENCODING_KINDS,
    KINEMATIC_DIM,
    LENGTHS_DIM,
    TOOL_POSE_DIM,
    dynamics_encoding,
    kinematic_encoder,
    lengths_encoding,
    random_encoding,
)

VECTOR_KINDS = (*ENCODING_KINDS, "tool_pose")
KINDS = (*VECTOR_KINDS, "robot_index")
"""The single kinds; vector kinds also combine as `a+b`."""
PER_ROBOT = {"kinematic": None, "dynamics": dynamics_encoding, "lengths": lengths_encoding, "random": random_encoding}
"""The kinds computed once per robot (the kinematic one by its encoder) and kept."""
PER_STEP = {
    "kinematic_world": lambda encoder, q: encoder.encode(q, world=True),
    "tool_pose": lambda encoder, q: encoder.tool_pose(q),
}
"""The kinds recomputed at every step, each from the robot's kinematic encoder and its
configuration q, the simulator's joint angles without the observation noise (HCP-E at q, in
world axes, as the authors compute it; the tool's pose at q)."""


def kind_parts(kind: str) -> tuple[str, ...]:
    """The single kinds of `kind` (`kinematic+dynamics` -> both); a ValueError for an unknown one."""
    parts = tuple(kind.split("+"))
    known = KINDS if len(parts) == 1 else VECTOR_KINDS
    if any(part not in known for part in parts) or len(set(parts)) != len(parts):
        combinations = f"a '+' combination of {list(VECTOR_KINDS)}"
        raise ValueError(f"kind: expected one of {list(KINDS)} or {combinations}, got {kind!r}")
    return parts


def changes_each_step(kind: str) -> bool:
    """Whether a `kind` vector changes within an episode (it has a `PER_STEP` part)."""
    return any(part in PER_STEP for part in kind_parts(kind))


class HardwareObservation(gymnasium.ObservationWrapper, gymnasium.utils.RecordConstructorArgs):
    def __init__(self, env: gymnasium.Env, kind: str = "kinematic") -> None:
        self.parts = kind_parts(kind)
        gymnasium.utils.RecordConstructorArgs.__init__(self, kind=kind)
        gymnasium.ObservationWrapper.__init__(self, env)
        base = env.observation_space
        if isinstance(base, spaces.Dict):
            entries = dict(base.spaces)
        else:
            entries = {"observation": base}
        self._dict_input = isinstance(base, spaces.Dict)
        self.kind = kind
        entries["hardware"] = self._space()
        self.observation_space = spaces.Dict(entries)
        self._encoders: dict[str, Any] = {}
        self._vectors: dict[str, np.ndarray] = {}

    def _space(self) -> spaces.Space:
        if self.kind == "robot_index":
            return spaces.Discrete(len(self.env.unwrapped.pool))
        bounds = {
            "kinematic": (-np.inf, np.inf, KINEMATIC_DIM),
            "kinematic_world": (-np.inf, np.inf, KINEMATIC_DIM),
            "tool_pose": (-np.inf, np.inf, TOOL_POSE_DIM),
            "dynamics": (0.0, np.inf, DYNAMICS_DIM),
            "lengths": (-np.inf, np.inf, LENGTHS_DIM),
            "random": (0.0, 1.0, DYNAMICS_DIM),
        }
        low = np.concatenate([np.full(bounds[part][2], bounds[part][0]) for part in self.parts])
        high = np.concatenate([np.full(bounds[part][2], bounds[part][1]) for part in self.parts])
        return spaces.Box(low, high, dtype=np.float64)

    def hardware(self) -> np.ndarray | int:
        """The current robot's vector (or pool index)."""
        env = self.env.unwrapped
        spec = env.robot_spec
        if self.kind == "robot_index":
            index = env.robot_index
            if index < 0:
                raise ValueError(f"robot {spec.robot_id!r} is not in the env's pool; it has no robot_index")
            return index
        return np.concatenate([self._part(part, spec) for part in self.parts])

    def _part(self, part: str, spec) -> np.ndarray:
        if part in PER_STEP:
            q, _ = self.env.unwrapped.robot.joint_state()
            return PER_STEP[part](self._encoder(spec), q)
        key = (part, spec.robot_id)
        if key not in self._vectors:
            encoding = PER_ROBOT[part]
            self._vectors[key] = self._encoder(spec).encode() if encoding is None else encoding(spec)
        return self._vectors[key]

    def _encoder(self, spec):
        if spec.robot_id not in self._encoders:
            self._encoders[spec.robot_id] = kinematic_encoder(spec, tool=self.env.unwrapped.tool)
        return self._encoders[spec.robot_id]

    def observation(self, observation):
        entries = dict(observation) if self._dict_input else {"observation": observation}
        hardware = self.hardware()
        entries["hardware"] = hardware if isinstance(hardware, int) else hardware.copy()
        return entries

    def compute_reward(self, achieved_goal, desired_goal, info):
        """The wrapped goal env's reward: `hardware` does not enter it, so HER can relabel goals."""
        return self.env.get_wrapper_attr("compute_reward")(achieved_goal, desired_goal, info)
