"""How outside users will train on the envs: Stable-Baselines3's checker and its HER replay buffer.

Both work on what `gymnasium.make` returns and on it wrapped in `HardwareObservation`: SB3's
`check_env` calls `env.compute_reward` on the outermost wrapper, its `HerReplayBuffer` calls
`env_method("compute_reward", ...)`, which looks the method up with `get_wrapper_attr`.
"""

import re
import warnings
from pathlib import Path

import gymnasium
import numpy as np
import pytest
import torch
from stable_baselines3 import SAC, HerReplayBuffer
from stable_baselines3.common.env_checker import check_env
from stable_baselines3.common.vec_env import DummyVecEnv

import hcp_bench  # noqa: F401
from hcp_bench.envs.goal_env import ACTION_PENALTY, goal_reward
from hcp_bench.wrappers import HardwareObservation

README = Path(__file__).resolve().parents[2] / "README.md"
STACKS = [
    ("hcp_bench/Reacher-v0", False),
    ("hcp_bench/Reacher-v0", True),
    ("hcp_bench/PegInsertion-v0", False),
    ("hcp_bench/PegInsertion-v0", True),
]
STACK_IDS = [f"{env_id.split('/')[1]}{'-hardware' if hardware else ''}" for env_id, hardware in STACKS]


def _make(env_id: str, hardware: bool, **kwargs) -> gymnasium.Env:
    env = gymnasium.make(env_id, **kwargs)
    return HardwareObservation(env, "kinematic") if hardware else env


@pytest.fixture
def one_torch_thread():
    """SB3 trains many times slower here with torch's default thread count."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)


@pytest.mark.parametrize("env_id,hardware", STACKS, ids=STACK_IDS)
def test_sb3_checker_passes_on_the_made_env(env_id, hardware):
    env = _make(env_id, hardware)
    check_env(env)
    env.close()


RENDERED = ["hcp_bench/Reacher-v0", "hcp_bench/PegInsertion-v0", "hcp_bench/Hopper-v0"]


@pytest.mark.parametrize("env_id", RENDERED)
def test_sb3_checker_with_its_render_check_passes_on_the_rendered_envs(env_id):
    """Made with render_mode="rgb_array", each env passes SB3's whole checker with its warnings
    on (as errors here) and its render check in place: that check draws a frame and closes the
    env, and the checker then resets and steps it, which a reset after `close()` allows (it
    reopens the env, tests/envs/test_robustness.py)."""
    env = gymnasium.make(env_id, render_mode="rgb_array")
    with warnings.catch_warnings():
        warnings.simplefilter("error", UserWarning)
        check_env(env, warn=True, skip_render_check=False)
    assert env.unwrapped.client_id is not None, "the checker's reset after its render check reopened it"
    env.close()
    assert env.unwrapped.client_id is None


@pytest.mark.parametrize("env_id,hardware", STACKS, ids=STACK_IDS)
def test_compute_reward_through_the_wrappers_is_the_envs_on_a_batch(env_id, hardware):
    env = _make(env_id, hardware)
    env.reset(seed=0)
    env.action_space.seed(0)
    achieved, desired, infos, rewards = [], [], [], []
    for _ in range(8):
        observation, reward, _, _, info = env.step(env.action_space.sample())
        achieved.append(observation["achieved_goal"])
        desired.append(observation["desired_goal"])
        infos.append(info)
        rewards.append(reward)
    achieved, desired, infos = np.array(achieved), np.array(desired), np.array(infos)
    desired[::2] = achieved[::2]  # relabelled rows, as HER makes them: successes
    expected = env.unwrapped.compute_reward(achieved, desired, infos)
    assert (expected[::2] > 0).all()
    np.testing.assert_array_equal(expected[1::2], rewards[1::2])
    np.testing.assert_array_equal(env.compute_reward(achieved, desired, infos), expected)  # what check_env calls
    vec_env = DummyVecEnv([lambda: env])  # what HerReplayBuffer calls
    np.testing.assert_array_equal(vec_env.env_method("compute_reward", achieved, desired, infos)[0], expected)
    env.close()


def test_made_env_spec_makes_the_same_stack_again():
    env = gymnasium.make("hcp_bench/Reacher-v0")
    again = gymnasium.make(env.spec)
    assert str(again) == str(env)
    env.close()
    again.close()


@pytest.mark.parametrize("hardware", [False, True], ids=["plain", "hardware"])
def test_sac_with_her_trains_and_relabels_with_the_envs_reward(hardware, one_torch_thread):
    env = _make("hcp_bench/Reacher-v0", hardware, robot="I-test-0000")  # 7 DOF: every action entry is real
    model = SAC(
        "MultiInputPolicy",
        env,
        replay_buffer_class=HerReplayBuffer,
        replay_buffer_kwargs={"n_sampled_goal": 4, "goal_selection_strategy": "future", "copy_info_dict": True},
        learning_starts=200,  # one whole episode first: HER samples finished episodes only
        batch_size=64,
        policy_kwargs={"net_arch": [32, 32]},
        seed=0,
        device="cpu",
    )
    model.learn(total_timesteps=450)  # two episodes and 250 gradient steps
    assert model.num_timesteps == 450

    batch = model.replay_buffer.sample(256)  # 80 % relabelled: n_sampled_goal 4
    observations = {key: value.numpy() for key, value in batch.observations.items()}
    next_observations = {key: value.numpy() for key, value in batch.next_observations.items()}
    actions = batch.actions.numpy().astype(np.float64)
    penalty = ACTION_PENALTY * np.sum(actions**2, axis=1)
    expected = goal_reward(next_observations["achieved_goal"], observations["desired_goal"], penalty)
    np.testing.assert_allclose(batch.rewards.numpy()[:, 0], expected, atol=1e-5)
    np.testing.assert_array_equal(observations["desired_goal"], next_observations["desired_goal"])
    goals = np.unique(observations["desired_goal"], axis=0)
    assert len(goals) > 10  # relabelled: two episodes' own goals are two, their achieved goals many
    if hardware:
        assert np.abs(observations["hardware"]).sum(axis=1).min() > 0
        np.testing.assert_array_equal(observations["hardware"], next_observations["hardware"])

    observation, _ = env.reset(seed=1)
    action, _ = model.predict(observation, deterministic=True)
    assert env.action_space.contains(action)
    env.close()


def test_the_readme_example_runs(one_torch_thread):
    passage = README.read_text().split("With Stable-Baselines3", 1)[1]
    code = re.search(r"```python\n(.*?)```", passage, re.DOTALL).group(1)
    assert "total_timesteps=10_000" in code
    namespace: dict = {}
    exec(code.replace("total_timesteps=10_000", "total_timesteps=450"), namespace)
    model = namespace["model"]
    assert model.num_timesteps == 450 > model.learning_starts  # it trained, from HER samples
    namespace["env"].close()
