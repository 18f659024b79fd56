"""Normalised scores: a row's mean put between its pool's `random` row (0) and its `oracle` row
(100), as D4RL normalises a return between a random and an expert policy, and their means over
a split's held-out and seen pools (`pool_aggregates`).

A row's reference rows are those of the same robots under the same protocol (`POOL_KEY`: task,
split, pool, trials, robots, split and bank hashes, benchmark version): a 1 x 2 smoke `random`
row is no floor for a 10 x 100 row. Where several `random` (or `oracle`) rows share a pool
(other seeds or presets), the one with the most seeds counts, then the latest. A pool without
either, or whose oracle does not beat random, gives no normalised score: the hopper has no
oracle, and its floor `zero-action` is no ceiling.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Iterable
from typing import Any

from hcp_bench.leaderboard.schema import KEY, KEY_DEFAULTS
from hcp_bench.leaderboard.schema import sort_key as _sort_key

LOW, HIGH = "random", "oracle"
"""The algorithms whose rows are 0 and 100."""
POOL_KEY = ("task", "split", "pool", "trials", "robots", "split_sha256", "bank_sha256", "benchmark_version")
"""What a row shares with the reference rows it is normalised by."""
GROUP_KEY = ("task", *(column for column in KEY if column != "pool"))
"""What the rows averaged into one aggregate share: a row's key but its pool (one method, one
config, budget and protocol on one split)."""


def _value(row: dict[str, Any], column: str) -> str:
    value = row.get(column)
    return str(KEY_DEFAULTS.get(column, "") if value in (None, "") else value)


def _pool(row: dict[str, Any]) -> tuple[str, ...]:
    return tuple(_value(row, column) for column in POOL_KEY)


def reference_means(rows: Iterable[dict[str, Any]]) -> dict[tuple[str, ...], dict[str, float]]:
    """Each pool (`POOL_KEY`) -> the mean of its `random` and of its `oracle` row, where it has them."""
    chosen: dict[tuple[str, ...], dict[str, dict[str, Any]]] = defaultdict(dict)
    for row in rows:
        if row["algorithm"] not in (LOW, HIGH):
            continue
        before = chosen[_pool(row)].get(row["algorithm"])
        if before is None or _rank(row) > _rank(before):
            chosen[_pool(row)][row["algorithm"]] = row
    return {pool: {name: float(row["mean"]) for name, row in found.items()} for pool, found in chosen.items()}


def _rank(row: dict[str, Any]) -> tuple[int, str]:
    return int(row["seeds"]), str(row.get("date") or "")


def normalised_score(row: dict[str, Any], references: dict[tuple[str, ...], dict[str, float]]) -> float | None:
    """100 (mean - random) / (oracle - random) of `row`'s pool; None where the pool lacks
    either reference row, or its oracle is no better than random."""
    found = references.get(_pool(row), {})
    if LOW not in found or HIGH not in found or found[HIGH] <= found[LOW]:
        return None
    return 100 * (float(row["mean"]) - found[LOW]) / (found[HIGH] - found[LOW])


def with_normalised(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """`rows`, each with its `normalised` score (3 decimals; empty where it has none) among them."""
    references = reference_means(rows)
    filled = []
    for row in rows:
        score = normalised_score(row, references)
        filled.append({**row, "normalised": "" if score is None else round(score, 3)})
    return filled


def held_out_pools(split_name: str) -> tuple[tuple[str, ...], tuple[str, ...]] | None:
    """(the split's held-out types' test pools, its seen types' test pools); None for a split
    that is not one of ours."""
    from hcp_bench.robots.splits import load_split

    try:
        split = load_split(split_name)
    except (ValueError, LookupError, OSError):
        return None
    held_out = tuple(pool for pool in split.test if pool.removeprefix("test:") in split.held_out)
    return held_out, tuple(pool for pool in split.test if pool not in held_out)


def pool_aggregates(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per `GROUP_KEY` with a normalised score: the mean normalised score over the split's
    held-out pools (`held_out`, over `held_out_pools` of them) and over its seen types' pools
    (`seen`, `seen_pools`), None where no such pool of the group has a score. A pool counts once
    it has a row of the group with a score, so a mean is over the pools that were tested."""
    groups: dict[tuple[str, ...], list[dict[str, Any]]] = defaultdict(list)
    for row in with_normalised(rows):
        if row["normalised"] != "":
            groups[tuple(_value(row, column) for column in GROUP_KEY)].append(row)
    aggregates = []
    for key, members in sorted(groups.items(), key=lambda item: _sort_key(item[0])):
        pools = held_out_pools(key[GROUP_KEY.index("split")])
        if pools is None:
            continue
        aggregate: dict[str, Any] = dict(zip(GROUP_KEY, key, strict=True))
        for name, wanted in zip(("held_out", "seen"), pools, strict=True):
            scores = [float(row["normalised"]) for row in members if row["pool"] in wanted]
            aggregate[name] = sum(scores) / len(scores) if scores else None
            aggregate[f"{name}_pools"] = len(scores)
        aggregates.append(aggregate)
    return aggregates
