"""Pictures of robots and scenes with PyBullet's offscreen (TinyRenderer) camera.

`render_robot` draws one robot in `DISPLAY_POSE` with a sphere on every joint of its chain:
`ACTUATED_RGBA` for an actuated joint, `REMOVED_RGBA` for one its type removed (fixed at 0).
`render_grid` puts one labelled tile per robot on a page with a legend. The markers are
visual-only bodies (mass 0, no collision shape), so `add_marker` may also mark a goal in a
simulated scene without changing its physics.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
import pinocchio

from hcp_bench.robots.hopper_geometry import standing_height
from hcp_bench.robots.spec import RobotSpec
from hcp_bench.robots.types import HOPPER_JOINTS, MANIPULATOR_JOINTS, robot_type
from hcp_bench.sim.bullet import pybullet
from hcp_bench.sim.loading import LoadedRobot, connect, load_robot
from hcp_bench.sim.model import pinocchio_model

Camera = tuple[tuple[float, float, float], float, float, float]
"""(target, distance, yaw, pitch): PyBullet's `computeViewMatrixFromYawPitchRoll` in degrees."""

DISPLAY_POSE: Mapping[str, float] = {
    "j0": 0.5,
    "j1": -0.5,
    "j2": 0.6,
    "j3": 1.3,
    "j4": 0.8,
    "j5": 1.0,
    "j6": 1.0,
    "thigh_joint": -0.3,
    "leg_joint": 0.5,
    "foot_joint": -0.2,
}
"""Joint angles (rad) the robot pictures show, per joint slot; the same for every type, so that
two pictures differ only where the robots do. A removed joint stays at 0 (it is fixed there):
a manipulator missing j2 shows its upper arm unrolled, for instance."""

LINK_RGBA = (0.80, 0.80, 0.82, 1.0)
TOOL_RGBA = (0.35, 0.35, 0.38, 1.0)
ACTUATED_RGBA = (0.95, 0.45, 0.05, 1.0)
"""Orange: a joint the robot actuates."""
REMOVED_RGBA = (0.10, 0.35, 0.95, 1.0)
"""Blue: a joint of the base arm that the robot's type removed (fixed at angle 0)."""
MARKER_RADIUS = 0.075
_TOOL_LINKS = ("l6", "gripper", "connector_plate", "finger_left", "finger_right", "peg", "poi")

MANIPULATOR_CAMERA: Camera = ((0.4, 0.2, 0.35), 1.2, 40.0, -22.0)
_HOPPER_HEIGHT = 1.6
HOPPER_CAMERA: Camera = ((0.0, 0.0, _HOPPER_HEIGHT / 2), 2.6, 0.0, -5.0)
FIELD_OF_VIEW = 50.0  # degrees, vertical
NEAR = 0.05  # m from the camera: nearer is not drawn
FAR = 10.0  # m from the camera: farther is not drawn (for a camera over FAR - 5 m back: 5 m past its target)
LEGEND_HEIGHT = 70  # pixels below the tiles of `render_grid`

ARM_CENTRE = (0.0, 0.0, 0.08)
"""World position (m) of the first joint (j0) of the bank's arms; the Fetch-like's is 0.18 m higher."""
ARM_REACH = 1.9
"""m: no joint of a bank arm, nor its tool's `poi` (the peg's bottom, the gripper's centre), gets
farther than this from ARM_CENTRE, whatever its pose: its own reach (`arm_reach`) plus its j0's
offset from ARM_CENTRE is 1.88 m for the longest arm (I-val-0075, with the peg) and less for every
other arm of the bank (a sweep over all of them). The view of an arm env before its first reset."""
LINK_MARGIN = 0.07
"""m added to an arm's reach in its view: the links' radius (0.068 m at most, the base's), so that
the surface of an arm stretched out stays in the frame too."""
DEFAULT_YAW = 30.0
"""Degrees (PyBullet's): the side the default views of the arm scenes look from."""
DEFAULT_PITCH = -30.0
"""Degrees (PyBullet's): the default views of the arm scenes look down at this angle."""


