"""Algorithms by name, found through the entry-point group `hcp_bench.algorithms`.

Any installed distribution registers an algorithm in its packaging metadata, as hcp-bench's
own baselines do in `setup.cfg`:

    [options.entry_points]
    hcp_bench.algorithms =
        my-algo = my_package.module:MyAlgorithm

Entry points are read when a name is first looked up, and an algorithm's module is imported
only when that algorithm is asked for. Two distributions registering one name is an error;
an unknown name lists the closest registered ones.
"""

from __future__ import annotations

import difflib
from dataclasses import dataclass
from importlib.metadata import EntryPoint, entry_points

from hcp_bench.algorithms.protocol import Algorithm

GROUP = "hcp_bench.algorithms"


@dataclass(frozen=True)
class Registration:
    """One registered algorithm: its name, where it comes from, and how to load it."""

    name: str
    distribution: str
    version: str
    entry_point: EntryPoint

    def load(self) -> type[Algorithm]:
        loaded = self.entry_point.load()
        if not (isinstance(loaded, type) and issubclass(loaded, Algorithm)):
            raise TypeError(f"{self.entry_point.value} (algorithm {self.name!r}) is not an Algorithm subclass")
        if loaded.name != self.name:
            raise TypeError(f"{self.entry_point.value} is registered as {self.name!r} but names itself {loaded.name!r}")
        return loaded


def registrations() -> dict[str, Registration]:
    """Every registered algorithm by name (nothing is imported)."""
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
    return dict(sorted(found.items()))


def get_algorithm(name: str) -> type[Algorithm]:
    """The algorithm class registered as `name`."""
    found = registrations()
    if name not in found:
        by_lower = {known.lower(): known for known in found}  # `HCP-E` -> hcp-e, in any case
        closest = [
            by_lower[close] for close in difflib.get_close_matches(name.lower(), list(by_lower), n=3, cutoff=0.4)
        ]
        hint = f"; did you mean {', '.join(closest)}?" if closest else ""
        raise ValueError(f"no algorithm {name!r}{hint} (registered: {', '.join(found) or 'none'})")
    return found[name].load()


def algorithm_table() -> list[dict[str, str]]:
    """One row per registered algorithm: name, distribution, version, what it conditions on."""
    rows = []
    for name, registration in registrations().items():
        algorithm = registration.load()
        rows.append(
            {
                "name": name,
                "distribution": registration.distribution,
                "version": registration.version,
                "conditions_on": algorithm.conditions_on,
            }
        )
    return rows
