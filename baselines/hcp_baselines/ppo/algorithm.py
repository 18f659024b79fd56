"""PPO as the reference has it (SEED Alg. 2, Table 4; reference section 4), and its variants.

Each rollout, `actors` envs (a new robot each episode) take `rollout_steps` steps each with the
current Gaussian policy; advantages by GAE(gamma, lambda); then `epochs` passes over the
rollout in minibatches of `minibatch`: the clipped surrogate, `value_coef` times the value's
squared error and minus `entropy_coef` times the entropy, the gradient's norm clipped to
`max_grad_norm`, advantages normalised within each minibatch (as OpenAI Baselines' PPO2).
The actors run in `workers` processes (`hcp_baselines.ppo.rollout`).

Variants: `ppo-dyn` (the true link lengths and dynamics as input) and `hcp-i-ppo` (a learned
32-number vector per training robot, trained by the same loss; `adapt` fits new robots).

`paper` is Table 4. `cpu` changes the update schedule for million-step budgets (`CPU_CHANGES`,
with the measurement in docs/algorithms.md). `smoke` is seconds long. `workers` changes
where the actors run, not what they compute.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch
from torch import nn

from hcp_baselines.common.embedding import LearnedVectors, RobotEmbedding, pool_robot_ids
from hcp_baselines.ppo.policy import ActorCritic
from hcp_baselines.ppo.rollout import ActorPool, flat_observation
from hcp_bench.algorithms import Algorithm, Budget, Progress
from hcp_bench.algorithms.config import check_fields


@dataclass(frozen=True, kw_only=True)
class PpoConfig:
    actors: int = 8
    rollout_steps: int = 2048
    """Steps per actor per rollout (8 x 2048 = 16,384 per update)."""
    hidden: tuple[int, ...] = (128, 128)
    lr: float = 1e-4
    gamma: float = 0.99
    gae_lambda: float = 0.95
    clip: float = 0.2
    minibatch: int = 512
    epochs: int = 5
    value_coef: float = 0.5
    entropy_coef: float = 0.015
    max_grad_norm: float = 1.0
    workers: int = 2
    """Processes that step the actors (1: in this process). Where the actors run, not what they do."""
    torch_threads: int = 1
    """Torch threads per process (the default made training 16x slower on two cores)."""

    def __post_init__(self) -> None:
        check_fields(
            self,
            positive=("actors", "rollout_steps", "hidden", "lr", "clip", "minibatch", "epochs", "max_grad_norm"),
            non_negative=("value_coef", "entropy_coef"),
            fractions=("gamma", "gae_lambda"),
        )
        check_fields(self, positive=("workers", "torch_threads"))  # where it runs


PAPER = PpoConfig()
CPU_CHANGES = dict(rollout_steps=256, minibatch=64, epochs=10, lr=3e-4, entropy_coef=0.0)
"""`cpu`: Stable-Baselines3's default PPO schedule (2,048 samples per update, minibatches of 64,
10 epochs, lr 3e-4, no entropy bonus) on Table 4's networks, 8 actors, gamma and GAE: 16 times
the updates per sample at 3 times the step size, for budgets of 1 M steps rather than the
paper's hundreds of millions (measured in docs/algorithms.md)."""
CPU = dataclasses.replace(PAPER, **CPU_CHANGES)


