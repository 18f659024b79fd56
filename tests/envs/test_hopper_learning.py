"""The nominal hopper is learnable by PPO (Stable-Baselines3), as Gym's is."""

import gymnasium
import numpy as np
import pytest

import hcp_bench  # noqa: F401
from tests.conftest import nominal_spec

THRESHOLD = 800.0  # mean return over 10 episodes; standing still earns about 1 per step until it falls


@pytest.mark.slow
def test_ppo_learns_to_hop_on_the_nominal_hopper():
    from stable_baselines3 import PPO

    env = gymnasium.make("hcp_bench/Hopper-v0", robot=nominal_spec("hopper"))
    model = PPO("MlpPolicy", env, seed=0, device="cpu", verbose=0)
    model.learn(total_timesteps=300_000)
    returns = []
    for seed in range(10):
        observation, _ = env.reset(seed=seed)
        total, done = 0.0, False
        while not done:
            action, _ = model.predict(observation, deterministic=True)
            observation, reward, terminated, truncated, _ = env.step(action)
            total += reward
            done = terminated or truncated
        returns.append(total)
    assert np.mean(returns) > THRESHOLD, returns
