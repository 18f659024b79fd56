"""Properties of every registered env on robots of several types."""

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gymnasium_check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import hcp_bench  # noqa: F401  (registers the ids)
from hcp_bench.envs.registration import ENV_IDS
from hcp_bench.robots.types import MAX_JOINTS

MANIPULATOR_ROBOTS = ["A-test-0001", "E-test-0002", "I-test-0003", "J-test-0004", "fetch_like-test-0005"]
CASES = (
    [("hcp_bench/Reacher-v0", {}, robot) for robot in MANIPULATOR_ROBOTS]
    + [("hcp_bench/PegInsertion-v0", {"hole": "fixed"}, robot) for robot in MANIPULATOR_ROBOTS[:3]]
    + [("hcp_bench/PegInsertion-v0", {"hole": "random"}, "I-test-0006")]
    + [("hcp_bench/Hopper-v0", {}, robot) for robot in ("hopper-test-0001", "hopper-test-0002")]
)
IDS = [f"{env_id.split('/')[1]}-{kwargs.get('hole', '')}-{robot}" for env_id, kwargs, robot in CASES]


def _make(env_id, kwargs, robot, **extra):
    return gymnasium.make(env_id, robot=robot, **kwargs, **extra)


def test_every_registered_id_makes_an_env():
    for env_id in ENV_IDS:
        env = gymnasium.make(env_id)
        env.reset(seed=0)
        env.close()


@pytest.mark.parametrize("env_id,kwargs,robot", CASES, ids=IDS)
def test_checkers_pass(env_id, kwargs, robot):
    env = _make(env_id, kwargs, robot)
    gymnasium_check_env(env.unwrapped, skip_render_check=True)
    sb3_check_env(env.unwrapped, warn=False)
    env.close()


def _rollout(env, seed, steps=30):
    observation, _ = env.reset(seed=seed)
    env.action_space.seed(seed)
    trace = [observation]
    rewards = []
    for _ in range(steps):
        observation, reward, terminated, truncated, info = env.step(env.action_space.sample())
        trace.append(observation)
        rewards.append(reward)
        if terminated or truncated:
            break
    return trace, rewards


def _flatten(observation):
    if isinstance(observation, dict):
        return np.concatenate([np.ravel(observation[key]) for key in sorted(observation)])
    return np.asarray(observation)


@pytest.mark.parametrize("env_id,kwargs,robot", CASES, ids=IDS)
def test_same_seed_same_rollout_and_observations_in_space(env_id, kwargs, robot):
    first, second = _make(env_id, kwargs, robot), _make(env_id, kwargs, robot)
    (trace_a, rewards_a), (trace_b, rewards_b) = _rollout(first, 3), _rollout(second, 3)
    assert rewards_a == rewards_b
    for a, b in zip(trace_a, trace_b):
        np.testing.assert_array_equal(_flatten(a), _flatten(b))
        assert first.observation_space.contains(a)
    other, _ = _rollout(first, 4)
    assert not np.array_equal(_flatten(other[1]), _flatten(trace_a[1]))


@pytest.mark.parametrize("env_id,kwargs,robot", CASES, ids=IDS)
def test_no_observation_entry_is_constant(env_id, kwargs, robot):
    env = _make(env_id, kwargs, robot)
    trace, _ = _rollout(env, 0, steps=20)
    values = np.array([_flatten(o) for o in trace])
    if env_id == "hcp_bench/Hopper-v0":
        assert np.all(values.std(axis=0) > 0)
        return
    dof = env.unwrapped.robot.dof
    state = np.array([o["observation"] for o in trace])
    real = np.r_[np.arange(dof), MAX_JOINTS + np.arange(dof)]
    assert np.all(state[:, real].std(axis=0) > 0)
    assert np.all(state[:, np.setdiff1d(np.arange(2 * MAX_JOINTS), real)] == 0.0)  # padded slots
    assert np.all(np.array([o["achieved_goal"] for o in trace]).std(axis=0) > 0)


@pytest.mark.parametrize("env_id,kwargs,robot", [c for c in CASES if "Hopper" not in c[0]])
def test_compute_reward_on_a_batch_equals_the_step_rewards(env_id, kwargs, robot):
    env = _make(env_id, kwargs, robot)
    env.reset(seed=0)
    achieved, desired, infos, rewards = [], [], [], []
    for _ in range(15):
        observation, reward, _, _, info = env.step(env.action_space.sample())
        achieved.append(observation["achieved_goal"])
        desired.append(observation["desired_goal"])
        infos.append(info)
        rewards.append(reward)
    batch = env.unwrapped.compute_reward(np.array(achieved), np.array(desired), np.array(infos))
    np.testing.assert_allclose(batch, rewards)
    # the reward does not depend on the robot: another robot's env computes the same
    other = _make(env_id, kwargs, "H-test-0009")
    np.testing.assert_allclose(other.unwrapped.compute_reward(np.array(achieved), np.array(desired), infos), rewards)