class Sphere(NamedTuple):
    """A ball of space that a view holds: `centre` (m, world) and `radius` (m)."""

    centre: tuple[float, float, float]
    radius: float


CAMERA_KEYS = ("target", "distance", "yaw", "pitch")
"""What a camera option may set: `target` (3 numbers, m: the point looked at), `distance` (m, from
the target), `yaw` and `pitch` (degrees, as PyBullet's `computeViewMatrixFromYawPitchRoll`)."""


def _camera_matrices(camera: Camera, width: int, height: int) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """PyBullet's view and projection matrices (16 numbers each, column-major) of `camera`."""
    target, distance, yaw, pitch = camera
    view = pybullet.computeViewMatrixFromYawPitchRoll(target, distance, yaw, pitch, 0.0, 2)
    projection = pybullet.computeProjectionMatrixFOV(FIELD_OF_VIEW, width / height, NEAR, max(FAR, distance + 5.0))
    return view, projection


def framing_distance(radius: float, width: int, height: int) -> float:
    """The distance (m) from which a sphere of `radius` (m) around the target just fits a
    `width` x `height` frame: the frame's narrower field of view, vertical or horizontal."""
    half_vertical = math.radians(FIELD_OF_VIEW) / 2
    half_horizontal = math.atan(math.tan(half_vertical) * width / height)
    return radius / math.sin(min(half_vertical, half_horizontal))


def arm_reach(spec: RobotSpec, tool: str = "gripper") -> Sphere:
    """The ball that every joint of the arm (removed ones too), its tool's `poi` and every other
    frame of its chain stay in, whatever the pose: centred on its first joint (j0, which never
    moves), of radius the largest, over those frames, of the sum of the offsets from joint to
    joint of the chain from j0 to the frame's link plus the frame's offset from that link's joint.
    A joint turns about its own origin, so none of these lengths changes with the pose: they are
    read at q = 0 from the robot's Pinocchio model (its joints are the actuated ones)."""
    model = pinocchio_model(spec, tool)
    data = model.createData()
    pinocchio.framesForwardKinematics(model, data, pinocchio.neutral(model))
    origins = [placement.translation for placement in data.oMi]
    centre = origins[1]  # j0: the first joint, actuated in every type
    along = np.zeros(model.njoints)  # the offsets summed from j0 to each joint
    for joint in range(2, model.njoints):
        parent = model.parents[joint]
        along[joint] = along[parent] + np.linalg.norm(origins[joint] - origins[parent])
    radius = 0.0
    for frame, placement in zip(model.frames, data.oMf):
        joint = frame.parentJoint
        reach = np.linalg.norm(placement.translation - (centre if joint == 0 else origins[joint])) + along[joint]
        radius = max(radius, float(reach))
    return Sphere(tuple(float(x) for x in centre), radius)


def enclosing_sphere(spheres: Sequence[Sphere]) -> Sphere:
    """A sphere that holds all of `spheres` (the smallest one for one or two of them)."""
    centre, radius = np.asarray(spheres[0].centre, dtype=float), spheres[0].radius
    for other in spheres[1:]:
        other_centre = np.asarray(other.centre, dtype=float)
        apart = float(np.linalg.norm(other_centre - centre))
        if apart + other.radius <= radius:
            continue
        if apart + radius <= other.radius:
            centre, radius = other_centre, other.radius
            continue
        enclosing = (apart + radius + other.radius) / 2
        centre = centre + (enclosing - radius) / apart * (other_centre - centre)
        radius = enclosing
    return Sphere(tuple(float(x) for x in centre), radius)


def sphere_camera(
    sphere: Sphere, width: int, height: int, yaw: float = DEFAULT_YAW, pitch: float = DEFAULT_PITCH
) -> Camera:
    """A camera that fits `sphere` into a `width` x `height` frame, seen from (`yaw`, `pitch`),
    looking at its centre."""
    return sphere.centre, framing_distance(sphere.radius, width, height), yaw, pitch


