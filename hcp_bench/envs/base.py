"""What every hcp-bench env shares: its PyBullet client, its robot pool, and robot switching.

A reset whose forced robot is unknown or of the wrong family raises a ValueError before it
changes anything: the env stays exactly as it was (same robot, state and random generator).
A reset that fails later leaves the env refusing to step until a reset succeeds. An env that
is dropped without `close()` disconnects its client when it is garbage-collected.

`close()` disconnects the client (again: nothing). A closed env refuses to step or render, but
`reset()` reopens it, as Gymnasium's own envs allow: a new client with the task's scene built
again (`_build_scene`), after which the env behaves as a new one.
"""

from __future__ import annotations

import weakref
from collections.abc import Mapping
from typing import Any

import gymnasium
import numpy as np
from gymnasium.error import ResetNeeded

from hcp_bench.envs.robot_pool import RobotPool, check_family, make_pool
from hcp_bench.robots.spec import RobotSpec
from hcp_bench.sim.bullet import pybullet
from hcp_bench.sim.loading import LoadedRobot, connect, load_robot
from hcp_bench.sim.render import (
    Camera,
    Sphere,
    arm_scene_camera,
    camera_changes,
    camera_image,
    changed_camera,
    image_size,
)
from hcp_bench.sim.settings import PhysicsSettings

