"""`env.render()`: frames of the configured size, the goal and the hole marked, the whole arm in
the peg task's frame, the camera option, physics untouched."""

import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import hcp_bench  # noqa: F401  (registers the ids)
from hcp_bench.definition import HOLE_DEPTH, HOLE_SIZE
from hcp_bench.envs.base import RENDER_HEIGHT, RENDER_WIDTH
from hcp_bench.sim.bullet import pybullet
from hcp_bench.sim.render import (
    LINK_MARGIN,
    arm_reach,
    arm_scene_camera,
    chain_joints,
    framing_distance,
    joint_position,
    project,
)
from hcp_bench.sim.robot_model import RobotModel

ROBOT = "I-test-0000"


def _make(env_id, **kwargs):
    robot = "hopper-test-0001" if "Hopper" in env_id else ROBOT
    return gymnasium.make(env_id, robot=kwargs.pop("robot", robot), render_mode="rgb_array", **kwargs)


def _green(frame: np.ndarray) -> np.ndarray:
    """Pixels of the goal marker (GOAL_RGBA, shaded)."""
    r, g, b = (frame[..., i].astype(int) for i in range(3))
    return (g > r + 60) & (g > b + 40)


@pytest.mark.parametrize("env_id", ["hcp_bench/Reacher-v0", "hcp_bench/PegInsertion-v0", "hcp_bench/Hopper-v0"])
def test_frames_have_the_configured_size(env_id):
    env = _make(env_id, width=200, height=150)
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (150, 200, 3) and frame.dtype == np.uint8
    env.close()
    env = _make(env_id)
    env.reset(seed=0)
    assert env.render().shape == (RENDER_HEIGHT, RENDER_WIDTH, 3)
    env.close()


def test_no_render_mode_renders_nothing():
    env = gymnasium.make("hcp_bench/Reacher-v0", robot=ROBOT)
    env.reset(seed=0)
    assert env.render() is None
    env.close()


def test_a_bad_frame_size_is_refused():
    with pytest.raises(ValueError, match="width: expected a positive whole number of pixels, got 0"):
        gymnasium.make("hcp_bench/Reacher-v0", robot=ROBOT, render_mode="rgb_array", width=0)


def test_the_goal_marker_is_drawn_at_the_goal_and_moves_with_it():
    env = _make("hcp_bench/Reacher-v0")
    centres = []
    for seed in (0, 3):
        env.reset(seed=seed)
        goal = env.unwrapped.goal
        rows, columns = np.nonzero(_green(env.render()))
        assert len(rows) >= 8, f"seed {seed}: the goal marker is not in the frame"
        expected = project(env.unwrapped.render_camera(), RENDER_WIDTH, RENDER_HEIGHT, goal)
        assert (columns.mean(), rows.mean()) == pytest.approx(expected, abs=2.0)
        centres.append(expected)
    assert np.linalg.norm(np.subtract(*centres)) > 10, "the two goals are apart in the frame"
    env.close()


def _dark_or_goal(frame, camera, point, half: int) -> np.ndarray:
    """The (2 half + 1)-pixel square of `frame` at `point`: where it shows the hole's dark lining
    (or the goal marker inside it)."""
    height, width = frame.shape[:2]
    column, row = (round(value) for value in project(camera, width, height, point))
    mouth = frame[row - half : row + half + 1, column - half : column + half + 1].astype(int)
    return (mouth.sum(axis=-1) < 200) | _green(mouth)


@pytest.mark.parametrize("hole", ["fixed", "random"])
def test_the_hole_is_dark_in_the_frame(hole):
    """Up close through the camera option, the hole's mouth is dark all over; at 640 x 480 from
    the default camera (which holds the arm's whole reach, so that the hole is some 8 x 5
    pixels for this arm, its far wall above its centre) a dark patch lies at it."""
    env = _make("hcp_bench/PegInsertion-v0", hole=hole, width=640, height=480)
    env.reset(seed=1)
    scene = env.unwrapped
    assert _dark_or_goal(env.render(), scene.render_camera(), scene.hole_centre, half=4).sum() >= 16
    env.close()
    close_up = {"target": (0.6, 0.0, 0.05), "distance": 0.8}
    env = _make("hcp_bench/PegInsertion-v0", hole=hole, camera=close_up)
    env.reset(seed=1)
    scene = env.unwrapped
    assert scene.render_camera() == ((0.6, 0.0, 0.05), 0.8, 30.0, -30.0)  # the default's yaw and pitch
    assert _dark_or_goal(env.render(), scene.render_camera(), scene.hole_centre, half=2).all()
    env.close()


