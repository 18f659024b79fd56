"""Manipulator tasks in the goal-env form that HER implementations consume.

Observation: a Dict of `observation` (joint angles and velocities, each padded to 7 slots in
chain order, with U[-0.02, 0.02] noise on the real joints' entries; padded slots are 0),
`achieved_goal` (the `poi` position) and `desired_goal`. Actions are 7 numbers in [-1, 1]; the
first DOF of them, times each joint's torque limit, are the torques (the rest are ignored).
Reward `sgn(eps - |poi - goal|) - beta |a|^2` over the real action entries; success within
eps = 0.02 m. Training episodes run 200 steps (`registration.EPISODE_STEPS`, the registered
time limit); `mode="eval"` ends an episode at the first success.
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Mapping
from typing import Any

import numpy as np
from gymnasium import spaces

from hcp_bench.definition import ACTION_PENALTY, OBSERVATION_NOISE, SUCCESS_DISTANCE
from hcp_bench.envs.base import RENDER_HEIGHT, RENDER_WIDTH, RobotEnv
from hcp_bench.robots.spec import RobotSpec
from hcp_bench.robots.types import MAX_JOINTS
from hcp_bench.sim.render import add_marker, move_body
from hcp_bench.sim.robot_model import RobotModel
from hcp_bench.sim.settings import PhysicsSettings

MODES = ("train", "eval")
POSITION_BOUND = 5.0  # rad: the widest joint range (+-4.71) plus noise
VELOCITY_BOUND = 101.0  # rad/s: PyBullet's joint speed cap (100) plus noise
WORKSPACE_BOUND = 2.0  # m: every poi stays within this box around the base
GOAL_RGBA = (0.1, 0.85, 0.2, 1.0)
"""Green: the goal marker of rendered frames, a sphere of radius SUCCESS_DISTANCE."""
MODEL_CACHE_SIZE = 64
"""Pinocchio models an env keeps (about 0.17 MB each); the least recently used goes first."""


def goal_reward(achieved_goal, desired_goal, action_penalty=0.0) -> np.ndarray:
    """`sgn(eps - distance) - penalty`, vectorised over leading axes."""
    distance = np.linalg.norm(np.asarray(achieved_goal) - np.asarray(desired_goal), axis=-1)
    return np.sign(SUCCESS_DISTANCE - distance) - action_penalty


class GoalEnv(RobotEnv):
    """Shared mechanics of the reacher and peg-insertion tasks; subclasses choose start and goal."""

    def __init__(
        self,
        split: str | None = None,
        pool: str = "train",
        robot: str | RobotSpec | None = None,
        mode: str = "train",
        render_mode: str | None = None,
        physics: PhysicsSettings | None = None,
        width: int = RENDER_WIDTH,
        height: int = RENDER_HEIGHT,
        camera: Mapping[str, Any] | None = None,
    ) -> None:
        """`mode` "train" or "eval" (an episode ends at the first success); the other arguments
        as `RobotEnv`'s: `split`, `pool`, `robot`, `render_mode`, `physics`, `width`, `height`
        and `camera` (a dict of some of `target`, `distance`, `yaw`, `pitch` in place of the
        default view's; `render_camera()` gives the view in use)."""
        if mode not in MODES:
            raise ValueError(f"mode: expected one of {list(MODES)}, got {mode!r}")
        super().__init__(
            split=split,
            pool=pool,
            robot=robot,
            render_mode=render_mode,
            physics=physics,
            width=width,
            height=height,
            camera=camera,
        )
        self.mode = mode
        self.action_space = spaces.Box(-1.0, 1.0, (MAX_JOINTS,), dtype=np.float32)
        workspace = spaces.Box(-WORKSPACE_BOUND, WORKSPACE_BOUND, (3,), dtype=np.float64)
        bounds = np.r_[np.full(MAX_JOINTS, POSITION_BOUND), np.full(MAX_JOINTS, VELOCITY_BOUND)]
        self.observation_space = spaces.Dict(
            {
                "observation": spaces.Box(-bounds, bounds, dtype=np.float64),
                "achieved_goal": workspace,
                "desired_goal": workspace,
            }
        )
        self.goal = np.zeros(3)
        self.episode = 0
        """Counts resets, so that controllers can tell a new episode."""
        self._models: OrderedDict[str, RobotModel] = OrderedDict()

    # -- what a task defines ------------------------------------------------------------------
    def _start_configuration(self, model: RobotModel) -> np.ndarray:
        raise NotImplementedError

    def _sample_goal(self) -> np.ndarray:
        raise NotImplementedError

    def _arrange_scene(self) -> None:
        """Places the task's fixed objects for the new episode (before the start and goal)."""

    # -- gymnasium ------------------------------------------------------------------------
    def robot_model(self, spec: RobotSpec | None = None) -> RobotModel:
        """The Pinocchio model of `spec` (default: the current robot).

        The last MODEL_CACHE_SIZE robots' models are kept; an evicted one is built again.
        """
        spec = spec or self.robot_spec
        model = self._models.get(spec.robot_id)
        if model is None or model.spec != spec:
            model = RobotModel(spec, self.tool)
            self._models[spec.robot_id] = model
        self._models.move_to_end(spec.robot_id)
        while len(self._models) > MODEL_CACHE_SIZE:
            self._models.popitem(last=False)
        return model

    def _start_episode(self):
        self.episode += 1
        self._arrange_scene()
        q = self._start_configuration(self.robot_model())
        self.robot.reset_joint_state(q)
        self.goal = self._sample_goal()
        observation = self._observation()
        return observation, self._info(observation, 0.0)

    def step(self, action):
        self._check_ready()
        action = self._check_action(action)
        real = action[: self.robot.dof]
        self.robot.step(real * self.robot.torque_limits, self.physics.substeps)
        observation = self._observation()
        penalty = ACTION_PENALTY * float(real @ real)
        info = self._info(observation, penalty)
        reward = float(goal_reward(observation["achieved_goal"], self.goal, penalty))
        terminated = self.mode == "eval" and info["is_success"]
        return observation, reward, terminated, False, info

    def compute_reward(self, achieved_goal, desired_goal, info) -> np.ndarray | float:
        """The step reward from goals and `info["action_penalty"]`; the same for every robot.

        `info` is one dict or a sequence of dicts (one per row of the goals), as HER passes it.
        """
        if isinstance(info, dict):
            penalty = info.get("action_penalty", 0.0)
        else:
            penalty = np.array([item.get("action_penalty", 0.0) for item in info], dtype=float)
        return goal_reward(achieved_goal, desired_goal, penalty)

    def _observation(self) -> dict[str, np.ndarray]:
        q, qd = self.robot.joint_state()
        dof = self.robot.dof
        noise = self.np_random.uniform(-OBSERVATION_NOISE, OBSERVATION_NOISE, (2, dof))
        state = np.zeros(2 * MAX_JOINTS)
        state[:dof] = q + noise[0]
        state[MAX_JOINTS : MAX_JOINTS + dof] = qd + noise[1]
        return {
            "observation": state,
            "achieved_goal": self.robot.poi_position(),
            "desired_goal": self.goal.copy(),
        }

    def _info(self, observation: dict[str, np.ndarray], penalty: float) -> dict[str, Any]:
        distance = float(np.linalg.norm(observation["achieved_goal"] - self.goal))
        return {
            "is_success": distance < SUCCESS_DISTANCE,
            "distance": distance,
            "robot_id": self.robot_spec.robot_id,
            "action_penalty": penalty,
        }

    # -- rendering ------------------------------------------------------------------------
    _goal_marker: int | None = None

    def _build_scene(self) -> None:
        super()._build_scene()
        self._goal_marker = None  # made at the first frame in this client

    def _place_render_markers(self) -> None:
        """The goal as a green sphere of radius SUCCESS_DISTANCE (visual only: physics ignores it)."""
        if self._goal_marker is None:
            self._goal_marker = add_marker(self.client_id, self.goal, GOAL_RGBA, SUCCESS_DISTANCE)
        move_body(self.client_id, self._goal_marker, self.goal)
