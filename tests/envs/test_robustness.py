"""Envs under misuse: failed resets, stepping too early, forced robots, caches and clients."""

import dataclasses
import gc
from pathlib import Path

import gymnasium
import numpy as np
import pytest
from gymnasium.error import ResetNeeded

import hcp_bench  # noqa: F401  (registers the ids)
from hcp_bench.envs import goal_env
from hcp_bench.envs.hopper import zero_action_return
from hcp_bench.envs.robot_pool import RobotPool, make_pool
from hcp_bench.robots.bank import RobotBank, load_bank
from hcp_bench.robots.splits import load_split
from hcp_bench.sim.bullet import pybullet
from hcp_bench.sim.robot_model import RobotModel

ENVS = [  # (env id, keyword arguments, a robot of another family, what the env needs)
    ("hcp_bench/Reacher-v0", {}, "hopper-test-0001", "the reacher env needs a manipulator"),
    ("hcp_bench/PegInsertion-v0", {"hole": "fixed"}, "hopper-test-0001", "the peg-fixed env needs a manipulator"),
    ("hcp_bench/Hopper-v0", {}, "E-test-0001", "the hopper env needs a hopper"),
]
ENV_IDS = ["reacher", "peg-fixed", "hopper"]


def _flatten(observation):
    if isinstance(observation, dict):
        return np.concatenate([np.ravel(observation[key]) for key in sorted(observation)])
    return np.asarray(observation)


def _bodies(env) -> int:
    return pybullet.getNumBodies(physicsClientId=env.unwrapped.client_id)


@pytest.mark.parametrize("env_id,kwargs,wrong_robot,needs", ENVS, ids=ENV_IDS)
@pytest.mark.parametrize("form", ["id", "spec", "unknown id"])
def test_a_failed_forced_reset_leaves_the_env_as_it_was(env_id, kwargs, wrong_robot, needs, form):
    request = {"id": wrong_robot, "spec": load_bank().robot(wrong_robot), "unknown id": "Z-test-0000"}[form]
    message = "no robot 'Z-test-0000'" if form == "unknown id" else f"robot '{wrong_robot}' is a .*; {needs}"
    tried, untouched = (gymnasium.make(env_id, **kwargs) for _ in range(2))
    action = np.full(tried.action_space.shape, 0.2, dtype=np.float32)
    for env in (tried, untouched):
        env.reset(seed=0)
        env.step(action)
    robot, body = tried.unwrapped.robot_spec, tried.unwrapped.robot.body_id
    with pytest.raises(ValueError, match=message):
        tried.reset(seed=123, options={"robot": request})
    assert tried.unwrapped.robot_spec == robot and tried.unwrapped.robot.body_id == body
    for _ in range(3):
        got, expected = tried.step(action), untouched.step(action)
        np.testing.assert_array_equal(_flatten(got[0]), _flatten(expected[0]))
        assert got[1:4] == expected[1:4]
    for env in (tried, untouched):
        env.close()


@pytest.mark.parametrize("env_id,kwargs", [(env_id, kwargs) for env_id, kwargs, _, _ in ENVS], ids=ENV_IDS)
def test_step_before_reset_is_a_clear_error(env_id, kwargs):
    env = gymnasium.make(env_id, **kwargs).unwrapped
    with pytest.raises(ResetNeeded, match=r"call reset\(\) before step\(\)"):
        env.step(env.action_space.sample())
    env.close()


def test_a_load_that_fails_after_the_old_robot_went_refuses_steps_until_a_good_reset(monkeypatch):
    from hcp_bench.envs import base

    env = gymnasium.make("hcp_bench/Hopper-v0", split="hopper", pool="test:hopper")
    env.reset(seed=0, options={"robot": "hopper-test-0000"})
    scene = _bodies(env) - 1  # the floor

    def load_then_fail(*args, **kwargs):
        base_load(*args, **kwargs)
        raise RuntimeError("inertia check failed")

    base_load = base.load_robot
    monkeypatch.setattr(base, "load_robot", load_then_fail)
    with pytest.raises(RuntimeError, match="inertia check failed"):
        env.reset(options={"robot": "hopper-test-0001"})
    assert _bodies(env) == scene  # neither the old robot nor what the failed load left behind
    with pytest.raises(ResetNeeded, match=r"the last reset failed \(RuntimeError: inertia check failed\)"):
        env.step(np.zeros(3, dtype=np.float32))
    monkeypatch.setattr(base, "load_robot", base_load)
    _, info = env.reset(options={"robot": "hopper-test-0001"})
    assert info["robot_id"] == "hopper-test-0001" and _bodies(env) == scene + 1
    env.step(np.zeros(3, dtype=np.float32))
    env.close()


