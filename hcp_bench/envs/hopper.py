"""Hopper: Gym's Hopper on the randomised hoppers (SEED B.2), with a floor.

It mirrors Gymnasium's Hopper-v5: observation = the positions without x (torso height, pitch,
thigh, leg, foot angles) and the six velocities clipped to +-10; reward = forward velocity + 1
(alive) - 1e-3 |a|^2; the episode terminates when the torso's height is <= 0.7 m, |pitch| >=
0.2 rad or any state entry is non-finite or beyond +-100. Actions in [-1, 1] scale Gym's gear
of 200 N m; 4 simulation steps of 2 ms per action (125 Hz), reset noise U[-0.005, 0.005] on
every position and velocity. Each hopper starts standing, its torso lowered so that the foot
touches the ground (the foot's axis at 0.1 m, as Gym's).

Doing nothing scores: joint friction holds many hoppers upright under zero action, and they
earn the alive bonus, about 1 per step, for the whole episode. `zero_action_return` measures
that floor for a robot; see `docs/envs.md` for how many test hoppers stand.
"""

from __future__ import annotations

from typing import NamedTuple

import gymnasium
import numpy as np
from gymnasium import spaces

from hcp_bench.envs.base import RobotEnv
from hcp_bench.envs.registration import HOPPER_EPISODE_STEPS
from hcp_bench.robots.hopper_geometry import ROOT_JOINTS, standing_height
from hcp_bench.robots.spec import RobotSpec
from hcp_bench.sim.bullet import pybullet
from hcp_bench.sim.settings import PhysicsSettings

HEALTHY_HEIGHT = 0.7
HEALTHY_PITCH = 0.2
HEALTHY_STATE = 100.0
VELOCITY_CLIP = 10.0
CONTROL_COST = 1e-3
HEALTHY_REWARD = 1.0
RESET_NOISE = 5e-3
FLOOR_FRICTION = 0.9


class HopperEnv(RobotEnv):
    task = "hopper"
    family = "hopper"
    default_split = "hopper"
    default_physics = PhysicsSettings(substeps=4)

    def __init__(self, *args, **kwargs) -> None:
        """Arguments as `RobotEnv`'s: `split`, `pool`, `robot`, `render_mode`, `physics`, `width`,
        `height` and `camera` (a dict of some of `target`, `distance`, `yaw`, `pitch` in place of
        the default view's, which follows the hopper along x unless `target` fixes it;
        `render_camera()` gives the view in use)."""
        super().__init__(*args, **kwargs)
        self.action_space = spaces.Box(-1.0, 1.0, (3,), dtype=np.float32)
        high = np.r_[np.full(5, np.inf), np.full(6, VELOCITY_CLIP)]
        self.observation_space = spaces.Box(-high, high, dtype=np.float64)

    def _build_scene(self) -> None:
        """The floor."""
        super()._build_scene()
        plane = pybullet.createCollisionShape(pybullet.GEOM_PLANE, physicsClientId=self.client_id)
        self.floor_id = pybullet.createMultiBody(0.0, plane, physicsClientId=self.client_id)
        pybullet.changeDynamics(self.floor_id, -1, lateralFriction=FLOOR_FRICTION, physicsClientId=self.client_id)

    def _switch_robot(self, spec: RobotSpec) -> None:
        previous = self.robot
        super()._switch_robot(spec)
        if self.robot is not previous:
            self._root = [self.robot.joints[name] for name in ROOT_JOINTS]
            self._all_joints = self._root + list(self.robot.joint_indices)
            for link in self.robot.links.values():
                pybullet.changeDynamics(
                    self.robot.body_id, link, lateralFriction=FLOOR_FRICTION, physicsClientId=self.client_id
                )

    def _state(self) -> tuple[np.ndarray, np.ndarray]:
        """Gym's qpos and qvel: (x, z, pitch, thigh, leg, foot) and their velocities."""
        states = pybullet.getJointStates(self.robot.body_id, self._all_joints, physicsClientId=self.client_id)
        return np.array([s[0] for s in states]), np.array([s[1] for s in states])

    def _observation(self, qpos: np.ndarray, qvel: np.ndarray) -> np.ndarray:
        return np.concatenate((qpos[1:], np.clip(qvel, -VELOCITY_CLIP, VELOCITY_CLIP)))

    def _healthy(self, qpos: np.ndarray, qvel: np.ndarray) -> bool:
        state = np.concatenate((qpos[2:], qvel))
        return bool(
            np.isfinite(state).all()
            and (np.abs(state) < HEALTHY_STATE).all()
            and qpos[1] > HEALTHY_HEIGHT
            and abs(qpos[2]) < HEALTHY_PITCH
        )

    def _start_episode(self):
        noise = self.np_random.uniform(-RESET_NOISE, RESET_NOISE, (2, 6))
        qpos = np.r_[0.0, standing_height(self.robot_spec), 0.0, 0.0, 0.0, 0.0] + noise[0]
        qvel = noise[1]
        for index, q, qd in zip(self._root, qpos[:3], qvel[:3]):
            pybullet.resetJointState(self.robot.body_id, index, q, qd, physicsClientId=self.client_id)
        self.robot.reset_joint_state(qpos[3:], qvel[3:])
        self._x = qpos[0]
        return self._observation(qpos, qvel), {"robot_id": self.robot_spec.robot_id}

    def step(self, action):
        self._check_ready()
        action = self._check_action(action)
        self.robot.step(action * self.robot.torque_limits, self.physics.substeps)
        qpos, qvel = self._state()
        velocity = (qpos[0] - self._x) / self.physics.control_period
        self._x = qpos[0]
        control_cost = CONTROL_COST * float(action @ action)
        healthy = self._healthy(qpos, qvel)
        reward = velocity + HEALTHY_REWARD - control_cost
        info = {"robot_id": self.robot_spec.robot_id, "x_position": qpos[0], "x_velocity": velocity}
        return self._observation(qpos, qvel), reward, not healthy, False, info

    def _camera(self):
        x = self._state()[0][0] if self.robot is not None else 0.0
        return (x, 0.0, 0.8), 3.0, 0.0, -5.0


class ZeroActionReturn(NamedTuple):
    """What a hopper earns by doing nothing for an episode."""

    episode_return: float
    steps: int
    """Steps taken: the episode's length, or fewer if the hopper fell."""
    terminated: bool
    """Whether it fell (or left the healthy range) before the end."""


def zero_action_return(
    robot: str | RobotSpec,
    steps: int = HOPPER_EPISODE_STEPS,
    seed: int = 0,
    env: gymnasium.Env | None = None,
) -> ZeroActionReturn:
    """The return of `robot` (a hopper's id or spec) under zero action, from the reset of `seed`.

    The do-nothing score a hopper policy's return should be read against: a hopper that
    friction holds up earns about `steps` without moving. `env`, a Hopper env (for example
    `gymnasium.make("hcp_bench/Hopper-v0", ...)`), is reused if given; else one is made for
    the robot and closed.
    """
    own_env = env is None
    env = HopperEnv(robot=robot) if own_env else env
    try:
        env.reset(seed=seed, options={"robot": robot})
        action = np.zeros(env.action_space.shape, dtype=env.action_space.dtype)
        total = 0.0
        for step in range(1, steps + 1):
            _, reward, terminated, _, _ = env.step(action)
            total += float(reward)
            if terminated:
                return ZeroActionReturn(total, step, True)
        return ZeroActionReturn(total, steps, False)
    finally:
        if own_env:
            env.close()
