"""The oracle as a registered algorithm (`oracle`): the ceiling row of every manipulator board."""

from __future__ import annotations

from typing import Any

import gymnasium
import numpy as np

from hcp_bench.algorithms import Agent, Algorithm, Budget, NoConfig
from hcp_bench.control.oracle import OracleController


class OracleAlgorithm(Algorithm):
    """`OracleController` on each evaluation env: it reads the simulator, so it acts through
    `agent(env)` rather than from observations alone. Nothing to train."""

    name = "oracle"
    conditions_on = "the true robot model and simulator state (model-based controller, no learning)"
    presets = {"smoke": NoConfig(), "cpu": NoConfig(), "paper": NoConfig()}
    families = ("manipulator",)  # a planner for the goal tasks
    learns = False
    repeatable = True  # a fresh controller (and generator) per env

    def train(self, budget: Budget, callback=None) -> None:
        """Nothing to learn."""

    def agent(self, env: gymnasium.Env) -> Agent:
        return OracleController(env, seed=self.seed)

    def act(self, observation: Any) -> np.ndarray:
        raise TypeError("the oracle needs the env it acts in: use algorithm.agent(env).act(observation)")
