"""Pictures of robots with PyBullet's offscreen (TinyRenderer) camera."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from hcp_bench.robots.hopper_geometry import standing_height
from hcp_bench.robots.spec import RobotSpec
from hcp_bench.sim.bullet import pybullet
from hcp_bench.sim.loading import connect, load_robot

_HOPPER_HEIGHT = 1.6


def render_robot(spec: RobotSpec, tool: str = "gripper", width: int = 480, height: int = 360) -> np.ndarray:
    """An RGB image (height x width x 3, uint8) of the robot at q = 0."""
    client_id = connect()
    try:
        robot = load_robot(spec, client_id, tool)
        if spec.family == "hopper":
            pybullet.resetJointState(robot.body_id, 1, standing_height(spec), physicsClientId=client_id)
            target, distance, yaw, pitch = (0.0, 0.0, _HOPPER_HEIGHT / 2), 2.6, 0.0, -5.0
        else:
            target, distance, yaw, pitch = (0.45, 0.1, 0.3), 1.5, 35.0, -25.0
        view = pybullet.computeViewMatrixFromYawPitchRoll(target, distance, yaw, pitch, 0.0, 2)
        projection = pybullet.computeProjectionMatrixFOV(50.0, width / height, 0.05, 10.0)
        _, _, rgba, _, _ = pybullet.getCameraImage(
            width,
            height,
            view,
            projection,
            renderer=pybullet.ER_TINY_RENDERER,
            physicsClientId=client_id,
        )
    finally:
        pybullet.disconnect(client_id)
    return np.asarray(rgba, dtype=np.uint8).reshape(height, width, 4)[:, :, :3]


def render_grid(
    specs: list[RobotSpec], labels: list[str], columns: int = 4, width: int = 320, height: int = 240
) -> np.ndarray:
    """One labelled tile per robot, `columns` tiles a row."""
    from PIL import Image, ImageDraw

    rows = -(-len(specs) // columns)
    canvas = Image.new("RGB", (columns * width, rows * height), "white")
    for index, (spec, label) in enumerate(zip(specs, labels)):
        tile = Image.fromarray(render_robot(spec, width=width, height=height))
        ImageDraw.Draw(tile).text((8, 8), label, fill=(0, 0, 0))
        canvas.paste(tile, ((index % columns) * width, (index // columns) * height))
    return np.asarray(canvas)


def save_png(image: np.ndarray, path: str | Path) -> Path:
    from PIL import Image

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    Image.fromarray(image).save(path)
    return path
