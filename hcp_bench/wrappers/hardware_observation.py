"""`HardwareObservation`: adds the robot's hardware vector to a Dict observation as `hardware`.

Kinds: `kinematic` (HCP-E, once per robot), `kinematic_world` (recomputed every step from the
current joint angles), `dynamics`, `random`, or `robot_index` (the robot's position in the
env's pool, for a learned embedding as in HCP-I).
"""

from __future__ import annotations

from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces

from hcp_bench.encoding import DYNAMICS_DIM, KINEMATIC_DIM, dynamics_encoding, kinematic_encoder, random_encoding

KINDS = ("kinematic", "kinematic_world", "dynamics", "random", "robot_index")


class HardwareObservation(gymnasium.ObservationWrapper, gymnasium.utils.RecordConstructorArgs):
    def __init__(self, env: gymnasium.Env, kind: str = "kinematic") -> None:
        if kind not in KINDS:
            raise ValueError(f"kind: expected one of {list(KINDS)}, got {kind!r}")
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
        if self.kind in ("kinematic", "kinematic_world"):
            return spaces.Box(-np.inf, np.inf, (KINEMATIC_DIM,), dtype=np.float64)
        upper = np.inf if self.kind == "dynamics" else 1.0
        return spaces.Box(0.0, upper, (DYNAMICS_DIM,), dtype=np.float64)

    def hardware(self) -> np.ndarray | int:
        """The current robot's vector (or pool index)."""
        env = self.env.unwrapped
        spec = env.robot_spec
        if self.kind == "robot_index":
            index = env.robot_index
            if index < 0:
                raise ValueError(f"robot {spec.robot_id!r} is not in the env's pool; it has no robot_index")
            return index
        if self.kind == "kinematic_world":
            q, _ = env.robot.joint_state()
            return self._encoder(spec).encode(q, world=True)
        if spec.robot_id not in self._vectors:
            if self.kind == "kinematic":
                vector = self._encoder(spec).encode()
            elif self.kind == "dynamics":
                vector = dynamics_encoding(spec)
            else:
                vector = random_encoding(spec)
            self._vectors[spec.robot_id] = vector
        return self._vectors[spec.robot_id]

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
