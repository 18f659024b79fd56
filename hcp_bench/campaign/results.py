"""The cells that read other cells' records.

- `eval`: the record's policy on other pools (another split of the same family), the paper's
  protocol: the pools' results.
- `adapt`: a learned-embedding record (HCP-I) on new robots, scored as it is (the mean vector)
  and after `adapt` in each of the cell's modes (the embedding only, or everything), each on
  `adapt_trials` x `adapt_robots` robots of the split's held-out pool: adapting costs
  `adapt_episodes` episodes a robot, so the cell says how many robots it used.
- `finetune`: of the records it reads (one per finding), the one whose held-out pool scored
  lowest, fine-tuned on that pool beside a from-scratch run of the same budget
  (`hcp-bench finetune`): each arm's curve and the episodes it took to reach `TARGET` (or the
  best it reached).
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
    if cell.kind == "finetune":
        return _finetune_cell(cell, sources, runs)
    if cell.kind == "adapt":
        return _adapt_cell(cell, sources)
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


TARGET = 0.8
"""The success a fine-tuning arm is timed to (the abstract's "far fewer episodes")."""


def weakest_held_out(sources: list[Path]) -> tuple[Path, str, float]:
    """(record, its split's held-out pool, its final score there) of the lowest such score."""
    from hcp_bench.files import read_json
    from hcp_bench.robots.splits import load_split

    found = []
    for record in sources:
        info = read_json(record / "run.json")
        split = load_split(info["split"])
        if not split.held_out:
            continue
        held = next(iter(split.test))
        results = {r["pool"]: r for r in read_json(record / "evaluation.json")["results"]}
        scores = [trial["score"] for trial in results[held]["trials"]]
        found.append((sum(scores) / len(scores), str(record), held))
    if not found:
        raise CellNotRunnable("no record with a held-out pool to fine-tune on")
    score, record, pool = min(found)
    return Path(record), pool, score


def _finetune_cell(cell: Cell, sources: list[Path], runs: Path) -> dict[str, Any]:
    from hcp_bench.runner.finetune import ARMS, FinetuneRequest, finetune
    from hcp_bench.runner.records import MANIFEST, materialize_record, sha256_of
    from hcp_bench.runner.rundir import read_progress

    record, pool, zero_shot = weakest_held_out(sources)
    run = materialize_record(record, Path(runs) / cell.id)
    budget = cell.episodes or 2000
    request = FinetuneRequest(run=run, pool=pool, unit="episodes", budget=budget, every=max(1, budget // 20))
    directory = finetune(request, report=lambda line: print(line, flush=True))
    arms = {}
    for arm in ARMS:
        rows = read_progress(directory / arm)
        curve = [(int(row["episodes"]), float(row["score"])) for row in rows]
        reached = next((episodes for episodes, score in curve if score >= TARGET), None)
        arms[arm] = {"curve": curve, "episodes_to_target": reached, "best": max(score for _, score in curve)}
    return {
        "cell": cell.id,
        "kind": cell.kind,
        "record": str(record),
        "record_sha256": sha256_of(record / MANIFEST),
        "pool": pool,
        "zero_shot": zero_shot,
        "target": TARGET,
        "arms": arms,
    }


def _adapt_cell(cell: Cell, sources: list[Path]) -> dict[str, Any]:
    from hcp_bench.robots.splits import load_split
    from hcp_bench.runner.evaluation import evaluate_pool, trial_robots
    from hcp_bench.runner.plan import split_task
    from hcp_bench.runner.records import MANIFEST, load_record, sha256_of

    if len(sources) != 1:
        raise CellNotRunnable(f"{cell.id}: expected one record to adapt, found {len(sources)}")
    (record,) = sources
    split = load_split(cell.split)
    pool, task = next(iter(split.test)), split_task(cell.split, cell.task)
    trials, robots = cell.adapt_trials, cell.adapt_robots
    ids = [robot for block in trial_robots(split, pool, trials, robots) for robot in block]
    scored = {}
    for mode in ("none", *cell.adapt_modes):
        algorithm, _ = load_record(record)
        if mode != "none":
            algorithm.adapt(ids, cell.adapt_episodes or 10, mode)
        scored[mode] = evaluate_pool(algorithm, cell.split, pool, task, trials=trials, robots=robots).to_dict()
        print(f"{cell.id}: {mode}: {scored[mode]['trials'][0]['score']:.1f}", flush=True)
    return {
        "cell": cell.id,
        "kind": cell.kind,
        "record": str(record),
        "record_sha256": sha256_of(record / MANIFEST),
        "pool": pool,
        "task": task,
        "adapt_episodes": cell.adapt_episodes or 10,
        "results": scored,
    }
