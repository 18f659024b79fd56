"""PPO's actors: envs stepped with the current policy for a rollout of fixed length.

A `Collector` steps its envs in this process. `ActorPool` spreads the envs over worker
processes (forked, so the env factory need not pickle), each with a `Collector`, and sends
each worker the policy's weights once per rollout; the workers step and act on their own
and send back whole rollouts, so a rollout costs two messages per worker, not two per step;
they end when the learner's process does (`hcp_baselines.common.forked`).
Envs keep their episodes running from one rollout to the next, as PPO's actors do; an episode
cut by the env's time limit is bootstrapped with the value of its last observation.
"""

from __future__ import annotations

import traceback
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import torch

from hcp_baselines.common.forked import fork_server
from hcp_baselines.ppo.policy import ActorCritic

Rollout = dict[str, Any]


def flat_observation(observation: Any) -> np.ndarray:
    """The policy's input from an observation: a Box's array, or a Dict's entries in order
    (`observation`, `achieved_goal`, `desired_goal`, `hardware`)."""
    if not isinstance(observation, dict):
        return np.asarray(observation, dtype=np.float32).reshape(-1)
    keys = [k for k in ("observation", "achieved_goal", "desired_goal", "hardware") if k in observation]
    return np.concatenate([np.asarray(observation[k], dtype=np.float32).reshape(-1) for k in keys])


class Collector:
    """Steps `envs` with a policy; keeps their episodes running between rollouts.

    Its exploration noise comes from its own torch generator, seeded with `seed` like its
    reset seeds: collectors in forked workers would otherwise share the state of torch's
    global generator they inherit, and draw the same noise."""

    def __init__(self, envs: Sequence[Any], seed: int) -> None:
        self.envs = list(envs)
        self.rng = np.random.default_rng(seed)
        self.generator = torch.Generator().manual_seed(seed)
        self.robots: tuple | None = None
        self.next_robot = 0
        self.observations: list[np.ndarray] = []
        self.robot_ids: list[str] = []
        self.returns = np.zeros(len(self.envs))
        self.lengths = np.zeros(len(self.envs), dtype=int)
        for index in range(len(self.envs)):
            self._reset(index, seed=int(self.rng.integers(2**31)))

    def _reset(self, index: int, seed: int | None = None) -> None:
        options = None
        if self.robots:
            options = {"robot": self.robots[self.next_robot % len(self.robots)]}
            self.next_robot += 1
        observation, info = self.envs[index].reset(seed=seed, options=options)
        flat = flat_observation(observation)
        if index < len(self.observations):
            self.observations[index], self.robot_ids[index] = flat, info["robot_id"]
        else:
            self.observations.append(flat)
            self.robot_ids.append(info["robot_id"])
        self.returns[index], self.lengths[index] = 0.0, 0

    def use_robots(self, robots: Sequence[Any] | None) -> None:
        """From now on, resets cycle through `robots` (None: the envs' own draws); restarts every env."""
        robots = tuple(robots) if robots else None
        if robots == self.robots:
            return
        self.robots, self.next_robot = robots, 0
        for index in range(len(self.envs)):
            self._reset(index, seed=int(self.rng.integers(2**31)))

    def collect(self, model: ActorCritic, table: np.ndarray | None, rows: dict[str, int], steps: int, gamma: float):
        n = len(self.envs)
        space = self.envs[0].action_space
        out: dict[str, list] = {k: [] for k in ("inputs", "rows", "actions", "log_probs", "values", "rewards", "dones")}
        finished_returns, finished_lengths = [], []
        for _ in range(steps):
            step_rows = np.array([rows.get(robot_id, -1) for robot_id in self.robot_ids])
            inputs = np.stack(self.observations)
            action, log_prob, value = model.act(_with_vectors(inputs, table, step_rows), self.generator)
            action, value = action.numpy(), value.numpy()
            rewards, dones = np.zeros(n), np.zeros(n)
            for index, env in enumerate(self.envs):
                observation, reward, terminated, truncated, info = env.step(
                    np.clip(action[index], space.low, space.high).astype(np.float32)
                )
                self.returns[index] += reward
                self.lengths[index] += 1
                if truncated and not terminated:  # cut by the time limit: bootstrap from its last state
                    last = _with_vectors(flat_observation(observation)[None], table, step_rows[index : index + 1])
                    with torch.no_grad():
                        reward = reward + gamma * float(model.value(last).squeeze())
                rewards[index] = reward
                if terminated or truncated:
                    dones[index] = 1.0
                    finished_returns.append(float(self.returns[index]))
                    finished_lengths.append(int(self.lengths[index]))
                    self._reset(index)
                else:
                    self.observations[index] = flat_observation(observation)
            for key, value_ in (
                ("inputs", inputs),
                ("rows", step_rows),
                ("actions", action),
                ("log_probs", log_prob.numpy()),
                ("values", value),
                ("rewards", rewards),
                ("dones", dones),
            ):
                out[key].append(value_)
        last_rows = np.array([rows.get(robot_id, -1) for robot_id in self.robot_ids])
        with torch.no_grad():
            last_values = model.value(_with_vectors(np.stack(self.observations), table, last_rows)).squeeze(-1)
        rollout = {k: np.asarray(v, dtype=np.int64 if k == "rows" else np.float32) for k, v in out.items()}
        rollout.update(
            last_values=last_values.numpy(), episode_returns=finished_returns, episode_lengths=finished_lengths
        )
        return rollout

    def close(self) -> None:
        for env in self.envs:
            env.close()


