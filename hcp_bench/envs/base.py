"""What every hcp-bench env shares: its PyBullet client, its robot pool, and robot switching."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import gymnasium
import numpy as np

from hcp_bench.envs.robot_pool import RobotPool, make_pool
from hcp_bench.robots.spec import RobotSpec
from hcp_bench.sim.bullet import pybullet
from hcp_bench.sim.loading import LoadedRobot, SimulationSettings, connect, load_robot


@dataclass(frozen=True, kw_only=True)
class PhysicsSettings:
    """How often the policy acts and how finely PyBullet integrates in between."""

    time_step: float = 0.002
    """Seconds per simulation step."""
    substeps: int = 10
    """Simulation steps per env step (10 x 2 ms: 50 Hz control)."""

    @property
    def control_period(self) -> float:
        return self.time_step * self.substeps


class RobotEnv(gymnasium.Env):
    """A Gymnasium env whose robot is drawn from a pool at every reset (one DIRECT client each)."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 50}
    task: str = ""
    family: str = "manipulator"
    default_split: str | None = None
    tool: str = "gripper"
    default_physics = PhysicsSettings()

    def __init__(
        self,
        split: str | None = None,
        pool: str = "train",
        robot: str | RobotSpec | None = None,
        render_mode: str | None = None,
        physics: PhysicsSettings | None = None,
    ) -> None:
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise ValueError(
                f"render_mode: expected one of {self.metadata['render_modes']} or None, got {render_mode!r}"
            )
        split = split if split is not None or robot is not None else self.default_split
        self.pool: RobotPool = make_pool(self.task, split, pool, robot, self.family)
        self.render_mode = render_mode
        self.physics = physics or self.default_physics
        self.metadata = {**self.metadata, "render_fps": round(1.0 / self.physics.control_period)}
        self.client_id = connect(SimulationSettings(time_step=self.physics.time_step))
        self.robot: LoadedRobot | None = None

    # -- robots ---------------------------------------------------------------------------
    @property
    def robot_spec(self) -> RobotSpec:
        if self.robot is None:
            raise RuntimeError("call reset() first")
        return self.robot.spec

    @property
    def robot_index(self) -> int:
        """The current robot's position in the pool (-1 if it was forced from outside it)."""
        return self.pool.index(self.robot_spec.robot_id)

    def _choose_robot(self, options: dict[str, Any] | None) -> RobotSpec:
        requested = (options or {}).get("robot")
        if requested is None:
            return self.pool.draw(self.np_random)
        if isinstance(requested, RobotSpec):
            return requested
        return self.pool.find(str(requested))

    def _switch_robot(self, spec: RobotSpec) -> None:
        if self.robot is not None and self.robot.spec == spec:
            return
        if self.robot is not None:
            pybullet.removeBody(self.robot.body_id, physicsClientId=self.client_id)
        self.robot = load_robot(spec, self.client_id, self.tool)

    # -- gymnasium ------------------------------------------------------------------------
    def _check_action(self, action) -> np.ndarray:
        action = np.asarray(action, dtype=np.float64)
        if action.shape != self.action_space.shape:
            raise ValueError(f"action: expected shape {self.action_space.shape}, got {action.shape}")
        if not np.isfinite(action).all():
            raise ValueError(f"action: contains non-finite values {action}")
        return np.clip(action, -1.0, 1.0)

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        width, height = 320, 240
        target, distance, yaw, pitch = self._camera()
        view = pybullet.computeViewMatrixFromYawPitchRoll(target, distance, yaw, pitch, 0.0, 2)
        projection = pybullet.computeProjectionMatrixFOV(50.0, width / height, 0.05, 10.0)
        _, _, rgba, _, _ = pybullet.getCameraImage(
            width, height, view, projection, renderer=pybullet.ER_TINY_RENDERER, physicsClientId=self.client_id
        )
        return np.asarray(rgba, dtype=np.uint8).reshape(height, width, 4)[:, :, :3]

    def _camera(self):
        return (0.45, 0.0, 0.25), 1.6, 35.0, -25.0

    def close(self) -> None:
        if getattr(self, "client_id", None) is not None:
            pybullet.disconnect(self.client_id)
            self.client_id = None
        super().close()