RENDER_WIDTH = 320
"""Default width (pixels) of the frames `render()` returns."""
RENDER_HEIGHT = 240
"""Default height (pixels) of the frames `render()` returns."""
CLOSED = "the env is closed"
"""How the refusals of a closed env's `step` and `render` begin."""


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
        width: int = RENDER_WIDTH,
        height: int = RENDER_HEIGHT,
        camera: Mapping[str, Any] | None = None,
    ) -> None:
        """`width` and `height` are the pixels of the frames `render()` returns. `camera` changes
        the view they are seen from: a dict of some of `target` (3 numbers, m: the point looked
        at), `distance` (m), `yaw` and `pitch` (degrees, PyBullet's), each in place of the env's
        own (`render_camera()`); e.g. `camera=dict(target=(0.6, 0, 0.05), distance=1.0)`."""
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise ValueError(
                f"render_mode: expected one of {self.metadata['render_modes']} or None, got {render_mode!r}"
            )
        self.camera_changes = camera_changes(camera)
        """What `camera` changes of the env's own view (checked): key -> value."""
        split = split if split is not None or robot is not None else self.default_split
        self.pool: RobotPool = make_pool(self.task, split, pool, robot, self.family)
        self.render_mode = render_mode
        self.render_width, self.render_height = image_size(width, height)
        self.physics = physics or self.default_physics
        self.metadata = {**self.metadata, "render_fps": round(1.0 / self.physics.control_period)}
        self.client_id: int | None = None
        """The env's PyBullet client; None while the env is closed."""
        self.robot: LoadedRobot | None = None
        self._open()
        self._cannot_step: str | None = "call reset() before step()"
        """Why `step` is refused; None once a reset has succeeded."""

    def _open(self) -> None:
        """Connects a new client and builds the task's scene in it; the finalizer follows it."""
        self.client_id = connect(self.physics)
        self._disconnect = weakref.finalize(self, _disconnect, self.client_id)
        """Disconnects the client once: at `close()`, or when the env is garbage-collected."""
        self.robot = None
        try:
            self._build_scene()
        except BaseException:
            self.close()
            raise

    def _build_scene(self) -> None:
        """Adds the task's fixed bodies (a floor, a table) to the new client and forgets what the
        env held of an earlier one (markers); at construction, and when a reset reopens the env."""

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

    def _forced_robot(self, options: dict[str, Any] | None) -> RobotSpec | None:
        """The robot `options["robot"]` forces (an id or a RobotSpec), checked for this env; None: draw one."""
        requested = (options or {}).get("robot")
        if requested is None:
            return None
        spec = requested if isinstance(requested, RobotSpec) else self.pool.find(str(requested))
        return check_family(spec, self.family, self.task)

    def _switch_robot(self, spec: RobotSpec) -> None:
        """Loads `spec` in place of the current robot (kept if it is the same robot)."""
        if self.robot is not None and self.robot.spec == spec:
            return
        if self.robot is not None:
            pybullet.removeBody(self.robot.body_id, physicsClientId=self.client_id)
            self.robot = None
        bodies = self._body_ids()
        try:
            self.robot = load_robot(spec, self.client_id, self.tool, visual=self.render_mode is not None)
        except BaseException:
            for body in self._body_ids() - bodies:  # what the failed load left in the scene
                pybullet.removeBody(body, physicsClientId=self.client_id)
            raise

    def _body_ids(self) -> set[int]:
        count = pybullet.getNumBodies(physicsClientId=self.client_id)
        return {pybullet.getBodyUniqueId(i, physicsClientId=self.client_id) for i in range(count)}

    # -- gymnasium ------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        """Draws a robot from the pool (or takes `options["robot"]`), loads it and starts an episode.

        A forced robot that is unknown or wrong for the env raises a ValueError before anything
        changes. A failure after that leaves `step` refused until a reset succeeds. A closed env
        is reopened (`_open`).
        """
        forced = self._forced_robot(options)
        if self.client_id is None:
            self._open()
        super().reset(seed=seed)
        self._cannot_step = "the last reset did not finish; call reset() again before step()"
        try:
            self._switch_robot(forced if forced is not None else self.pool.draw(self.np_random))
            observation, info = self._start_episode()
        except Exception as error:
            self._cannot_step = (
                f"the last reset failed ({type(error).__name__}: {error}); call reset() again before step()"
            )
            raise
        self._cannot_step = None
        return observation, info

    def _start_episode(self) -> tuple[Any, dict[str, Any]]:
        """Sets the loaded robot's start state and the task's scene; the first observation and info."""
        raise NotImplementedError

    def _check_ready(self) -> None:
        """Raises ResetNeeded (saying why) unless the last reset succeeded."""
        if self._cannot_step is not None:
            raise ResetNeeded(self._cannot_step)

    def _check_action(self, action) -> np.ndarray:
        action = np.asarray(action, dtype=np.float64)
        if action.shape != self.action_space.shape:
            raise ValueError(f"action: expected shape {self.action_space.shape}, got {action.shape}")
        if not np.isfinite(action).all():
            raise ValueError(f"action: contains non-finite values {action}")
        return np.clip(action, -1.0, 1.0)

    def render(self) -> np.ndarray | None:
        """The scene as an RGB array (height x width x 3, uint8) in `render_mode="rgb_array"`."""
        if self.render_mode != "rgb_array":
            return None
        if self.client_id is None:
            raise RuntimeError(f"{CLOSED}; call reset() to reopen it before render()")
        self._place_render_markers()
        return camera_image(self.client_id, self.render_camera(), self.render_width, self.render_height)

    def render_camera(self) -> Camera:
        """(target, distance, yaw, pitch) of the camera `render()` looks through now: the env's
        own view with what the `camera` option changes."""
        return changed_camera(self._camera(), self.camera_changes)

    def _place_render_markers(self) -> None:
        """Creates (at the first frame) and places the scene's visual-only markers, if any."""

    def _camera(self) -> Camera:
        """The env's own view (`render_camera` applies the `camera` option to it). By default, from
        the side and above, the current arm's whole reach and what `_framed_objects` adds
        (`arm_scene_camera`); before the first reset, the reach of every arm of the bank."""
        spec = None if self.robot is None else self.robot.spec
        return arm_scene_camera(self.render_width, self.render_height, spec, self.tool, self._framed_objects())

    def _framed_objects(self) -> list[Sphere]:
        """Spheres around the task's objects that the default view holds besides the arm."""
        return []

    def close(self) -> None:
        """Disconnects the env's client; closing again does nothing, and `reset()` reopens the env."""
        disconnect = getattr(self, "_disconnect", None)
        if disconnect is not None:
            disconnect()
        self.client_id = None
        self.robot = None
        self._cannot_step = f"{CLOSED}; call reset() to reopen it before step()"
        super().close()


def _disconnect(client_id: int) -> None:
    """Disconnects `client_id` if it is still connected (an env's finalizer: it must not hold the env)."""
    if pybullet.getConnectionInfo(client_id)["isConnected"]:
        pybullet.disconnect(client_id)
