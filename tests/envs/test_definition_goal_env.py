"""The manipulator tasks as the benchmark defines them (reference 2), each number stated here.

Success is the point of interest within 0.02 m of the goal, read at the step it reports; the
reward is `sgn(0.02 - distance) - 0.1 |a|^2` over the robot's real action entries; the
observation adds U[-0.02, 0.02] to each joint angle and velocity and leaves the simulator as it
was; the reacher's goal is drawn in x [0.3, 0.6], y [-0.3, 0.3], z [-0.1, 0.3], each axis on its
own.
"""

import gymnasium
import numpy as np
import pytest
from scipy.stats import kstest, pearsonr

import hcp_bench  # noqa: F401  (registers the ids)
from hcp_bench.robots.types import MAX_JOINTS
from hcp_bench.sim.bullet import pybullet

SUCCESS = 0.02
BETA = 0.1
NOISE = 0.02
GOAL_LOW, GOAL_HIGH = np.array([0.3, -0.3, -0.1]), np.array([0.6, 0.3, 0.3])

GOAL_ENVS = [
    ("hcp_bench/Reacher-v0", {}, "I-test-0000"),
    ("hcp_bench/PegInsertion-v0", {"hole": "fixed"}, "E-test-0001"),
]
GOAL_ENV_IDS = ["reacher", "peg"]


def _make(env_id, kwargs, robot):
    return gymnasium.make(env_id, robot=robot, **kwargs)


def _actions(steps, seed=0):
    return np.random.default_rng(seed).uniform(-0.4, 0.4, (steps, MAX_JOINTS)).astype(np.float32)


def _poi(env) -> np.ndarray:
    """The point of interest's world position, asked of PyBullet directly."""
    robot = env.unwrapped.robot
    state = pybullet.getLinkState(
        robot.body_id, robot.poi_link, computeForwardKinematics=True, physicsClientId=robot.client_id
    )
    return np.array(state[4])


def _trajectory(env, actions, seed):
    """The point of interest after each step of `actions` from the reset of `seed`."""
    env.reset(seed=seed)
    points = []
    for action in actions:
        env.step(action)
        points.append(_poi(env))
    return np.array(points)


# -- success -------------------------------------------------------------------------------------
@pytest.mark.parametrize("distance, success", [(0.0199, True), (0.0201, False)])
@pytest.mark.parametrize("env_id, kwargs, robot", GOAL_ENVS, ids=GOAL_ENV_IDS)
def test_success_is_the_poi_within_two_centimetres_of_the_goal(env_id, kwargs, robot, distance, success):
    env = _make(env_id, kwargs, robot)
    action = _actions(1)[0]
    (poi,) = _trajectory(env, [action], seed=0)
    env.reset(seed=0)  # the same episode again, with the goal `distance` from where the step ends
    direction = np.array([1.0, -2.0, 2.0]) / 3.0
    env.unwrapped.goal = poi + distance * direction
    observation, reward, _, _, info = env.step(action)
    np.testing.assert_array_equal(observation["achieved_goal"], poi)
    assert np.linalg.norm(observation["achieved_goal"] - observation["desired_goal"]) == pytest.approx(distance)
    assert info["is_success"] is success
    dof = env.unwrapped.robot.dof
    penalty = BETA * float(action[:dof].astype(float) @ action[:dof].astype(float))
    assert info["action_penalty"] == pytest.approx(penalty)
    expected = (1.0 if success else -1.0) - penalty
    assert reward == pytest.approx(expected)
    achieved, desired = observation["achieved_goal"], observation["desired_goal"]
    assert env.compute_reward(achieved, desired, info) == pytest.approx(expected)


@pytest.mark.parametrize("env_id, kwargs, robot", GOAL_ENVS, ids=GOAL_ENV_IDS)
def test_compute_reward_changes_sign_at_two_centimetres(env_id, kwargs, robot):
    env = _make(env_id, kwargs, robot)
    achieved = np.zeros((4, 3))
    desired = np.array([[0.0199, 0, 0], [0, -0.0199, 0], [0, 0, 0.0201], [-0.0201, 0, 0]])
    rewards = env.compute_reward(achieved, desired, [{"action_penalty": 0.0}] * 4)
    np.testing.assert_array_equal(rewards, [1.0, 1.0, -1.0, -1.0])


