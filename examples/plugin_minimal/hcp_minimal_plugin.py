"""A linear policy improved by random search (hill climbing), registered as the hcp-bench
algorithm `hill-climb`: the smallest plug-in, one module and one entry point (`pyproject.toml`).

The policy maps the whole observation, flattened (the task's state and goal and the robot's
HCP-E kinematic vector, `hardware = "kinematic"`), to torques through one weight matrix. Each
training episode tries the weights plus Gaussian noise, and keeps them where the episode's
return is no worse than the best so far. It has no presets, so every `--preset` runs its
config's defaults, and its state is numpy arrays and plain numbers, which its checkpoints hold
as they are.
"""

from __future__ import annotations

from dataclasses import dataclass

import gymnasium
import numpy as np

from hcp_bench.algorithms import Algorithm, Budget, Progress
from hcp_bench.algorithms.config import check_fields


@dataclass(frozen=True, kw_only=True)
class HillClimbConfig:
    noise: float = 0.01
    """Standard deviation of each weight's change per episode."""

    def __post_init__(self) -> None:
        check_fields(self, positive=("noise",))  # a bad --set fails before a run directory is written


class HillClimb(Algorithm):
    name = "hill-climb"
    conditions_on = "the HCP-E kinematic vector (a linear policy improved by random search)"
    hardware = "kinematic"
    Config = HillClimbConfig

    def __init__(self, config: HillClimbConfig, env_factory, *, seed: int = 0, device: str = "cpu") -> None:
        super().__init__(config, env_factory, seed=seed, device=device)
        self.env = env_factory(0)
        self.space, actions = self.env.observation_space, self.env.action_space
        self.low, self.high = actions.low, actions.high
        inputs = gymnasium.spaces.flatdim(self.space)
        self.weights = np.zeros((actions.shape[0], inputs))  # it starts by doing nothing
        self.best_return = -np.inf
        self.rng = np.random.default_rng(seed)
        self.episodes = self.steps = 0

    def train(self, budget: Budget, callback=None) -> None:
        """Runs episodes until the budget (episodes, or steps) is spent or `callback` says stop."""
        episodes, steps = self.episodes + (budget.episodes or 0), self.steps + (budget.steps or 0)
        while (self.episodes < episodes) if budget.episodes is not None else (self.steps < steps):
            trial = self.weights + self.config.noise * self.rng.standard_normal(self.weights.shape)
            total, info = self._episode(trial)
            if total >= self.best_return:
                self.weights, self.best_return = trial, total
            metrics = {"return": total, "success": float(info.get("is_success", 0.0))}
            if callback is not None and callback(Progress(episodes=self.episodes, steps=self.steps, metrics=metrics)):
                return

    def _episode(self, weights: np.ndarray) -> tuple[float, dict]:
        observation, info = self.env.reset(seed=int(self.rng.integers(2**31)))
        total, done = 0.0, False
        while not done:
            observation, reward, terminated, truncated, info = self.env.step(self._action(weights, observation))
            total, done, self.steps = total + float(reward), terminated or truncated, self.steps + 1
        self.episodes += 1
        return total, info

    def _action(self, weights: np.ndarray, observation) -> np.ndarray:
        inputs = gymnasium.spaces.flatten(self.space, observation)
        return np.clip(weights @ inputs, self.low, self.high).astype(np.float32)

    def act(self, observation) -> np.ndarray:
        return self._action(self.weights, observation)

    def state_dict(self) -> dict:
        return {
            "weights": self.weights,
            "best_return": self.best_return,
            "episodes": self.episodes,
            "steps": self.steps,
            "rng": self.rng.bit_generator.state,
        }

    def load_state_dict(self, state: dict) -> None:
        self.weights, self.best_return = state["weights"], state["best_return"]
        self.episodes, self.steps = state["episodes"], state["steps"]
        self.rng.bit_generator.state = state["rng"]
