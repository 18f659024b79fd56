"""Hindsight experience replay as the authors store it (reference section 4, k = 4).

After each episode, every step t but the last four is stored five times: once with its real
goal; once with the goal it achieved itself (the `poi` after the step: always a success, so a
terminal transition); and three times with the achieved goals of distinct later steps. Rewards
of relabelled transitions come from the env's `compute_reward` with the step's own action
penalty, so they equal what the env would have paid. The hardware vector travels with each
transition, and relabelling stays within the one robot's episode. A vector that changes with
the robot's configuration (the authors' per-step HCP-E, `kinematic_world`) is stored step by
step, the next step's beside it, as the state is.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

LATER_GOALS = 3
"""Relabelled goals from distinct later steps, per stored step."""


@dataclass
class Episode:
    """One robot's episode, step by step (arrays of length T, next_* after each step)."""

    state: np.ndarray  # (T, S): the observation's `observation` entry
    achieved: np.ndarray  # (T, 3): poi before the step
    next_state: np.ndarray
    next_achieved: np.ndarray  # (T, 3): poi after the step
    goal: np.ndarray  # (T, 3)
    action: np.ndarray  # (T, A)
    penalty: np.ndarray  # (T,): the action penalty of the step (info["action_penalty"])
    hardware: np.ndarray  # (H,): the robot's vector (empty if none); (T, H) if it changes each step
    next_hardware: np.ndarray | None = None  # (T, H): the vector after each step, where it changes


class ReplayBuffer:
    """A ring buffer of flat transitions: state, achieved, goal, hardware, action, reward, next,
    done; and the next step's hardware, for a vector that changes each step (`per_step_hardware`)."""

    FIELDS = ("state", "achieved", "goal", "hardware", "action", "reward", "next_state", "next_achieved", "done")

    def __init__(
        self, capacity: int, state_dim: int, hardware_dim: int, action_dim: int, per_step_hardware: bool = False
    ) -> None:
        self.fields = self.FIELDS + (("next_hardware",) if per_step_hardware else ())
        shapes = {
            "state": (state_dim,),
            "achieved": (3,),
            "goal": (3,),
            "hardware": (hardware_dim,),
            "action": (action_dim,),
            "reward": (),
            "next_state": (state_dim,),
            "next_achieved": (3,),
            "done": (),
            "next_hardware": (hardware_dim,),
        }
        self.capacity = capacity
        self.data = {name: np.zeros((capacity, *shapes[name]), dtype=np.float32) for name in self.fields}
        self.size = 0
        self.cursor = 0

    def add(self, batch: dict[str, np.ndarray]) -> None:
        count = len(batch["reward"])
        index = (self.cursor + np.arange(count)) % self.capacity
        for name in self.fields:
            self.data[name][index] = batch[name]
        self.cursor = int((self.cursor + count) % self.capacity)
        self.size = int(min(self.size + count, self.capacity))

    def sample(self, rng: np.random.Generator, batch_size: int) -> dict[str, np.ndarray]:
        index = rng.integers(self.size, size=batch_size)
        return {name: values[index] for name, values in self.data.items()}

    def state_dict(self) -> dict:
        return {"size": self.size, "cursor": self.cursor, **{k: v[: self.size] for k, v in self.data.items()}}

    def load_state_dict(self, state: dict) -> None:
        self.size, self.cursor = int(state["size"]), int(state["cursor"])
        for name in self.fields:
            self.data[name][: self.size] = np.asarray(state[name])


RewardFunction = Callable[[np.ndarray, np.ndarray, list[dict]], np.ndarray]
"""`compute_reward(achieved_goal, desired_goal, infos)`, vectorised, as Gymnasium goal envs have it."""


def her_transitions(
    episode: Episode, compute_reward: RewardFunction, rng: np.random.Generator
) -> dict[str, np.ndarray]:
    """The authors' five transitions per step (real goal, own achieved goal, three later ones).

    A transition is terminal where it reaches its goal: where the reward before the action
    penalty is positive (the goal tasks pay sgn(eps - distance)).
    """
    steps = len(episode.action)
    stored = steps - (LATER_GOALS + 1)
    rows, goals = [], []
    for t in range(max(stored, 0)):
        later = rng.choice(np.arange(t + 1, steps), size=LATER_GOALS, replace=False)
        rows += [t] * (2 + LATER_GOALS)
        goals += [episode.goal[t], episode.next_achieved[t], *episode.next_achieved[later]]
    rows = np.asarray(rows, dtype=int)
    goals = np.asarray(goals).reshape(len(rows), 3)
    penalty = episode.penalty[rows]
    infos = [{"action_penalty": float(p)} for p in penalty]
    reward = np.asarray(compute_reward(episode.next_achieved[rows], goals, infos), dtype=np.float32)
    per_step = episode.next_hardware is not None
    hardware = episode.hardware[rows] if per_step else np.repeat(episode.hardware[None, :], len(rows), axis=0)
    return {
        "state": episode.state[rows],
        "achieved": episode.achieved[rows],
        "goal": goals,
        "hardware": hardware,
        "action": episode.action[rows],
        "reward": reward,
        "next_state": episode.next_state[rows],
        "next_achieved": episode.next_achieved[rows],
        "done": (reward + penalty > 0).astype(np.float32),
        **({"next_hardware": episode.next_hardware[rows]} if per_step else {}),
    }