@pytest.mark.parametrize("env_id, kwargs, robot", GOAL_ENVS, ids=GOAL_ENV_IDS)
def test_is_success_and_the_reward_are_those_of_the_step_they_come_with(env_id, kwargs, robot):
    """A rollout whose goal is a point its own trajectory passes: the flag goes on and off, and
    at every step it is the distance that PyBullet gives at that step, never the one before."""
    env = _make(env_id, kwargs, robot)
    actions = _actions(40, seed=1)
    goal = _trajectory(env, actions, seed=2)[20]
    env.reset(seed=2)
    env.unwrapped.goal = goal.copy()
    dof = env.unwrapped.robot.dof
    flags, expected = [], []
    for action in actions:
        _, reward, terminated, truncated, info = env.step(action)
        distance = float(np.linalg.norm(_poi(env) - goal))
        real = action[:dof].astype(float)
        assert info["distance"] == pytest.approx(distance, abs=1e-12)
        assert reward == pytest.approx(np.sign(SUCCESS - distance) - BETA * float(real @ real))
        assert not terminated and not truncated  # training episodes do not end at success
        flags.append(info["is_success"])
        expected.append(distance <= SUCCESS)
    assert flags == expected
    assert flags[20] and not all(flags)
    assert any(not before and after for before, after in zip(flags, flags[1:]))  # a step it comes on


# -- observation noise ---------------------------------------------------------------------------
def _noise(env, steps=150):
    """Observation minus the simulator's joint state, angles and velocities, over a rollout."""
    observation, _ = env.reset(seed=3)
    robot = env.unwrapped.robot
    dof = robot.dof
    angles, velocities = [], []
    for action in [None, *_actions(steps, seed=4)]:
        if action is not None:
            observation, *_ = env.step(action)
        q, qd = robot.joint_state()
        state = observation["observation"]
        angles.append(state[:dof] - q)
        velocities.append(state[MAX_JOINTS : MAX_JOINTS + dof] - qd)
        np.testing.assert_array_equal(state[dof:MAX_JOINTS], 0.0)  # padded slots: no noise
        np.testing.assert_array_equal(state[MAX_JOINTS + dof :], 0.0)
    return np.ravel(angles), np.ravel(velocities)


@pytest.mark.parametrize("env_id, kwargs, robot", GOAL_ENVS, ids=GOAL_ENV_IDS)
def test_the_observation_adds_uniform_noise_of_two_hundredths_to_each_joint_angle_and_velocity(env_id, kwargs, robot):
    env = _make(env_id, kwargs, robot)
    for noise in _noise(env):
        assert np.all(noise != 0.0)
        assert np.all(np.abs(noise) <= NOISE + 1e-12)
        assert noise.min() < -0.9 * NOISE and noise.max() > 0.9 * NOISE
        assert abs(noise.mean()) < 0.1 * NOISE
        assert noise.std() == pytest.approx(NOISE / np.sqrt(3), rel=0.1)  # U[-a, a] has std a / sqrt(3)
        assert kstest(noise, "uniform", args=(-NOISE, 2 * NOISE)).pvalue > 1e-3


@pytest.mark.parametrize("env_id, kwargs, robot", GOAL_ENVS, ids=GOAL_ENV_IDS)
def test_the_noise_stays_in_the_observation(env_id, kwargs, robot):
    """Two envs whose observations draw different noise keep the same simulator state."""
    first, second = _make(env_id, kwargs, robot), _make(env_id, kwargs, robot)
    first.reset(seed=5)
    second.reset(seed=5)
    second.unwrapped.np_random = np.random.default_rng(99)  # other noise from here on
    for action in _actions(30, seed=6):
        a, *_ = first.step(action)
        b, *_ = second.step(action)
        assert not np.array_equal(a["observation"], b["observation"])
        for state_a, state_b in zip(first.unwrapped.robot.joint_state(), second.unwrapped.robot.joint_state()):
            np.testing.assert_array_equal(state_a, state_b)
    if env_id == "hcp_bench/PegInsertion-v0":  # it starts at q = 0 exactly: no noise in the start state
        first.reset(seed=7)
        q, qd = first.unwrapped.robot.joint_state()
        np.testing.assert_array_equal(q, 0.0)
        np.testing.assert_array_equal(qd, 0.0)


# -- the reacher's goal --------------------------------------------------------------------------
def test_the_reachers_goal_axes_are_independent_and_each_covers_its_range():
    env = _make("hcp_bench/Reacher-v0", {}, "I-test-0000")
    goals = np.array([env.reset(seed=seed)[0]["desired_goal"] for seed in range(300)])
    np.testing.assert_array_equal(goals, [env.reset(seed=seed)[0]["desired_goal"] for seed in range(300)])
    unit = (goals - GOAL_LOW) / (GOAL_HIGH - GOAL_LOW)  # each axis mapped to [0, 1]
    assert np.all(unit >= 0.0) and np.all(unit <= 1.0)
    assert np.all(unit.min(axis=0) < 0.05) and np.all(unit.max(axis=0) > 0.95)  # each axis spans its range
    for i, j in [(0, 1), (0, 2), (1, 2)]:
        assert np.abs(unit[:, i] - unit[:, j]).max() > 0.5  # off the box's diagonal
        assert abs(pearsonr(unit[:, i], unit[:, j]).statistic) < 0.25