BIG_ARMS = ["I-val-0075", "E-train-0027", "B-test-0610", "fetch_like-test-0000", "A-test-0492"]
"""The arm with the longest chain of the bank (I, 7 DOF: 1.88 m of offsets from j0 to the peg's
bottom), the longest of type E, the one reaching farthest in a random sweep (B), the Fetch-like
(its base 0.18 m higher) and a long 5-DOF arm (A)."""
SMALL_ARMS = ["J-val-0075", "C-test-0915"]
"""The two arms of the bank with the shortest reach (`arm_reach`: 0.97 m and 1.01 m with the
peg), whose views are the closest."""


def _scene_points(scene) -> dict[str, np.ndarray]:
    """The base, every joint of the chain (removed ones too), the peg's bottom and the hole's
    eight corners (its mouth and its floor), in world coordinates."""
    robot = scene.robot
    points = {"base": np.array(pybullet.getBasePositionAndOrientation(robot.body_id, robot.client_id)[0])}
    points.update({name: joint_position(robot, name) for name in chain_joints(robot)})
    points["peg bottom"] = robot.poi_position()
    half = HOLE_SIZE / 2
    for dx in (-half, half):
        for dy in (-half, half):
            for depth in (0.0, HOLE_DEPTH):
                points[f"hole corner {dx:+} {dy:+} -{depth}"] = scene.hole_centre + np.array([dx, dy, -depth])
    return points


@pytest.mark.parametrize("robot", BIG_ARMS + SMALL_ARMS)
@pytest.mark.parametrize("width,height", [(640, 480), (240, 320)])
def test_the_peg_frame_holds_the_whole_arm_the_peg_and_the_hole(robot, width, height):
    """Fully extended (q = 0, the start) and in random poses over the joints' whole ranges, on
    either table of `hole="random"`, every joint, the base, the peg's bottom and the hole's
    corners project inside the frame that the arm's own reach sets, in landscape and in
    portrait, for the largest arms and the smallest."""
    env = _make("hcp_bench/PegInsertion-v0", robot=robot, hole="random", width=width, height=height)
    scene, rng = env.unwrapped, np.random.default_rng(0)
    for seed in (0, 1):
        env.reset(seed=seed)
        model = RobotModel(scene.robot_spec, "peg")
        poses = [np.zeros(model.dof)] + [rng.uniform(model.lower, model.upper) for _ in range(6)]
        for pose, q in enumerate(poses):
            scene.robot.reset_joint_state(q)
            camera = scene.render_camera()
            for name, point in _scene_points(scene).items():
                column, row = project(camera, width, height, point)
                assert 0 <= column < width and 0 <= row < height, f"{robot}, pose {pose}: {name} at {column, row}"
    assert env.render().shape == (height, width, 3)
    env.close()


def test_the_peg_view_frames_the_current_arms_reach():
    """The default view looks at the current arm's first joint from the distance at which its
    reach (and the links' radius) just fits the frame: it moves in for a small arm, so that the
    hole is about twice as large as for the largest arm (some 6 pixels wide at 640 x 480, as
    every arm had it when the view held the reach of the bank's largest). Before the first
    reset, the view holds the reach of every arm of the bank."""
    env = _make("hcp_bench/PegInsertion-v0", robot=BIG_ARMS[0], width=640, height=480)
    scene = env.unwrapped
    assert scene.render_camera() == arm_scene_camera(640, 480)
    hole_widths = {}
    for robot in (BIG_ARMS[0], SMALL_ARMS[0], "fetch_like-test-0000"):
        env.reset(seed=0, options={"robot": robot})
        target, distance, _, _ = camera = scene.render_camera()
        np.testing.assert_allclose(target, joint_position(scene.robot, "j0"), atol=1e-6)
        reach = arm_reach(scene.robot_spec, "peg")
        assert distance == pytest.approx(framing_distance(reach.radius + LINK_MARGIN, 640, 480))
        corners = [scene.hole_centre + np.array([dx, dy, 0.0]) for dx in (-0.02, 0.02) for dy in (-0.02, 0.02)]
        columns = [project(camera, 640, 480, corner)[0] for corner in corners]
        hole_widths[robot] = max(columns) - min(columns)
    assert hole_widths[SMALL_ARMS[0]] > 1.8 * hole_widths[BIG_ARMS[0]] > 10
    env.close()


@pytest.mark.parametrize("env_id", ["hcp_bench/Reacher-v0", "hcp_bench/PegInsertion-v0"])
def test_the_camera_option_changes_the_view_and_the_frame(env_id):
    default = _make(env_id)
    moved = _make(env_id, camera={"yaw": 120.0, "distance": 2.5})
    for env in (default, moved):
        env.reset(seed=0)
    target, distance, yaw, pitch = default.unwrapped.render_camera()
    assert moved.unwrapped.render_camera() == (target, 2.5, 120.0, pitch)
    assert np.abs(default.render().astype(int) - moved.render().astype(int)).sum() > 0
    default.close()
    moved.close()


