"""One cell of the campaign, in a process of its own: `python -m hcp_bench.campaign.worker CELL`.

Exit status 0: the cell is recorded (its rows and record, or its result file, are under the
boards, ready to commit); `STOPPED` (3): it stopped at the deadline, everything written, and
goes on from there next time; anything else: it failed (the traceback is in its log).
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
import time
from pathlib import Path

from hcp_bench.campaign.plan import Cell, Plan, load_plan
from hcp_bench.campaign.run import STOPPED, waits_for
from hcp_bench.campaign.state import cell_info, cell_request, on_boards, record_of_cell, result_path
from hcp_bench.files import atomic_path


def run_cell(cell: Cell, plan: Plan, boards: Path, runs: Path, deadline: float | None = None) -> bool:
    """Works on `cell` until it is recorded (True) or the deadline comes (False)."""
    if cell.kind == "train":
        return _train_cell(cell, plan, boards, runs, deadline)
    return _result_cell(cell, plan, boards, runs, deadline)


def _train_cell(cell: Cell, plan: Plan, boards: Path, runs: Path, deadline: float | None) -> bool:
    from hcp_bench.leaderboard.build import build, is_repository_boards
    from hcp_bench.runner.records import RECORDS, publish_record, restore_stage, stage_directory, write_stage
    from hcp_bench.runner.rundir import EVALUATION, RUN_INFO, git_commit
    from hcp_bench.runner.train import RunEvents, RunStopped, resume, run_training

    if is_repository_boards(Path(boards)) and str(git_commit() or "").endswith("+dirty"):
        raise CellNotRecorded(f"{cell.id}: this checkout has changes, so its rows would never reach {boards}: commit")
    request = cell_request(cell, runs)
    directory = request.directory
    stage = stage_directory(boards, cell.id)
    staged = {"at": _staged_at(stage)}

    def after_checkpoint(where: Path, counts: dict[str, int]) -> None:
        by_steps = cell_info(cell)["budget"]["steps"] is not None  # the budget's unit (the hopper's: steps)
        unit, every = ("steps", plan.stage_every_steps) if by_steps else ("episodes", plan.stage_every_episodes)
        done = counts.get(unit, 0)
        if done // every > staged["at"] // every:
            write_stage(where, boards, cell.id)
            staged["at"] = done
            print(f"stage record at {done} {unit}: {stage}", flush=True)

    def after_pool(where: Path, pool: str) -> None:
        write_stage(where, boards, cell.id)  # the finished pools survive a lost folder too
        print(f"stage record with {pool} tested: {stage}", flush=True)

    def stop() -> bool:
        return deadline is not None and time.time() > deadline

    events = RunEvents(after_checkpoint=after_checkpoint, after_pool=after_pool, stop=stop)
    try:
        if not (directory / RUN_INFO).is_file() and (stage / "stage.json").is_file():
            shutil.rmtree(directory, ignore_errors=True)  # a folder the stage may not restore into
            restore_stage(stage, directory)
            print(f"restored {directory} from {stage}", flush=True)
        if (directory / EVALUATION).is_file():
            pass  # trained and tested: publish it
        elif (directory / RUN_INFO).is_file():
            resume(directory, events=events)
        else:
            run_training(request, events=events)
    except RunStopped as stopped:
        print(f"stopped: {stopped}", flush=True)
        return False
    record = publish_record(directory, boards)
    refused: list[str] = []
    build(Path(boards) / RECORDS, Path(boards), report=lambda line: (refused.append(line), print(line, flush=True)))
    if not on_boards(record, Path(boards)):  # the boards left its rows out (a test smaller than the paper's, +dirty)
        why = "; ".join(refused)
        raise CellNotRecorded(f"{cell.id}: {record} is published, but the boards left its rows out: {why}")
    shutil.rmtree(stage, ignore_errors=True)  # the record replaces it
    print(f"recorded {record}", flush=True)
    return True


class CellNotRecorded(RuntimeError):
    """A cell whose record the boards do not show: it is not done, and its stage stays."""


def _staged_at(stage: Path) -> int:
    from hcp_bench.runner.records import stage_counts

    if not (stage / "stage.json").is_file():
        return 0
    counts = stage_counts(stage)
    return counts.get("episodes", counts.get("steps", 0))


def _result_cell(cell: Cell, plan: Plan, boards: Path, runs: Path, deadline: float | None) -> bool:
    """An eval, adapt or finetune cell: its result file from the record(s) it reads."""
    from hcp_bench.campaign import results

    sources = [record_of_cell(other, boards) for other in waits_for(cell, plan)]
    started = time.perf_counter()
    data = results.run_result_cell(cell, sources, boards, runs, deadline)
    if data is None:
        return False
    data["wall_seconds"] = round(time.perf_counter() - started, 1)
    path = result_path(cell, boards)
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(path) as temporary:
        temporary.write_text(json.dumps(data, indent=2) + "\n")
    print(f"recorded {path}", flush=True)
    return True


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m hcp_bench.campaign.worker")
    parser.add_argument("cell")
    parser.add_argument("--plan", default="leaderboards/plan.toml")
    parser.add_argument("--boards", default="leaderboards")
    parser.add_argument("--runs", default="runs/campaign")
    parser.add_argument("--deadline", type=float, default=None, help="seconds since the epoch")
    args = parser.parse_args(argv)
    plan = load_plan(args.plan)
    cell = plan.cell(args.cell)
    print(f"{time.strftime('%Y-%m-%d %H:%M:%S')} {cell.id}: working", flush=True)
    try:
        done = run_cell(cell, plan, Path(args.boards), Path(args.runs), args.deadline)
    except KeyboardInterrupt:  # the campaign's hard stop at its hours: the run's files are consistent
        print(f"{time.strftime('%Y-%m-%d %H:%M:%S')} {cell.id}: interrupted at the campaign's end", flush=True)
        return STOPPED
    return 0 if done else STOPPED


if __name__ == "__main__":
    sys.exit(main())