class Ppo(Algorithm):
    """PPO without hardware input (the reference's hopper baseline)."""

    name = "ppo"
    conditions_on = "nothing about the robot (state only)"
    hardware = None
    Config = PpoConfig
    optimiser_keys = ("optimiser",)
    presets = {
        "paper": PAPER,
        "cpu": CPU,
        "smoke": dataclasses.replace(PAPER, actors=2, rollout_steps=64, minibatch=32, epochs=2, workers=1),
    }

    def __init__(self, config: PpoConfig, env_factory, *, seed: int = 0, device: str = "cpu") -> None:
        super().__init__(config, env_factory, seed=seed, device=device)
        torch.set_num_threads(config.torch_threads)
        torch.manual_seed(seed)
        self.rng = np.random.default_rng(seed)
        probe = env_factory(0)
        try:
            observation, _ = probe.reset(seed=seed)
            self.input_dim = flat_observation(observation).shape[0]
            self.action_space = probe.action_space
            self._init_robots(probe)
        finally:
            probe.close()
        self.model_args = (self.input_dim + self.vector_dim, self.action_space.shape[0], config.hidden)
        self.model = ActorCritic(*self.model_args).to(device)
        self.trained_parameters = self._trained_parameters()
        """What the optimiser moves (adaptation may narrow it to the new vectors)."""
        self.optimiser = torch.optim.Adam(self.trained_parameters, lr=config.lr, fused=True)
        self.episodes = 0
        self.steps = 0
        self.updates = 0
        self._actors: ActorPool | None = None

    # -- what the robot contributes (overridden by HCP-I) ------------------------------------
    vector_dim = 0
    """Numbers a learned vector adds to the input (0: none)."""

    def _init_robots(self, env) -> None:
        """Reads what the variant needs from a probe env of the training pool."""

    def _trained_parameters(self):
        return list(self.model.parameters())

    def _table(self) -> tuple[np.ndarray | None, dict[str, int]]:
        """The learned vectors the actors append to their inputs, and the rows of the robot ids."""
        return None, {}

    def _inputs(self, inputs: torch.Tensor, rows: torch.Tensor) -> torch.Tensor:
        return inputs

    # -- acting -----------------------------------------------------------------------------
    def act(self, observation: Any) -> np.ndarray:
        return self._act_with(observation, None)

    def _act_with(self, observation: Any, vector: np.ndarray | None) -> np.ndarray:
        inputs = flat_observation(observation)
        if vector is not None:
            inputs = np.concatenate([inputs, vector.astype(np.float32)])
        with torch.no_grad():
            mean = self.model.policy(torch.as_tensor(inputs, device=self.device)[None])[0].cpu().numpy()
        return np.clip(mean, self.action_space.low, self.action_space.high).astype(np.float32)

    # -- learning ---------------------------------------------------------------------------
    def _actor_pool(self) -> ActorPool:
        if self._actors is None:
            seed = int(self.rng.integers(2**31))
            self._actors = ActorPool(
                self.env_factory, self.config.actors, self.config.workers, seed, threads=self.config.torch_threads
            )
        return self._actors

    def close(self) -> None:
        """Stops the actor processes (also done when the algorithm is garbage-collected)."""
        if self._actors is not None:
            self._actors.close()
            self._actors = None

    def __del__(self) -> None:
        try:
            self.close()
        except Exception:
            pass

    def train(self, budget: Budget, callback=None, robots=None) -> None:
        """Rollouts and updates until `budget` more steps (rounded up to whole rollouts) or
        episodes (finished episodes, counted after each rollout) have passed."""
        start_steps, start_episodes = self.steps, self.episodes
        while True:
            if budget.steps is not None and self.steps - start_steps >= budget.steps:
                break
            if budget.episodes is not None and self.episodes - start_episodes >= budget.episodes:
                break
            table, rows = self._table()
            model = self.model.cpu() if self.device != "cpu" else self.model
            rollout = self._actor_pool().collect(
                model, self.model_args, table, rows, robots, self.config.rollout_steps, self.config.gamma
            )
            self.model.to(self.device)
            losses = self._update(rollout)
            self.steps += rollout["rewards"].size
            self.episodes += len(rollout["episode_returns"])
            self.updates += 1
            if callback is not None:
                returns = rollout["episode_returns"]
                metrics = {
                    "return": float(np.mean(returns)) if returns else float("nan"),
                    "episode_length": float(np.mean(rollout["episode_lengths"])) if returns else float("nan"),
                    **losses,
                }
                if callback(Progress(episodes=self.episodes, steps=self.steps, metrics=metrics)):
                    break

    def _advantages(self, rollout) -> tuple[np.ndarray, np.ndarray]:
        """GAE(lambda) advantages and the value targets, per step and actor."""
        rewards, values, dones = rollout["rewards"], rollout["values"], rollout["dones"]
        advantages = np.zeros_like(rewards)
        running = np.zeros(rewards.shape[1], dtype=np.float32)
        next_values = rollout["last_values"]
        gamma, lam = self.config.gamma, self.config.gae_lambda
        for t in reversed(range(len(rewards))):
            alive = 1.0 - dones[t]
            delta = rewards[t] + gamma * next_values * alive - values[t]
            running = delta + gamma * lam * alive * running
            advantages[t] = running
            next_values = values[t]
        return advantages, advantages + values

    def _update(self, rollout, train_networks: bool = True) -> dict[str, float]:
        advantages, targets = self._advantages(rollout)
        device = self.device

        def flat(array, dtype=torch.float32):
            array = np.asarray(array)
            return torch.as_tensor(array.reshape(-1, *array.shape[2:]), dtype=dtype, device=device)

        inputs, rows = flat(rollout["inputs"]), flat(rollout["rows"], torch.long)
        actions, old_log_probs = flat(rollout["actions"]), flat(rollout["log_probs"])
        advantages, targets = flat(advantages), flat(targets)
        count = len(inputs)
        totals = {"policy_loss": 0.0, "value_loss": 0.0, "entropy": 0.0}
        batches = 0
        for _ in range(self.config.epochs):
            order = torch.as_tensor(self.rng.permutation(count), device=device)
            for start in range(0, count, self.config.minibatch):
                index = order[start : start + self.config.minibatch]
                distribution, value = self.model(self._inputs(inputs[index], rows[index]))
                log_prob = distribution.log_prob(actions[index]).sum(-1)
                entropy = distribution.entropy().sum(-1).mean()
                advantage = advantages[index]
                advantage = (advantage - advantage.mean()) / (advantage.std() + 1e-8)
                ratio = torch.exp(log_prob - old_log_probs[index])
                clipped = torch.clamp(ratio, 1.0 - self.config.clip, 1.0 + self.config.clip)
                policy_loss = -torch.min(ratio * advantage, clipped * advantage).mean()
                value_loss = nn.functional.mse_loss(value, targets[index])
                loss = policy_loss + self.config.value_coef * value_loss - self.config.entropy_coef * entropy
                self.optimiser.zero_grad()
                loss.backward()
                nn.utils.clip_grad_norm_(self.trained_parameters, self.config.max_grad_norm)
                self.optimiser.step()
                totals["policy_loss"] += policy_loss.item()
                totals["value_loss"] += value_loss.item()
                totals["entropy"] += entropy.item()
                batches += 1
        return {name: total / max(batches, 1) for name, total in totals.items()}

    # -- checkpoints ------------------------------------------------------------------------
    def state_dict(self) -> dict[str, Any]:
        """Networks, optimiser, counters and the random state. The actors' episodes in progress
        are not kept: a resumed run starts fresh episodes."""
        return {
            "model": self.model.state_dict(),
            "optimiser": self.optimiser.state_dict(),
            "episodes": self.episodes,
            "steps": self.steps,
            "updates": self.updates,
            "rng": self.rng.bit_generator.state,
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.model.load_state_dict(state["model"])
        self.optimiser.load_state_dict(state["optimiser"])
        self.episodes, self.steps, self.updates = int(state["episodes"]), int(state["steps"]), int(state["updates"])
        self.rng.bit_generator.state = state["rng"]


class PpoDynamics(Ppo):
    """PPO given the true parameters: the robot's scaled link lengths and its dynamics vector."""

    name = "ppo-dyn"
    conditions_on = "the true link lengths and dynamics (10 + 28 numbers)"
    hardware = "lengths+dynamics"


@dataclass(frozen=True, kw_only=True)
class HcpIPpoConfig(PpoConfig):
    embedding_dim: int = 32
    """Numbers per learned robot vector (v_h, SEED Table 4)."""

    def __post_init__(self) -> None:
        super().__post_init__()
        check_fields(self, positive=("embedding_dim",))


class HcpIPpo(LearnedVectors, Ppo):
    """HCP-I on PPO: a learned vector per training robot, trained by PPO's own loss.

    The vectors (N(0, 1) at the start, `RobotEmbedding`) are appended to the state; the actors
    read the current table each rollout. A robot outside the table acts with the mean vector
    until `adapt` fits one.
    """

    name = "hcp-i-ppo"
    conditions_on = "a learned 32-number vector per training robot (HCP-I; new robots need adapt)"
    hardware = None
    Config = HcpIPpoConfig
    presets = {
        "paper": HcpIPpoConfig(),
        "cpu": HcpIPpoConfig(**CPU_CHANGES),
        "smoke": HcpIPpoConfig(actors=2, rollout_steps=64, minibatch=32, epochs=2, workers=1),
    }

    @property
    def vector_dim(self) -> int:
        return self.config.embedding_dim

    def _init_robots(self, env) -> None:
        self.embedding = RobotEmbedding(pool_robot_ids(env), self.config.embedding_dim, self.seed).to(self.device)
        self.adapted: RobotEmbedding | None = None
        self.table = self.embedding

    def _trained_parameters(self):
        return [*self.model.parameters(), *self.embedding.parameters()]

    def _table(self):
        return self.table.vectors.detach().cpu().numpy(), dict(self.table.rows)

    def _inputs(self, inputs, rows):
        """The inputs with each row's vector, and the table's mean (fixed: it trains no
        vector) for row -1, a robot without one: what the actors appended when they acted."""
        known = rows >= 0
        vectors = self.table(rows.clamp(min=0))
        if not bool(known.all()):
            vectors = torch.where(known[:, None], vectors, self.table.vectors.detach().mean(dim=0))
        return torch.cat([inputs, vectors], dim=-1)

    def adapt(self, robots, episodes: int, mode: str = "embedding") -> None:
        """A fresh N(0, 1) vector for each of `robots` (ids or specs), then PPO on those robots
        only (the actors cycle through them) until `episodes` episodes per robot have finished:
        the vectors alone train (`mode="embedding"`) or the networks too (`"all"`)."""
        ids = self._fresh_vectors(robots, mode)
        parameters = list(self.adapted.parameters()) + (list(self.model.parameters()) if mode == "all" else [])
        saved = (self.table, self.optimiser, self.trained_parameters)
        counters = (self.episodes, self.steps, self.updates)
        self.table, self.trained_parameters = self.adapted, parameters
        self.optimiser = torch.optim.Adam(parameters, lr=self.config.lr, fused=True)
        try:
            self.train(Budget(episodes=episodes * len(ids)), robots=list(robots))
        finally:
            self.table, self.optimiser, self.trained_parameters = saved
            self.episodes, self.steps, self.updates = counters

    def state_dict(self) -> dict[str, Any]:
        return {**super().state_dict(), **self._vectors_state()}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self._load_vectors_state(state)
        super().load_state_dict(state)