def arm_scene_camera(
    width: int, height: int, spec: RobotSpec | None = None, tool: str = "gripper", objects: Sequence[Sphere] = ()
) -> Camera:
    """The default view of an arm's scene in a `width` x `height` frame, from the side and above:
    the arm's reach (`arm_reach` of `spec` with `tool`, widened by LINK_MARGIN) and the spheres
    `objects` (around a task's objects), so that every joint and the `poi` of the arm, in any pose, and
    those objects are in the frame, and the arm fills it. Without `spec` (no robot loaded yet):
    the reach of every arm of the bank (ARM_REACH around ARM_CENTRE)."""
    if spec is None:
        reach = Sphere(ARM_CENTRE, ARM_REACH)
    else:
        centre, radius = arm_reach(spec, tool)
        reach = Sphere(centre, radius + LINK_MARGIN)
    return sphere_camera(enclosing_sphere([reach, *objects]), width, height)


def camera_changes(changes: Mapping[str, Any] | None) -> dict[str, Any]:
    """A camera option checked: a dict of some of CAMERA_KEYS (None: no change), each value of
    its kind (`target` 3 finite numbers, `distance` a positive number, `yaw` and `pitch` finite
    numbers); a ValueError in one line otherwise."""
    if changes is None:
        return {}
    expected = ", ".join(CAMERA_KEYS)
    if not isinstance(changes, Mapping):
        raise ValueError(f"camera: expected a dict of some of {expected}, got {changes!r}")
    checked: dict[str, Any] = {}
    for key, value in changes.items():
        if key not in CAMERA_KEYS:
            raise ValueError(f"camera: unknown key {key!r}; expected some of {expected}")
        if key == "target":
            try:
                target = np.asarray(value, dtype=float)
            except (TypeError, ValueError):
                target = np.empty(0)
            if target.shape != (3,) or not np.isfinite(target).all():
                raise ValueError(f"camera: target: expected 3 finite numbers (m), got {value!r}")
            checked[key] = tuple(target.tolist())
            continue
        number = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)
        if not number or not math.isfinite(value) or (key == "distance" and value <= 0):
            kind = "a positive number of metres" if key == "distance" else "a finite number of degrees"
            raise ValueError(f"camera: {key}: expected {kind}, got {value!r}")
        checked[key] = float(value)
    return checked


def changed_camera(camera: Camera, changes: Mapping[str, Any]) -> Camera:
    """`camera` with the entries of `changes` (checked by `camera_changes`) in place of its own."""
    target, distance, yaw, pitch = camera
    return (
        tuple(changes.get("target", target)),
        changes.get("distance", distance),
        changes.get("yaw", yaw),
        changes.get("pitch", pitch),
    )


def camera_image(client_id: int, camera: Camera, width: int, height: int) -> np.ndarray:
    """An RGB image (height x width x 3, uint8) of the client's scene seen from `camera`."""
    view, projection = _camera_matrices(camera, width, height)
    _, _, rgba, _, _ = pybullet.getCameraImage(
        width, height, view, projection, renderer=pybullet.ER_TINY_RENDERER, physicsClientId=client_id
    )
    return np.asarray(rgba, dtype=np.uint8).reshape(height, width, 4)[:, :, :3]


def project(camera: Camera, width: int, height: int, point) -> tuple[float, float]:
    """The pixel (column, row) at which `camera_image` shows the world point `point`."""
    view, projection = (np.reshape(matrix, (4, 4)).T for matrix in _camera_matrices(camera, width, height))
    clip = projection @ view @ np.r_[np.asarray(point, dtype=float), 1.0]
    x, y = clip[:2] / clip[3]
    return (x + 1.0) / 2.0 * width, (1.0 - y) / 2.0 * height


