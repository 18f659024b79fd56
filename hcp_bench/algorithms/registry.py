"""Algorithms by name, found through the entry-point group `hcp_bench.algorithms`.

Any installed distribution registers an algorithm in its packaging metadata, as hcp-bench's
own baselines do in `setup.cfg`:

    [options.entry_points]
    hcp_bench.algorithms =
        my-algo = my_package.module:MyAlgorithm

Entry points are read when a name is first looked up, and an algorithm's module is imported
only when that algorithm is asked for. Two distributions registering one name is an error;
an unknown name lists the closest registered ones. A plug-in that is broken (its module does
not import, its target is not an `Algorithm`, or names itself otherwise) breaks only itself:
asking for it raises `BrokenAlgorithm`, one line naming its distribution and why, and
`hcp-bench algos list` lists it as broken beside the others.

A class can also be registered in this process only, without packaging it (a notebook's
policy): `register(MyAlgorithm)`, and `unregister("my-algo")`. Processes that hcp-bench spawns
(`--test-workers`, `eval --workers`, sweeps) do not see it: it runs in this process only.
"""

from __future__ import annotations

import difflib
from dataclasses import dataclass
from importlib.metadata import EntryPoint, entry_points
from typing import Any

from hcp_bench.algorithms.protocol import Algorithm

GROUP = "hcp_bench.algorithms"
IN_PROCESS = "(this process)"
"""The distribution `registrations` gives an algorithm registered with `register`."""

_REGISTERED: dict[str, type[Algorithm]] = {}
"""The algorithms registered in this process (`register`), by name."""


class BrokenAlgorithm(ValueError, TypeError):
    """A registered algorithm that cannot be used: its entry point does not import, is not an
    `Algorithm` subclass, or names itself otherwise. A ValueError, so that the command line
    reports it in one line (its cause, the import's traceback, is chained); a TypeError too,
    as a target of the wrong type was reported before."""

    def __init__(self, message: str, reason: str = "") -> None:
        super().__init__(message)
        self.reason = reason or message
        """Why, without which algorithm: what `hcp-bench algos list` shows beside its name."""


@dataclass(frozen=True)
class Registration:
    """One registered algorithm: its name, where it comes from, and how to load it."""

    name: str
    distribution: str
    version: str
    entry_point: EntryPoint | None = None
    algorithm: type[Algorithm] | None = None
    """The class itself, for one registered in this process (`register`)."""

    @property
    def target(self) -> str:
        """`module:attr`, where the algorithm's class is."""
        if self.entry_point is not None:
            return self.entry_point.value
        return f"{self.algorithm.__module__}:{self.algorithm.__qualname__}"

    def load(self) -> type[Algorithm]:
        """The algorithm's class; a `BrokenAlgorithm` naming the distribution and why it cannot be used."""
        if self.algorithm is not None:
            return self.algorithm
        try:
            loaded = self.entry_point.load()
        except Exception as error:  # any error of the plug-in's import is the plug-in's
            module = self.target.partition(":")[0]
            why = _first_line(error)
            raise self._broken(f"{self.target} does not import ({why}; `import {module}` shows where)") from error
        if not (isinstance(loaded, type) and issubclass(loaded, Algorithm)):
            raise self._broken(f"{self.target} is not an Algorithm subclass")
        if getattr(loaded, "name", None) != self.name:
            raise self._broken(
                f"{self.target} is registered as {self.name!r} but names itself {getattr(loaded, 'name', None)!r}"
            )
        return loaded

    def _broken(self, reason: str) -> BrokenAlgorithm:
        message = f"algorithm {self.name!r} of {self.distribution} {self.version} cannot be used: {reason}"
        return BrokenAlgorithm(message, reason)


def _first_line(error: BaseException) -> str:
    lines = str(error).strip().splitlines()
    return f"{type(error).__name__}: {lines[0]}" if lines else type(error).__name__


