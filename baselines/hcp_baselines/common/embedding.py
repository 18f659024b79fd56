"""HCP-I's learned hardware vectors (reference section 3): one vector per robot, by robot id.

The vectors start N(0, 1) and are trained by the algorithm's own gradient, concatenated to the
state like any hardware vector. A robot the table does not hold gets the mean of its vectors,
so that an HCP-I policy can still be run zero-shot; `adapt` gives new robots vectors of their
own.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import torch
from torch import nn


class RobotEmbedding(nn.Module):
    def __init__(self, robot_ids: Sequence[str], dim: int, seed: int = 0) -> None:
        super().__init__()
        if len(set(robot_ids)) != len(robot_ids):
            raise ValueError("robot ids must be distinct")
        self.robot_ids = list(robot_ids)
        self.rows = {robot_id: row for row, robot_id in enumerate(self.robot_ids)}
        generator = torch.Generator().manual_seed(seed)
        self.vectors = nn.Parameter(torch.randn(len(self.robot_ids), dim, generator=generator))

    def __contains__(self, robot_id: str) -> bool:
        return robot_id in self.rows

    def row(self, robot_id: str) -> int:
        if robot_id not in self.rows:
            raise KeyError(f"robot {robot_id!r} has no learned vector (adapt to it first)")
        return self.rows[robot_id]

    def forward(self, rows: torch.Tensor) -> torch.Tensor:
        """The vectors of `rows` (any integer tensor of row numbers)."""
        return self.vectors[rows.long()]

    def vector(self, robot_id: str) -> torch.Tensor:
        """The robot's vector, or the mean vector for a robot the table does not hold."""
        with torch.no_grad():
            if robot_id in self.rows:
                return self.vectors[self.rows[robot_id]].clone()
            return self.vectors.mean(dim=0)


def pool_robot_ids(env) -> list[str]:
    """The ids of the robots an env draws from (its training pool), in the pool's order."""
    return [spec.robot_id for spec in env.get_wrapper_attr("pool").robots]


class LearnedVectors:
    """What HCP-I's algorithms share (mixed in before the algorithm class): the training robots'
    `embedding`, the `adapted` vectors of new robots, acting through `agent(env)`, and saving
    both tables. The class needs `config.embedding_dim`, `seed`, `device` and `_act_with`."""

    embedding: RobotEmbedding
    adapted: RobotEmbedding | None = None

    def robot_vector(self, robot_id: str) -> np.ndarray:
        """The vector the policy acts with on `robot_id`: adapted, learned, or the mean."""
        table = self.adapted if self.adapted is not None and robot_id in self.adapted else self.embedding
        return table.vector(robot_id).cpu().numpy()

    def act(self, observation) -> np.ndarray:
        raise TypeError(f"{self.name} acts on a robot it must know: use algorithm.agent(env).act(observation)")

    def agent(self, env) -> EmbeddingAgent:
        return EmbeddingAgent(self, env)

    def _fresh_vectors(self, robots, mode: str) -> list[str]:
        """Checks `mode` and gives each of `robots` (ids or specs) a fresh N(0, 1) vector in
        `adapted`; their ids."""
        from hcp_bench.algorithms import ADAPT_MODES

        if mode not in ADAPT_MODES:
            raise ValueError(f"mode: expected one of {list(ADAPT_MODES)}, got {mode!r}")
        ids = [getattr(robot, "robot_id", robot) for robot in robots]
        self.adapted = RobotEmbedding(ids, self.config.embedding_dim, self.seed + 1).to(self.device)
        return ids

    def _vectors_state(self) -> dict:
        state = {"embedding": {"robot_ids": self.embedding.robot_ids, "vectors": self.embedding.vectors.data}}
        if self.adapted is not None:
            state["adapted"] = {"robot_ids": self.adapted.robot_ids, "vectors": self.adapted.vectors.data}
        return state

    def _load_vectors_state(self, state: dict) -> None:
        if state["embedding"]["robot_ids"] != self.embedding.robot_ids:
            raise ValueError(f"{self.name}: the checkpoint's training robots differ from this env's pool")
        self.embedding.vectors.data.copy_(state["embedding"]["vectors"])
        if "adapted" in state:
            self.adapted = RobotEmbedding(state["adapted"]["robot_ids"], self.config.embedding_dim).to(self.device)
            self.adapted.vectors.data.copy_(state["adapted"]["vectors"])


class EmbeddingAgent:
    """Acts for an embedding algorithm in `env` with the vector of the robot the env has loaded
    (the algorithm's `robot_vector` and `_act_with`)."""

    def __init__(self, algorithm, env) -> None:
        self.algorithm, self.env = algorithm, env

    def act(self, observation) -> np.ndarray:
        robot_id = self.env.get_wrapper_attr("robot_spec").robot_id
        return self.algorithm._act_with(observation, self.algorithm.robot_vector(robot_id))