def image_size(width: int, height: int) -> tuple[int, int]:
    """`(width, height)` checked to be positive whole numbers of pixels."""
    for name, value in (("width", width), ("height", height)):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value <= 0:
            raise ValueError(f"{name}: expected a positive whole number of pixels, got {value!r}")
    return int(width), int(height)


def add_marker(client_id: int, position, rgba: Sequence[float], radius: float) -> int:
    """A visual-only sphere at `position`: mass 0 and no collision shape, so physics ignores it."""
    visual = pybullet.createVisualShape(
        pybullet.GEOM_SPHERE, radius=radius, rgbaColor=list(rgba), physicsClientId=client_id
    )
    return pybullet.createMultiBody(
        baseMass=0.0,
        baseCollisionShapeIndex=-1,
        baseVisualShapeIndex=visual,
        basePosition=list(position),
        physicsClientId=client_id,
    )


def add_visual_boxes(client_id: int, boxes: Sequence[tuple[Sequence[float], Sequence[float]]], rgba) -> int:
    """A visual-only body of boxes, each `(half extents, centre)` in world coordinates at the origin."""
    visual = pybullet.createVisualShapeArray(
        [pybullet.GEOM_BOX] * len(boxes),
        halfExtents=[list(extents) for extents, _ in boxes],
        visualFramePositions=[list(centre) for _, centre in boxes],
        rgbaColors=[list(rgba)] * len(boxes),
        physicsClientId=client_id,
    )
    return pybullet.createMultiBody(0.0, -1, visual, [0, 0, 0], physicsClientId=client_id)


def move_body(client_id: int, body_id: int, position) -> None:
    pybullet.resetBasePositionAndOrientation(body_id, list(position), [0, 0, 0, 1], physicsClientId=client_id)


def chain_joints(robot: LoadedRobot) -> dict[str, bool]:
    """The joints of the robot's chain (j0..j6, or the hopper's three) -> whether each is actuated."""
    names = HOPPER_JOINTS if robot.spec.family == "hopper" else MANIPULATOR_JOINTS
    return {name: name in robot.spec.actuated_joints for name in names if name in robot.joints}


def joint_position(robot: LoadedRobot, name: str) -> np.ndarray:
    """World position of joint `name` (the origin of its child link's frame)."""
    state = pybullet.getLinkState(
        robot.body_id, robot.joints[name], computeForwardKinematics=True, physicsClientId=robot.client_id
    )
    return np.array(state[4])


def pose_robot(robot: LoadedRobot, pose: Mapping[str, float] = DISPLAY_POSE) -> None:
    """Teleports the actuated joints to `pose` (0 for a joint it does not name)."""
    robot.reset_joint_state([pose.get(name, 0.0) for name in robot.spec.actuated_joints])


def render_robot(spec: RobotSpec, tool: str = "gripper", width: int = 480, height: int = 360) -> np.ndarray:
    """An RGB image (height x width x 3, uint8) of the robot in `DISPLAY_POSE`, joints marked.

    Links are grey (the tool darker); every joint of the chain carries a sphere, orange where
    the robot actuates it and blue where its type removed it.
    """
    width, height = image_size(width, height)
    client_id = connect()
    try:
        robot = load_robot(spec, client_id, tool)
        for name, link in robot.links.items():
            if not name.endswith("_rotor"):
                rgba = TOOL_RGBA if name in _TOOL_LINKS else LINK_RGBA
                pybullet.changeVisualShape(robot.body_id, link, rgbaColor=list(rgba), physicsClientId=client_id)
        pybullet.changeVisualShape(robot.body_id, -1, rgbaColor=list(LINK_RGBA), physicsClientId=client_id)
        pose_robot(robot)
        if spec.family == "hopper":
            pybullet.resetJointState(
                robot.body_id, robot.joints["rootz"], standing_height(spec), physicsClientId=client_id
            )
            camera = HOPPER_CAMERA
        else:
            camera = MANIPULATOR_CAMERA
        for name, actuated in chain_joints(robot).items():
            rgba = ACTUATED_RGBA if actuated else REMOVED_RGBA
            add_marker(client_id, joint_position(robot, name), rgba, MARKER_RADIUS)
        image = camera_image(client_id, camera, width, height)
    finally:
        pybullet.disconnect(client_id)
    return image


