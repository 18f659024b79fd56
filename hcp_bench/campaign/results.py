"""The cells that train nothing new: they read other cells' records.

- `eval`: the record's policy on other pools (another split of the same family), the paper's
  protocol: the pools' results.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

from hcp_bench.campaign.plan import Cell


class CellNotRunnable(ValueError):
    """A cell this version cannot run (its kind is not implemented yet, or its inputs are missing)."""


def run_result_cell(
    cell: Cell, sources: list[Path], boards: Path, runs: Path, deadline: float | None
) -> dict[str, Any] | None:
    """The cell's result (a JSON-able dict), or None where it stopped at the deadline."""
    if cell.kind == "eval":
        return _eval_cell(cell, sources, deadline)
    raise CellNotRunnable(f"{cell.id}: campaign cells of kind {cell.kind!r} are not implemented yet")


def _eval_cell(cell: Cell, sources: list[Path], deadline: float | None) -> dict[str, Any] | None:
    from hcp_bench.runner.evaluation import evaluate_pool, pools_to_test
    from hcp_bench.runner.plan import split_task
    from hcp_bench.runner.records import MANIFEST, load_record, sha256_of

    if len(sources) != 1:
        raise CellNotRunnable(f"{cell.id}: expected one record to evaluate, found {len(sources)}")
    (record,) = sources
    algorithm, _ = load_record(record)
    task = split_task(cell.split, cell.task)
    results = []
    for pool in cell.test or pools_to_test(cell.split):
        if deadline is not None and time.time() > deadline:
            return None
        results.append(evaluate_pool(algorithm, cell.split, pool, task).to_dict())
    return {
        "cell": cell.id,
        "kind": cell.kind,
        "record": str(record),
        "record_sha256": sha256_of(record / MANIFEST),
        "split": cell.split,
        "task": task,
        "results": results,
    }
