"""A run's checkpoints: what each counts, how it is saved after its row of `progress.csv`, and
the best validation's checkpoint that `--test-policy best-val` tests (`best.pt`, `best.json`).

An algorithm's count is its own `episodes`/`steps` where it keeps them (ours do, a plug-in
need not: `counted`); for one that keeps none, `checkpoint-count.json` records the count of
each checkpoint with its SHA-256 (`save_checkpoint`, `recorded_count`). The file names are
`hcp_bench.runner.rundir`'s.
"""

from __future__ import annotations

import math
import os
import shutil
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from hcp_bench.algorithms import Algorithm, Budget
from hcp_bench.files import BrokenFile, atomic_path, read_json
from hcp_bench.runner.plan import RunPlan, resolve_device, training_env_factory
from hcp_bench.runner.rundir import (
    BEST_CHECKPOINT,
    BEST_RECORD,
    CHECKPOINT,
    CHECKPOINT_COUNT,
    file_sha256,
    write_json,
)


def counted(algorithm: Algorithm, unit: str) -> int | None:
    """The algorithm's own count of `unit` (episodes or steps), if it keeps one (ours do; a
    plug-in need not)."""
    value = getattr(algorithm, unit, None)
    return int(value) if isinstance(value, (int, np.integer)) else None


def counts_of(algorithm: Algorithm) -> dict[str, int]:
    """The algorithm's episodes and steps, as far as it counts them: which policy was tested."""
    return {unit: value for unit in ("episodes", "steps") if (value := counted(algorithm, unit)) is not None}


def train_chunk(algorithm: Algorithm, unit: str, chunk: int, done: int, callback=None) -> int:
    """Trains `chunk` more `unit`s (episodes or steps) from `done`; the count reached: the
    algorithm's own where it keeps one, else `done + chunk` (it trained the chunk it got)."""
    before = counted(algorithm, unit)
    algorithm.train(Budget(**{unit: chunk}), callback)
    after = counted(algorithm, unit)
    return after if before is not None and after is not None and after > before else done + chunk


def save_checkpoint(algorithm: Algorithm, directory: Path, unit: str, done: int) -> None:
    """Saves `checkpoint.pt`, after the row of `done` (a kill between leaves a row resume
    drops); for an algorithm without its own count, records `done` beside it."""
    path = directory / CHECKPOINT
    algorithm.save(path)
    if algorithm.learns and counted(algorithm, unit) is None:
        write_json(directory / CHECKPOINT_COUNT, {unit: done, "checkpoint_sha256": file_sha256(path)})


def recorded_count(directory: Path) -> dict[str, int]:
    """The count `save_checkpoint` recorded for the checkpoint in `directory`; empty where there
    is none, or where the checkpoint is newer than the record (a kill between the two writes:
    the checkpoint then holds the last row's count)."""
    path = directory / CHECKPOINT_COUNT
    if not path.is_file() or not (directory / CHECKPOINT).is_file():
        return {}
    record = read_json(path)
    if not isinstance(record, dict):
        raise BrokenFile(f"{path} is not a count hcp-bench wrote (not a JSON object)")
    if record.get("checkpoint_sha256") != file_sha256(directory / CHECKPOINT):
        return {}
    try:
        return {unit: int(record[unit]) for unit in ("episodes", "steps") if unit in record}
    except (TypeError, ValueError) as error:
        raise BrokenFile(f"{path} is not a count hcp-bench wrote ({error})") from None


def best_row(rows: Sequence[dict]) -> int | None:
    """The index of the best validation row (None without rows): the highest `val_score`; of
    rows that tie (success rates of 50 robots often do), on a manipulator the one nearest the
    goal (`val_distance`, the authors' own criterion; blank, in rows from before the column,
    counts as farthest); then the earliest."""

    def number(text: Any, missing: float) -> float:
        value = float(text) if text not in (None, "") else missing
        return missing if math.isnan(value) else value

    def rank(index: int) -> tuple[float, float, int]:
        row = rows[index]
        near = number(row.get("val_distance"), math.inf) if row.get("val_metric") == "success" else 0.0
        return -number(row["val_score"], -math.inf), near, index

    return min(range(len(rows)), key=rank) if rows else None


def keep_best(algorithm: Algorithm, directory: Path, rows: Sequence[dict]) -> None:
    """After the checkpoint of `rows[-1]`: where that row is the best (`best_row`), `best.pt`
    becomes its checkpoint and `best.json` names it. `best.pt` is a hard link where the
    algorithm saves as `Algorithm.save` does, atomically into a new file (the next checkpoint
    then leaves the link's file alone: no copy of hundreds of MB); else, or where the file
    system has no hard links, a copy."""
    if best_row(rows) != len(rows) - 1:
        return
    source, target = directory / CHECKPOINT, directory / BEST_CHECKPOINT
    with atomic_path(target) as temporary:
        try:
            if type(algorithm).save is not Algorithm.save:
                raise OSError("a save of its own may write into the file the link shares")
            temporary.unlink()
            os.link(source, temporary)
        except OSError:
            shutil.copyfile(source, temporary)
    write_json(directory / BEST_RECORD, {**_best_record(rows, len(rows) - 1), "checkpoint_sha256": file_sha256(target)})


def _best_record(rows: Sequence[dict], index: int) -> dict[str, str | int]:
    """What `best.json` says of row `index`: its number (from 1) and its fields, as text."""
    return {"row": index + 1, **{key: str(value) for key, value in rows[index].items()}}


def check_best(directory: Path, rows: Sequence[dict], *, last_may_lag: bool = True) -> None:
    """A BrokenFile where `best.pt` is not the checkpoint of the best of `rows` (`best.json`
    names another row, or `best.pt` is not the file it names). With `last_may_lag` (a resume,
    before it writes), a best that is the last row passes: `best.pt` may lag it (a kill between
    its checkpoint and `keep_best`), and the resume links it again (`continue_run`)."""
    index = best_row(rows)
    if index is None or (last_may_lag and index == len(rows) - 1):
        return
    path, checkpoint = directory / BEST_RECORD, directory / BEST_CHECKPOINT
    record = read_json(path, {"row"}) if path.is_file() else {}
    sha256 = record.pop("checkpoint_sha256", None)
    same_file = checkpoint.is_file() and sha256 == file_sha256(checkpoint)
    if record != _best_record(rows, index) or not same_file:
        state = "is missing" if not checkpoint.is_file() else "is the file it names" if same_file else "is another file"
        raise BrokenFile(
            f"{directory}: {BEST_CHECKPOINT} should be the checkpoint of row {index + 1} of progress.csv, its best "
            f"validation ({BEST_RECORD} names row {record.get('row')}, and {BEST_CHECKPOINT} {state}): the best "
            "checkpoint is lost; start the run again"
        )


def load_best(plan: RunPlan, directory: Path) -> Algorithm:
    """The algorithm as `best.pt` holds it: the file `best.json` names (`check_best`)."""
    factory = training_env_factory(plan.algorithm_class, plan.request.split, plan.task)
    return plan.algorithm_class.load(directory / BEST_CHECKPOINT, factory, device=resolve_device(plan.request.device))
