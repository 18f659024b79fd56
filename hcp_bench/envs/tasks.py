"""The tasks by name: which env id and keyword arguments make each (one table for everyone).

The names are the ones splits list in their `tasks` (`hcp-bench splits show NAME`); the CLI,
the oracle's evaluation and the runner look tasks up here instead of keeping their own maps.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import gymnasium


@dataclass(frozen=True)
class Task:
    """One task: the env id and the keyword arguments that select it, and its robot family."""

    name: str
    env_id: str
    family: str
    """`manipulator` or `hopper`: the robots the task's env accepts."""
    kwargs: Mapping[str, Any] = field(default_factory=dict)
    """Keyword arguments of `gymnasium.make` that pick this task out of its env id."""

    def __post_init__(self) -> None:
        object.__setattr__(self, "kwargs", MappingProxyType(dict(self.kwargs)))

    def make(self, **kwargs) -> gymnasium.Env:
        """`gymnasium.make(env_id, **task kwargs, **kwargs)` (split, pool, robot, mode, ...)."""
        from hcp_bench.envs.registration import register_envs

        register_envs()  # the ids (`import hcp_bench` registers them too)

        return gymnasium.make(self.env_id, **{**self.kwargs, **kwargs})


UNCHECKED: Mapping[str, Any] = MappingProxyType({"disable_env_checker": True})
"""`make` keywords for envs that train and test: Gymnasium's passive checker, which looks at
every step's values, costs about 5 % of a reacher step, and the tests check every env with
`gymnasium.utils.env_checker.check_env` instead."""

TASKS: Mapping[str, Task] = MappingProxyType(
    {
        task.name: task
        for task in (
            Task("reacher", "hcp_bench/Reacher-v0", "manipulator"),
            Task("peg-fixed", "hcp_bench/PegInsertion-v0", "manipulator", {"hole": "fixed"}),
            Task("peg-random", "hcp_bench/PegInsertion-v0", "manipulator", {"hole": "random"}),
            Task("hopper", "hcp_bench/Hopper-v0", "hopper"),
        )
    }
)


def get_task(name: str) -> Task:
    """The task called `name`; a ValueError that lists the tasks for any other name."""
    if name not in TASKS:
        raise ValueError(f"task: expected one of {list(TASKS)}, got {name!r}")
    return TASKS[name]


def manipulator_tasks() -> tuple[str, ...]:
    return tuple(name for name, task in TASKS.items() if task.family == "manipulator")