def test_a_start_that_fails_refuses_steps_until_a_good_reset(monkeypatch):
    env = gymnasium.make("hcp_bench/Reacher-v0", split="reacher-E", pool="test:E").unwrapped
    env.reset(seed=0)

    def no_start(model):
        raise RuntimeError(f"robot {model.spec.robot_id} reaches none of 20 start points")

    monkeypatch.setattr(env, "_start_configuration", no_start)
    with pytest.raises(RuntimeError, match="reaches none"):
        env.reset(options={"robot": "E-test-0007"})
    with pytest.raises(ResetNeeded, match="the last reset failed .*reaches none"):
        env.step(np.zeros(7))
    monkeypatch.undo()
    env.reset(options={"robot": "E-test-0007"})
    env.step(np.zeros(7))
    env.close()


def test_find_looks_in_the_bank_the_split_pins(monkeypatch):
    split = load_split("reacher-E")
    pool = make_pool("reacher", "reacher-E", "train", None, "manipulator")
    assert pool.bank.sha256 == split.bank_sha256
    assert pool.index("E-test-0042") == -1 and pool.find("E-test-0042") == pool.bank.robot("E-test-0042")

    other = dataclasses.replace(load_bank().robot("E-test-0042"), damping=(1.5,) * 6)
    bank = RobotBank(sha256="another bank", groups={"E/test": (other,)}, path=Path("another.json.gz"))
    assert RobotPool(name="train", robots=(), split="reacher-E", bank=bank).find("E-test-0042") is other
    with pytest.raises(ValueError, match="no robot 'E-test-0043'"):
        RobotPool(name="train", robots=(), split="reacher-E", bank=bank).find("E-test-0043")

    from hcp_bench.envs import robot_pool

    pinned_elsewhere = dataclasses.replace(split, bank_sha256="0" * 64)
    monkeypatch.setattr(robot_pool, "load_split", lambda name: pinned_elsewhere)
    with pytest.raises(ValueError, match="expected 0000"):  # not the committed bank in its place
        RobotPool(name="train", robots=(), split="reacher-E").find("E-test-0042")
    with pytest.raises(ValueError, match="expected 0000"):
        make_pool("reacher", "reacher-E", "train", "E-test-0042", "manipulator")


def test_the_model_cache_keeps_the_most_recently_used_robots(monkeypatch):
    monkeypatch.setattr(goal_env, "MODEL_CACHE_SIZE", 3)
    env = gymnasium.make("hcp_bench/Reacher-v0", split="reacher-E", pool="test:E").unwrapped
    specs = [env.pool.robots[i] for i in range(5)]
    first = env.robot_model(specs[0])
    for spec in specs[1:3]:
        env.robot_model(spec)
    assert env.robot_model(specs[0]) is first  # used again: now the most recent
    for spec in specs[3:]:
        env.robot_model(spec)
    assert list(env._models) == [specs[0].robot_id, specs[3].robot_id, specs[4].robot_id]

    rebuilt = env.robot_model(specs[1])  # evicted: built again, and right
    assert len(env._models) == 3 and rebuilt.spec == specs[1]
    q = np.random.default_rng(0).uniform(rebuilt.lower, rebuilt.upper)
    np.testing.assert_allclose(rebuilt.poi_position(q), RobotModel(specs[1]).poi_position(q), atol=1e-12)

    changed = dataclasses.replace(specs[1], link_lengths={**specs[1].link_lengths, "l2": 0.3})
    assert env.robot_model(changed).spec == changed  # same id, other robot: not the stale model
    env.close()


