"""Where each cell of the plan stands: recorded, partly done, or to do; and its core-hours.

A training cell is **recorded** when its record is under `BOARDS/records/` and every pool of
its final test has a board row that names it with its `record.json`'s SHA-256; **partly done** when a run folder
on this machine (`RUNS/CELL`) or a stage record (`BOARDS/stages/CELL`) holds some of it; else
**to do**. An evaluation, adaptation or fine-tuning cell is recorded when its result file
is under `BOARDS/results/` (`result_path`), partly done while the cell it reads is not recorded.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from hcp_bench.campaign.plan import Cell, Plan
from hcp_bench.files import read_json

RECORDED, PARTLY, TO_DO = "recorded", "partly done", "to do"
RESULTS = "results"
"""The folder under the boards' of the results of the cells that train nothing."""


def cell_request(cell: Cell, runs: Path):
    """The `RunRequest` of a training cell: its run folder is `RUNS/CELL_ID/...`."""
    from hcp_bench.algorithms import Budget
    from hcp_bench.runner.plan import PROTOCOLS, RunRequest

    budget = None
    if cell.episodes is not None:
        budget = Budget(episodes=cell.episodes)
    elif cell.steps is not None:
        budget = Budget(steps=cell.steps)
    protocol = PROTOCOLS[cell.preset].with_changes(zero_shot_pools=cell.zero_shot or None)
    return RunRequest(
        algorithm=cell.algorithm,
        split=cell.split,
        task=cell.task,
        preset=cell.preset,
        budget=budget,
        seed=cell.seed,
        out=Path(runs) / cell.id,
        protocol=protocol,
    )


def cell_info(cell: Cell) -> dict[str, Any]:
    """What a training cell's `run.json` will record of it: enough to name its record."""
    from hcp_bench.algorithms import get_algorithm
    from hcp_bench.runner.plan import default_budget, split_task

    task = split_task(cell.split, cell.task)
    if cell.episodes is not None or cell.steps is not None:
        budget = {"episodes": cell.episodes, "steps": cell.steps}
    else:
        default = default_budget(get_algorithm(cell.algorithm), cell.preset, task)
        budget = {"episodes": default.episodes, "steps": default.steps}
    return {"algorithm": cell.algorithm, "split": cell.split, "task": task, "seed": cell.seed, "budget": budget}


def record_of_cell(cell: Cell, boards: Path) -> Path:
    from hcp_bench.runner.records import record_directory

    return record_directory(boards, cell_info(cell))


def result_path(cell: Cell, boards: Path) -> Path:
    return Path(boards) / RESULTS / f"{cell.id}.json"


def test_pools(cell: Cell) -> tuple[str, ...]:
    from hcp_bench.runner.evaluation import pools_to_test

    return cell.test or pools_to_test(cell.split)


@dataclass(frozen=True)
class CellState:
    cell: Cell
    state: str
    detail: str
    """What is there: the record, or how far the run folder or stage got."""
    expected_hours: float
    spent_hours: float


def cell_state(cell: Cell, plan: Plan, boards: Path, runs: Path) -> CellState:
    expected = expected_hours(cell, plan)
    if cell.kind != "train":
        path = result_path(cell, boards)
        if path.is_file():
            return CellState(cell, RECORDED, str(path), expected, float(read_json(path).get("wall_seconds", 0)) / 3600)
        return CellState(cell, TO_DO, "", expected, 0.0)
    record = record_of_cell(cell, boards)
    if (record / "record.json").is_file() and on_boards(record, boards):
        return CellState(cell, RECORDED, str(record), expected, _spent(record))
    folder = Path(runs) / cell.id
    runs_here = sorted(folder.glob("*/run.json")) if folder.is_dir() else []
    stage = Path(boards) / "stages" / cell.id
    if runs_here:
        directory = runs_here[0].parent
        return CellState(cell, PARTLY, f"run folder {directory}: {_how_far(directory)}", expected, _spent(directory))
    if (stage / "stage.json").is_file():
        return CellState(cell, PARTLY, f"stage record {stage}: {_how_far(stage)}", expected, _spent(stage))
    return CellState(cell, TO_DO, "", expected, 0.0)


def on_boards(record: Path, boards: Path) -> bool:
    """Whether every pool the record tested has a board row naming it with its manifest's sha256."""
    from hcp_bench.leaderboard.build import read_rows
    from hcp_bench.runner.records import MANIFEST, sha256_of

    manifest = read_json(record / MANIFEST)
    digest = sha256_of(record / MANIFEST)
    evaluation = read_json(record / "evaluation.json")
    pools = {result["pool"] for result in evaluation["results"]}
    board = Path(boards) / f"{manifest['task']}.csv"
    wanted = (f"records/{manifest['id']}", digest)
    named = {
        row["pool"]
        for row in read_rows(board)
        if wanted in zip(row.get("record", "").split(), row.get("record_sha256", "").split())
    }
    return pools <= named


def _how_far(directory: Path) -> str:
    from hcp_bench.runner.rundir import read_progress

    rows = read_progress(directory) if (directory / "progress.csv").is_file() else []
    tested = sorted(p.stem for p in (directory / "tested").glob("*.json")) if (directory / "tested").is_dir() else []
    trained = f"{rows[-1]['episodes']} episodes" if rows and rows[-1].get("episodes") else "not started"
    return trained + (f", {len(tested)} pools tested" if tested else "")


def _spent(directory: Path) -> float:
    """Core-hours spent: the training's wall seconds in its last progress row, and the final
    test's (its results' own wall seconds, where kept)."""
    from hcp_bench.runner.rundir import read_progress

    seconds = 0.0
    if (directory / "progress.csv").is_file():
        rows = read_progress(directory)
        seconds += float(rows[-1]["wall_seconds"]) if rows else 0.0
    evaluation = directory / "evaluation.json"
    if evaluation.is_file():
        seconds += float(read_json(evaluation).get("test_seconds", 0.0) or 0.0)
    return seconds / 3600


def expected_hours(cell: Cell, plan: Plan) -> float:
    """The plan's estimate of a cell's core-hours (`[cost]`): training plus the final test."""
    if cell.kind == "train":
        info = cell_info(cell)
        cost = plan.cost.get(info["task"], {})
        budget = info["budget"]
        training = (budget.get("episodes") or 0) * cost.get("episode_s", 0.0) + (budget.get("steps") or 0) * cost.get(
            "step_s", 0.0
        )
        return training / 3600 + len(test_pools(cell)) * cost.get("test_pool_h", 0.0)
    if cell.kind == "finetune":
        return 2 * (cell.episodes or 0) * 1.6 / 3600
    pools = cell.test or ("test:hopper",)
    modes = max(1, len(cell.adapt_modes))
    return modes * len(pools) * 0.25


def campaign_states(plan: Plan, boards: Path, runs: Path) -> list[CellState]:
    return [cell_state(cell, plan, boards, runs) for cell in plan.cells]