def tile_label(spec: RobotSpec) -> tuple[str, str]:
    """The two lines of a grid tile: `type X, N DOF` and the removed joints."""
    kind = robot_type(spec.robot_type)
    if kind.family == "hopper":
        return f"hopper, {kind.dof} DOF", "planar, 3 root joints"
    removed = [name for name in MANIPULATOR_JOINTS if name not in kind.actuated_joints]
    details = "removed: " + ", ".join(removed) if removed else "no joint removed"
    if kind.template_arguments.get("collapsed") == "true":
        details += "; offsets collapsed"
    if kind.template_arguments.get("arm") == "fetch_like":
        details = "Fetch-like arm, no joint removed"
    return f"type {kind.name}, {kind.dof} DOF", details


def _font(size: int):
    from PIL import ImageFont

    try:
        return ImageFont.load_default(size=size)
    except TypeError:  # Pillow < 10.1: one small bitmap font
        return ImageFont.load_default()


def render_grid(
    specs: Sequence[RobotSpec],
    labels: Sequence[str] | None = None,
    columns: int = 4,
    width: int = 360,
    height: int = 270,
    tool: str = "gripper",
) -> np.ndarray:
    """One labelled tile per robot (`render_robot`), `columns` tiles a row, with a legend below.

    The manipulators carry `tool`; hoppers have none.

    A tile's title is its entry of `labels` (default: `type X, N DOF`), with the removed joints
    on a second line.
    """
    from PIL import Image, ImageDraw

    rows = -(-len(specs) // columns)
    canvas = Image.new("RGB", (columns * width, rows * height + LEGEND_HEIGHT), "white")
    title_font, detail_font = _font(max(12, height // 12)), _font(max(10, height // 18))
    for index, spec in enumerate(specs):
        title, details = tile_label(spec)
        if labels is not None:
            title = labels[index]
        own_tool = tool if spec.family == "manipulator" else "gripper"
        tile = Image.fromarray(render_robot(spec, own_tool, width=width, height=height))
        draw = ImageDraw.Draw(tile)
        draw.text((10, 6), title, fill=(0, 0, 0), font=title_font)
        draw.text((10, 10 + height // 12), details, fill=(70, 70, 70), font=detail_font)
        draw.rectangle((0, 0, width - 1, height - 1), outline=(200, 200, 200))
        canvas.paste(tile, ((index % columns) * width, (index // columns) * height))
    _draw_legend(ImageDraw.Draw(canvas), rows * height)
    return np.asarray(canvas)


def _draw_legend(draw, top: int) -> None:
    font, small = _font(20), _font(15)
    y = top + 12
    x = 14
    for rgba, text in ((ACTUATED_RGBA, "actuated joint"), (REMOVED_RGBA, "removed joint (fixed at 0)")):
        colour = tuple(int(255 * c) for c in rgba[:3])
        draw.ellipse((x, y + 2, x + 18, y + 20), fill=colour)
        draw.text((x + 26, y), text, fill=(0, 0, 0), font=font)
        x += 36 + int(draw.textlength(text, font=font))
    pose = ", ".join(f"{name} {DISPLAY_POSE[name]:g}" for name in MANIPULATOR_JOINTS)
    draw.text(
        (14, y + 30),
        f"Every arm at the same joint angles (rad): {pose}; a removed joint stays at 0.",
        fill=(70, 70, 70),
        font=small,
    )


def save_png(image: np.ndarray, path: str | Path) -> Path:
    from PIL import Image

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    Image.fromarray(image).save(path)
    return path