def test_a_dropped_env_disconnects_its_client():
    env = gymnasium.make("hcp_bench/Reacher-v0", split="reacher-E", pool="test:E")
    env.reset(seed=0)
    client_id = env.unwrapped.client_id
    assert pybullet.getConnectionInfo(client_id)["isConnected"] == 1
    del env
    gc.collect()
    assert pybullet.getConnectionInfo(client_id)["isConnected"] == 0


def _connected(client_id: int) -> bool:
    return pybullet.getConnectionInfo(client_id)["isConnected"] == 1


def _rollout(env, seed: int, actions: np.ndarray) -> tuple[list[np.ndarray], list[float], list[np.ndarray]]:
    """Observations, rewards and frames of an episode from `reset(seed=seed)` under `actions`."""
    observation, _ = env.reset(seed=seed)
    observations, rewards, frames = [_flatten(observation)], [], [env.render()]
    for action in actions:
        observation, reward, *_ = env.step(action)
        observations.append(_flatten(observation))
        rewards.append(float(reward))
        frames.append(env.render())
    return observations, rewards, frames


@pytest.mark.parametrize(
    "env_id,kwargs,wrong_robot", [(env_id, kwargs, wrong) for env_id, kwargs, wrong, _ in ENVS], ids=ENV_IDS
)
def test_close_is_idempotent_and_a_reset_reopens_the_closed_env_as_new(env_id, kwargs, wrong_robot):
    """Closing twice disconnects once; a closed env refuses to step and to render, saying how to
    reopen it; a reset whose forced robot is wrong leaves it closed; a good reset reopens it (a
    new client, the scene and the markers built again), after which it runs exactly as a new env
    with the same seed: the same observations, rewards and frames. The finalizer follows the new
    client: dropped, the reopened env disconnects it."""
    env = gymnasium.make(env_id, render_mode="rgb_array", width=64, height=48, **kwargs)
    actions = np.random.default_rng(0).uniform(-1, 1, (12, *env.action_space.shape)).astype(np.float32)
    _rollout(env, 3, actions[:4])  # the old client has its robot, scene and markers
    old_client = env.unwrapped.client_id
    env.close()
    env.close()
    assert not _connected(old_client) and env.unwrapped.client_id is None
    with pytest.raises(ResetNeeded, match=r"the env is closed; call reset\(\) to reopen it before step\(\)"):
        env.step(actions[0])
    with pytest.raises(RuntimeError, match=r"the env is closed; call reset\(\) to reopen it before render\(\)"):
        env.unwrapped.render()
    with pytest.raises(ValueError, match=f"robot '{wrong_robot}' is a "):
        env.reset(seed=0, options={"robot": wrong_robot})
    assert env.unwrapped.client_id is None, "a refused reset changes nothing, nor reopens the env"

    fresh = gymnasium.make(env_id, render_mode="rgb_array", width=64, height=48, **kwargs)
    reopened, new = _rollout(env, 0, actions), _rollout(fresh, 0, actions)
    assert env.unwrapped.robot_spec == fresh.unwrapped.robot_spec
    assert _bodies(env) == _bodies(fresh), "the same scene: robot, fixed bodies and markers"
    for got, expected in zip(reopened, new):
        np.testing.assert_array_equal(np.array(got), np.array(expected))
    fresh.close()

    client_id = env.unwrapped.client_id
    assert _connected(client_id)
    del env
    gc.collect()
    assert not _connected(client_id)


def test_zero_action_return_shows_what_doing_nothing_earns():
    standing = zero_action_return("hopper-test-0003")  # friction holds it up
    assert not standing.terminated and standing.steps == 1000
    assert standing.episode_return == pytest.approx(1000, abs=20)
    falling = zero_action_return("hopper-test-0002")
    assert falling.terminated and falling.steps < 200 and falling.episode_return < 200

    env = gymnasium.make("hcp_bench/Hopper-v0", split="hopper", pool="test:hopper")
    env.reset(seed=3, options={"robot": "hopper-test-0003"})
    manual = sum(env.step(np.zeros(3, dtype=np.float32))[1] for _ in range(100))
    assert zero_action_return("hopper-test-0003", steps=100, seed=3, env=env.unwrapped) == (manual, 100, False)
    env.close()