def registrations() -> dict[str, Registration]:
    """Every registered algorithm by name (nothing is imported): the installed entry points and
    those registered in this process. A ValueError for a name registered twice."""
    found: dict[str, Registration] = {}
    for entry in entry_points(group=GROUP):
        distribution = entry.dist.name if entry.dist is not None else "?"
        version = entry.dist.version if entry.dist is not None else "?"
        if entry.name in found:
            if found[entry.name].entry_point.value == entry.value and found[entry.name].distribution == distribution:
                continue  # the same distribution seen twice on the path
            raise ValueError(
                f"algorithm {entry.name!r} is registered twice: by {found[entry.name].distribution} "
                f"({found[entry.name].entry_point.value}) and by {distribution} ({entry.value})"
            )
        found[entry.name] = Registration(entry.name, distribution, version, entry)
    for name, algorithm in _REGISTERED.items():
        if name in found:  # a distribution installed since `register` registered the name
            raise ValueError(
                f"algorithm {name!r} is registered twice: by {found[name].distribution} ({found[name].target}) "
                f"and in this process ({algorithm.__module__}:{algorithm.__qualname__})"
            )
        found[name] = Registration(name, IN_PROCESS, "-", algorithm=algorithm)
    return dict(sorted(found.items()))


def get_algorithm(name: str) -> type[Algorithm]:
    """The algorithm class registered as `name`; a ValueError for an unknown name (listing the
    closest), a `BrokenAlgorithm` for one that cannot be used."""
    found = registrations()
    if name not in found:
        by_lower = {known.lower(): known for known in found}  # `HCP-E` -> hcp-e, in any case
        closest = [
            by_lower[close] for close in difflib.get_close_matches(name.lower(), list(by_lower), n=3, cutoff=0.4)
        ]
        hint = f"; did you mean {', '.join(closest)}?" if closest else ""
        raise ValueError(f"no algorithm {name!r}{hint} (registered: {', '.join(found) or 'none'})")
    return found[name].load()


def register(algorithm: type[Algorithm]) -> type[Algorithm]:
    """Registers `algorithm` (an `Algorithm` subclass) under its `name` in this process, so that
    `get_algorithm`, `hcp_bench.runner` and `hcp_bench.evaluate` find it without a package; a
    ValueError where the name is registered already. Returns the class (a decorator too)."""
    if not (isinstance(algorithm, type) and issubclass(algorithm, Algorithm)):
        raise TypeError(f"register: expected an Algorithm subclass, got {algorithm!r}")
    name = getattr(algorithm, "name", None)
    if not isinstance(name, str) or not name.strip():
        raise ValueError(f"register: {algorithm.__qualname__} needs a `name` (the name to run it by)")
    if _REGISTERED.get(name) is algorithm:
        return algorithm  # the same class again (a notebook cell run twice)
    known = registrations()
    if name in known:
        how = "unregister it first to replace it" if known[name].distribution == IN_PROCESS else "choose another name"
        raise ValueError(
            f"register: algorithm {name!r} is registered already, by {known[name].distribution} "
            f"({known[name].target}): {how}"
        )
    _REGISTERED[name] = algorithm
    return algorithm


def unregister(name: str) -> None:
    """Forgets the algorithm `register` registered as `name`; a ValueError for any other name
    (an installed distribution's is unregistered by uninstalling it)."""
    if name not in _REGISTERED:
        raise ValueError(f"unregister: no algorithm {name!r} was registered in this process ({_registered_here()})")
    del _REGISTERED[name]


def _registered_here() -> str:
    return f"registered here: {', '.join(sorted(_REGISTERED))}" if _REGISTERED else "none was"


def supported_tasks(algorithm: type[Algorithm]) -> tuple[str, ...]:
    """The tasks (`hcp_bench.envs.tasks`) of the robot families the algorithm acts on."""
    from hcp_bench.envs.tasks import TASKS

    return tuple(name for name, task in TASKS.items() if task.family in algorithm.families)


def algorithm_table() -> list[dict[str, Any]]:
    """One row per registered algorithm: name, distribution, version, the tasks it supports and
    what it conditions on, and `broken`: why it cannot be used (empty where it can)."""
    rows = []
    for name, registration in registrations().items():
        row = {"name": name, "distribution": registration.distribution, "version": registration.version}
        try:
            algorithm = registration.load()
        except BrokenAlgorithm as error:
            rows.append({**row, "tasks": (), "conditions_on": "", "broken": error.reason})
            continue
        tasks, conditions_on = supported_tasks(algorithm), algorithm.conditions_on
        rows.append({**row, "tasks": tasks, "conditions_on": conditions_on, "broken": ""})
    return rows
