"""`env.render()`: frames of the configured size, the goal and the hole marked, physics untouched."""

import gymnasium
import numpy as np
import pytest

import hcp_bench  # noqa: F401  (registers the ids)
from hcp_bench.envs.base import RENDER_HEIGHT, RENDER_WIDTH
from hcp_bench.sim.bullet import pybullet
from hcp_bench.sim.render import project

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
        expected = project(env.unwrapped._camera(), RENDER_WIDTH, RENDER_HEIGHT, goal)
        assert (columns.mean(), rows.mean()) == pytest.approx(expected, abs=2.0)
        centres.append(expected)
    assert np.linalg.norm(np.subtract(*centres)) > 10, "the two goals are apart in the frame"
    env.close()


@pytest.mark.parametrize("hole", ["fixed", "random"])
def test_the_hole_is_dark_in_the_frame(hole):
    env = _make("hcp_bench/PegInsertion-v0", hole=hole)
    env.reset(seed=1)
    frame = env.render()
    column, row = project(env.unwrapped._camera(), RENDER_WIDTH, RENDER_HEIGHT, env.unwrapped.hole_centre)
    mouth = frame[round(row) - 2 : round(row) + 3, round(column) - 2 : round(column) + 3].astype(int)
    dark = mouth.sum(axis=-1) < 200
    assert (dark | _green(mouth)).all(), "the hole's mouth shows its dark lining (or the goal inside it)"
    env.close()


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