def test_the_hoppers_camera_follows_it_unless_the_option_fixes_the_target():
    env = _make("hcp_bench/Hopper-v0", camera={"distance": 5.0})
    env.reset(seed=0)
    scene = env.unwrapped
    follows = scene.render_camera()
    assert follows[1] == 5.0 and follows[0] == scene._camera()[0]
    fixed = _make("hcp_bench/Hopper-v0", camera={"target": [1, 0, 0.8]})
    fixed.reset(seed=0)
    assert fixed.unwrapped.render_camera()[0] == (1.0, 0.0, 0.8)
    env.close()
    fixed.close()


@pytest.mark.parametrize(
    "camera, message",
    [
        ({"dist": 2.0}, "camera: unknown key 'dist'; expected some of target, distance, yaw, pitch"),
        ({"distance": 0}, "camera: distance: expected a positive number of metres, got 0"),
        ({"yaw": "left"}, "camera: yaw: expected a finite number of degrees, got 'left'"),
        ({"pitch": float("nan")}, "camera: pitch: expected a finite number of degrees, got nan"),
        ({"target": (0.6, 0.0)}, r"camera: target: expected 3 finite numbers \(m\), got \(0.6, 0.0\)"),
        ("side", "camera: expected a dict of some of target, distance, yaw, pitch, got 'side'"),
    ],
)
def test_a_bad_camera_option_is_refused_in_one_line(camera, message):
    for env_id in ("hcp_bench/Reacher-v0", "hcp_bench/PegInsertion-v0", "hcp_bench/Hopper-v0"):
        with pytest.raises(ValueError, match=message):
            _make(env_id, camera=camera)


@pytest.mark.parametrize(
    "env_id,kwargs", [("hcp_bench/Reacher-v0", {}), ("hcp_bench/PegInsertion-v0", {"hole": "random"})]
)
def test_rendering_does_not_change_the_physics(env_id, kwargs):
    """Markers are visual only: an env rendered at every step follows the unrendered one exactly."""
    split = "reacher-E" if "Reacher" in env_id else "peg-random-E"
    plain = gymnasium.make(env_id, split=split, pool="train", **kwargs)
    shown = gymnasium.make(env_id, split=split, pool="train", render_mode="rgb_array", width=48, height=36, **kwargs)
    actions = np.random.default_rng(0).uniform(-1, 1, (2, 15, 7))
    for episode in range(2):
        first, _ = plain.reset(seed=episode)
        second, _ = shown.reset(seed=episode)
        assert plain.unwrapped.robot_spec == shown.unwrapped.robot_spec
        for action in actions[episode]:
            shown.render()
            for key in first:
                np.testing.assert_array_equal(first[key], second[key])
            first, *_ = plain.step(action)
            second, *_ = shown.step(action)
    assert not _markers(plain.unwrapped), "an env that does not render has no markers"
    scene = shown.unwrapped
    assert _markers(scene), "the rendered env has its markers"
    for body in _markers(scene):
        assert pybullet.getCollisionShapeData(body, -1, physicsClientId=scene.client_id) == ()
        assert pybullet.getDynamicsInfo(body, -1, physicsClientId=scene.client_id)[0] == 0.0
    plain.close()
    shown.close()


def _markers(env) -> list[int]:
    """The bodies of the env's client other than the robot and the table."""
    count = pybullet.getNumBodies(physicsClientId=env.client_id)
    bodies = [pybullet.getBodyUniqueId(i, physicsClientId=env.client_id) for i in range(count)]
    return [body for body in bodies if body not in (env.robot.body_id, getattr(env, "table_id", None))]


@pytest.mark.parametrize("env_id", ["hcp_bench/Reacher-v0", "hcp_bench/PegInsertion-v0", "hcp_bench/Hopper-v0"])
def test_gymnasiums_checker_passes_with_its_render_and_close_checks(env_id):
    """Its render check draws a frame of the env and of one made anew from the spec in every
    declared mode; its close check closes an env twice. Nothing is warned but the hopper's
    unbounded observation entries (its root's x, which has no bound)."""
    env = _make(env_id)
    with warnings.catch_warnings(record=True) as warned:
        warnings.simplefilter("always")
        check_env(env.unwrapped, skip_render_check=False, skip_close_check=False)
    messages = [str(warning.message) for warning in warned]
    if "Hopper" in env_id:
        assert messages and all("infinity" in message for message in messages), messages
    else:
        assert messages == []
    env.close()