def _with_vectors(inputs: np.ndarray, table: np.ndarray | None, rows: np.ndarray) -> torch.Tensor:
    """The inputs with each row's learned vector appended (the mean vector for row -1)."""
    tensor = torch.as_tensor(inputs, dtype=torch.float32)
    if table is None:
        return tensor
    vectors = np.where((rows >= 0)[:, None], table[np.maximum(rows, 0)], table.mean(axis=0))
    return torch.cat([tensor, torch.as_tensor(vectors, dtype=torch.float32)], dim=-1)


def join_rollouts(parts: Sequence[Rollout]) -> Rollout:
    """The workers' rollouts side by side (envs along the second axis)."""
    joined = {k: np.concatenate([p[k] for p in parts], axis=1) for k in parts[0] if k not in _LISTS + ("last_values",)}
    joined["last_values"] = np.concatenate([p["last_values"] for p in parts])
    for key in _LISTS:
        joined[key] = [x for p in parts for x in p[key]]
    return joined


_LISTS = ("episode_returns", "episode_lengths")


def _serve(connection, make_envs: Callable[[], list], seed: int, threads: int) -> None:
    torch.set_num_threads(threads)
    collector = Collector(make_envs(), seed)
    model = None
    try:
        while True:
            message = connection.recv()
            if message[0] == "close":
                break
            _, model_args, weights, table, rows, robots, steps, gamma = message
            try:
                if model is None:
                    model = ActorCritic(*model_args)
                model.load_state_dict(weights)
                collector.use_robots(robots)
                connection.send(collector.collect(model, table, rows, steps, gamma))
            except Exception:  # the learner raises it, with the worker's traceback
                connection.send({"error": traceback.format_exc()})
    finally:
        collector.close()


class ActorPool:
    """`actors` envs from `env_factory(index)`, spread over `workers` processes (1: this process)."""

    def __init__(self, env_factory, actors: int, workers: int, seed: int, threads: int = 1) -> None:
        self.workers = max(1, min(workers, actors))
        shares = np.array_split(np.arange(actors), self.workers)
        if self.workers == 1:
            self.local: Collector | None = Collector([env_factory(int(i)) for i in shares[0]], seed)
            self.connections: list = []
            self.processes: list = []
            return
        self.local = None
        self.connections, self.processes = [], []
        for worker, share in enumerate(shares):

            def make_envs(share=share):
                return [env_factory(int(i)) for i in share]

            parent, process = fork_server(_serve, make_envs, seed + 7919 * worker, threads)
            self.connections.append(parent)
            self.processes.append(process)

    def collect(self, model: ActorCritic, model_args: tuple, table, rows, robots, steps: int, gamma: float) -> Rollout:
        if self.local is not None:
            self.local.use_robots(robots)
            return self.local.collect(model, table, rows, steps, gamma)
        weights = {k: v.detach().cpu() for k, v in model.state_dict().items()}
        for connection in self.connections:
            connection.send(("collect", model_args, weights, table, rows, robots, steps, gamma))
        parts = [connection.recv() for connection in self.connections]
        for part in parts:
            if "error" in part:
                raise RuntimeError(f"an actor process failed:\n{part['error']}")
        return join_rollouts(parts)

    def close(self) -> None:
        if self.local is not None:
            self.local.close()
        for connection, process in zip(self.connections, self.processes):
            try:
                connection.send(("close",))
            except (BrokenPipeError, OSError):
                pass
            process.join(timeout=10)
            if process.is_alive():
                process.terminate()
        self.connections, self.processes = [], []