def test_reward_and_success_on_the_goal():
    env = gymnasium.make("hcp_bench/Reacher-v0", robot="I-test-0000")
    goal = np.array([0.5, 0.0, 0.2])
    assert env.unwrapped.compute_reward(goal, goal + [0.0, 0.0, 0.01], {"action_penalty": 0.25}) == 0.75
    assert env.unwrapped.compute_reward(goal, goal + [0.0, 0.0, 0.03], {}) == -1.0


def test_eval_mode_ends_at_success_and_training_runs_200_steps():
    from hcp_bench.control import OracleController

    env = gymnasium.make("hcp_bench/Reacher-v0", robot="I-test-0000", mode="eval")
    oracle = OracleController(env)
    observation, _ = env.reset(seed=0)
    steps = 0
    terminated = truncated = False
    while not (terminated or truncated):
        observation, _, terminated, truncated, info = env.step(oracle.act(observation))
        steps += 1
    assert terminated and info["is_success"] and steps < 200
    train = gymnasium.make("hcp_bench/Reacher-v0", robot="I-test-0000")
    observation, _ = train.reset(seed=0)
    oracle = OracleController(train)
    steps = 0
    terminated = truncated = False
    while not (terminated or truncated):
        observation, _, terminated, truncated, info = train.step(oracle.act(observation))
        steps += 1
    assert truncated and not terminated and steps == 200


def test_robots_come_from_the_pool_and_can_be_forced():
    env = gymnasium.make("hcp_bench/Reacher-v0", split="reacher-E", pool="test:E")
    seen = set()
    for seed in range(5):
        _, info = env.reset(seed=seed)
        seen.add(info["robot_id"])
    assert all(robot.startswith("E-test-") for robot in seen) and len(seen) > 1
    _, info = env.reset(options={"robot": "E-test-0123"})
    assert info["robot_id"] == "E-test-0123"
    assert env.unwrapped.robot_index == 123


def test_more_damping_shows_as_less_speed():
    from dataclasses import replace

    from hcp_bench.robots.bank import load_bank

    base = load_bank().robot("I-test-0000")
    env = gymnasium.make("hcp_bench/Reacher-v0", robot=base)
    speeds = {}
    for damping in (0.5, 20.0):
        spec = replace(base, robot_id=f"damping-{damping}", damping=(damping,) * 7)
        env.reset(seed=0, options={"robot": spec})
        env.unwrapped.robot.reset_joint_state(np.full(7, 0.2), np.full(7, 1.0))
        env.step(np.full(7, 0.3, dtype=np.float32))
        speeds[damping] = np.abs(env.unwrapped.robot.joint_state()[1])
    assert np.linalg.norm(speeds[20.0]) < 0.9 * np.linalg.norm(speeds[0.5])
    assert np.sum(speeds[20.0] < speeds[0.5]) >= 5  # the heavy base joints decay slowest


@pytest.mark.parametrize(
    "kwargs,message",
    [
        ({"split": "reacher-Q"}, "unknown split 'reacher-Q'"),
        ({"split": "reacher-E", "pool": "test:Q"}, "no pool 'test:Q'"),
        ({"robot": "Z-test-0000"}, "no robot 'Z-test-0000'"),
        ({"split": "hopper"}, "split 'hopper' is for hopper, not reacher"),
        ({"robot": "hopper-test-0000"}, "is a hopper"),
        ({"mode": "play"}, "mode"),
    ],
)
def test_bad_construction_is_a_clear_error(kwargs, message):
    with pytest.raises(ValueError, match=message):
        gymnasium.make("hcp_bench/Reacher-v0", **kwargs)


def test_bad_actions_are_clear_errors():
    env = gymnasium.make("hcp_bench/Reacher-v0", robot="E-test-0000")
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"expected shape \(7,\), got \(6,\)"):
        env.step(np.zeros(6))
    with pytest.raises(ValueError, match="non-finite"):
        env.step(np.array([np.nan] + [0.0] * 6))
    with pytest.raises(ValueError, match="no robot 'nope'"):
        env.reset(options={"robot": "nope"})
