"""Task specifics: the peg meets a real hole, the hopper is Gym's, starts and goals are right."""

import gymnasium
import numpy as np
import pytest

import hcp_bench  # noqa: F401
from hcp_bench.envs.peg_insertion import HOLE_SIZE, TABLE_TOP
from hcp_bench.envs.reacher import GOAL_BOX, START_BOX
from tests.conftest import nominal_spec

UP = np.array([0.0, 0.0, 1.0])


def _press_peg_down(env, xy):
    """Holds the peg upright over `xy` and pushes it down to 0.05 m below the table top."""
    model = env.robot_model()
    rng = np.random.default_rng(0)
    q = model.inverse_kinematics(np.r_[xy, TABLE_TOP + 0.05], rng, axis=UP, weights=None)
    env.robot.reset_joint_state(q)
    target = model.inverse_kinematics(np.r_[xy, TABLE_TOP - 0.05], rng, initial=q, axis=UP)
    assert target is not None
    for _ in range(100):
        q, qd = env.robot.joint_state()
        torque = model.mass_matrix(q) @ (100 * (target - q) - 20 * qd) + model.nonlinear_effects(q, qd)
        env.step(np.clip(torque / env.robot.torque_limits, -1, 1))
    return env.robot.poi_position()


def test_the_peg_goes_into_the_hole_and_not_through_the_table():
    env = gymnasium.make("hcp_bench/PegInsertion-v0", robot=nominal_spec("I")).unwrapped
    env.reset(seed=0)
    centre = env.hole_centre[:2]
    into_hole = _press_peg_down(env, centre)
    assert into_hole[2] < TABLE_TOP - 0.04  # deep in the hole
    on_table = _press_peg_down(env, centre + [0.0, 2 * HOLE_SIZE])
    assert on_table[2] > TABLE_TOP - 0.003  # stopped by the table top


def test_random_hole_moves_the_table_and_the_goal():
    env = gymnasium.make("hcp_bench/PegInsertion-v0", hole="random", robot="I-test-0000").unwrapped
    goals = []
    for seed in range(4):
        env.reset(seed=seed)
        goals.append(env.goal)
        np.testing.assert_allclose(env.goal, env.hole_centre - [0, 0, 0.05])
    goals = np.array(goals)
    assert np.all(goals.std(axis=0) > 0.01) and np.all(np.abs(goals - [0.6, 0.0, 0.0]) <= 0.1 + 1e-12)
    fixed = gymnasium.make("hcp_bench/PegInsertion-v0", robot="I-test-0000").unwrapped
    fixed.reset(seed=1)
    np.testing.assert_allclose(fixed.goal, [0.6, 0.0, 0.0])
    np.testing.assert_allclose(fixed.robot.joint_state()[0], 0.0, atol=1e-12)  # the horizontal start


@pytest.mark.parametrize("robot", ["A-test-0010", "F-test-0011", "I-test-0012", "fetch_like-test-0013"])
def test_reacher_starts_by_inverse_kinematics_in_the_start_box(robot):
    env = gymnasium.make("hcp_bench/Reacher-v0", robot=robot).unwrapped
    for seed in range(3):
        observation, _ = env.reset(seed=seed)
        start = observation["achieved_goal"]
        assert np.all(start >= START_BOX[0] - 1e-3) and np.all(start <= START_BOX[1] + 1e-3)
        goal = observation["desired_goal"]
        assert np.all(goal >= GOAL_BOX[0]) and np.all(goal <= GOAL_BOX[1])
        q, qd = env.robot.joint_state()
        model = env.robot_model()
        assert np.all(q >= model.lower - 1e-9) and np.all(q <= model.upper + 1e-9) and np.all(qd == 0)


def test_hopper_reward_termination_and_observation_follow_gym():
    env = gymnasium.make("hcp_bench/Hopper-v0", robot="hopper-test-0000").unwrapped
    observation, _ = env.reset(seed=0)
    assert observation.shape == (11,)
    height = env.robot_spec.link_lengths
    assert observation[0] == pytest.approx(0.1 + height["leg"] + height["thigh"] + height["torso"] / 2, abs=0.006)
    action = np.array([0.3, -0.2, 0.1], dtype=np.float32)
    x_before = env._state()[0][0]
    observation, reward, terminated, _, info = env.step(action)
    velocity = (info["x_position"] - x_before) / 0.008
    assert reward == pytest.approx(velocity + 1.0 - 1e-3 * float(action @ action))
    assert not terminated
    # a falling hopper: the torso drops below 0.7 m and the episode ends
    for _ in range(300):
        observation, reward, terminated, _, _ = env.step(np.zeros(3, dtype=np.float32))
        if terminated:
            break
    assert terminated and (observation[0] <= 0.7 or abs(observation[1]) >= 0.2)
    assert np.all(np.abs(observation[5:]) <= 10.0)


def test_hopper_stands_on_the_floor():
    env = gymnasium.make("hcp_bench/Hopper-v0", robot="hopper-test-0003").unwrapped
    env.reset(seed=0)
    for _ in range(20):
        env.step(np.zeros(3, dtype=np.float32))
    foot_height = env.robot.poi_position()[2]
    assert foot_height == pytest.approx(0.06, abs=0.01)  # the foot's radius above the floor
