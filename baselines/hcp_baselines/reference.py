"""Reference rows that learn nothing: doing nothing, and acting at random.

Every leaderboard shows them beside the learned rows. On the hopper, doing nothing earns about
1000 on many robots, because joint friction holds them upright (`docs/envs.md`): a learned
hopper return means something only above this floor.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from hcp_bench.algorithms import Algorithm, Budget, NoConfig


class _Untrained(Algorithm):
    """Shared by the rows that learn nothing: training only counts, the action space is the env's."""

    presets = {"smoke": NoConfig(), "cpu": NoConfig(), "paper": NoConfig()}
    learns = False
    repeatable = True

    def __init__(self, config: NoConfig, env_factory, *, seed: int = 0, device: str = "cpu") -> None:
        super().__init__(config, env_factory, seed=seed, device=device)
        env = env_factory(0)
        try:
            self.action_space = env.action_space
        finally:
            env.close()

    def train(self, budget: Budget, callback=None) -> None:
        """Nothing to learn."""


class ZeroAction(_Untrained):
    """Zero torque on every joint, always."""

    name = "zero-action"
    conditions_on = "nothing: zero torque on every joint (the do-nothing floor)"

    def act(self, observation: Any) -> np.ndarray:
        return np.zeros(self.action_space.shape, dtype=self.action_space.dtype)


class RandomActions(_Untrained):
    """Uniformly random actions within the action space, drawn from the algorithm's seed; each
    `agent(env)` (one per tested pool) draws from a fresh generator of that seed, so a pool's
    result does not depend on the pools tested before it."""

    name = "random"
    conditions_on = "nothing: uniform random actions"

    def __init__(self, config: NoConfig, env_factory, *, seed: int = 0, device: str = "cpu") -> None:
        super().__init__(config, env_factory, seed=seed, device=device)
        self.rng = np.random.default_rng(seed)

    def act(self, observation: Any) -> np.ndarray:
        low, high = self.action_space.low, self.action_space.high
        return self.rng.uniform(low, high).astype(self.action_space.dtype)

    def agent(self, env) -> RandomActions:
        fresh = RandomActions.__new__(RandomActions)
        fresh.__dict__.update(self.__dict__, rng=np.random.default_rng(self.seed))
        return fresh
