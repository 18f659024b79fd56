"""The tests of a run beyond its final test: each `hcp-bench eval --run DIR` is kept in the run's
directory, and says before it starts how long it will take and, as it goes, the time left.

`DIR/evaluations/TIME-POOLS.json` (`EVALUATIONS`; TIME in UTC, `20261219T093000Z`; POOLS
`test-pools` for every test pool of the run's split, else the pools as `pool_file_name` writes
them, joined by `+`, after the split where it is not the run's) holds the `command`, the
`algorithm`, the checkpoint `tested` (its name in the run directory) and its counts, the
`arguments` (split, task, pools, trials, robots, seed, hopper steps, device, workers),
`git_commit`, `started_at`, `finished_at` (null until the last pool is done), `seconds` and
`episodes` so far, and the `results` (`PoolResult.to_dict`), rewritten as each pool finishes
(`EvaluationFile`), so an evaluation interrupted after some pools keeps them. The leaderboard
reads `evaluation.json`, the final test's, never these.

The time an evaluation will take (`expected_pace`) is reckoned from the run's last finished
evaluation here, else from its training (`progress.csv`'s last `wall_seconds` over its
episodes, validations included: a rough guide, as a training episode also learns and a test
episode of a manipulator ends at its first success), else it is measured on the first
episode (`EvaluationClock`).
"""

from __future__ import annotations

import datetime
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from hcp_bench.files import read_json
from hcp_bench.runner.reporting import counts_text
from hcp_bench.runner.rundir import git_commit, pool_file_name, read_progress, write_json

EVALUATIONS = "evaluations"
"""The folder, in a run directory, of its evaluations (one JSON file each)."""
ALL_TEST_POOLS = "test-pools"
"""The POOLS of an evaluation's file name that tested every test pool of the run's split."""
LINE_EVERY_EPISODES = 100
"""Without a progress bar, a line every this many episodes of a pool (and at its end)."""
FIRST_LINE_SECONDS = 60.0
"""Where no pace was known before it began, an evaluation that will take longer than this
says its time left after its first episode."""


@dataclass(frozen=True)
class Pace:
    """How long an episode of an evaluation takes in one process, and what says so."""

    seconds: float
    source: str


def expected_pace(directory: str | Path) -> Pace | None:
    """The pace of an evaluation of the run in `directory`: its last finished evaluation's,
    else its training's; None where neither is known (a row that trains nothing, a run
    without rows)."""
    directory = Path(directory)
    for path in sorted((directory / EVALUATIONS).glob("*.json"), reverse=True):
        try:
            kept = read_json(path)
            arguments, episodes = kept["arguments"], int(kept["episodes"])
            processes = _processes(int(arguments["workers"]), len(arguments["pools"]))
            if kept["finished_at"] and episodes > 0:
                return Pace(float(kept["seconds"]) * processes / episodes, f"its last evaluation's pace, {path.name}")
        except (KeyError, TypeError, ValueError):  # a file this version did not write: skipped
            continue
    try:
        rows = read_progress(directory)
    except ValueError:  # a broken progress.csv: eval says so where it matters, not here
        return None
    if rows and rows[-1]["episodes"] not in ("", "0"):
        seconds, episodes = float(rows[-1]["wall_seconds"]), int(rows[-1]["episodes"])
        return Pace(seconds / episodes, "its training's pace")
    return None


def _processes(workers: int, pools: int) -> int:
    """How many processes test `pools` pools with `workers` (eval's `--workers`)."""
    return max(1, min(workers, pools)) if workers > 1 and pools > 1 else 1


def plan_text(
    tested: dict[str, Any], split: str, pools: Sequence[str], trials: int, robots: int, pace: Pace | None, workers: int
) -> str:
    """What `eval --run` will do, in one line: the checkpoint, the pools, the sizes, the time."""
    counts = {unit: value for unit, value in tested.items() if unit != "checkpoint"}
    episodes = len(pools) * trials * robots
    processes = _processes(workers, len(pools))
    if pace is None:
        when = "the time left is measured on its first episode"
    else:
        seconds = pace.seconds * episodes / processes
        length = f"{seconds:.0f} s" if seconds < 90 else f"{seconds / 60:.1f} min"
        side_by_side = f" in {processes} processes" if processes > 1 else ""
        when = f"about {length}{side_by_side} ({pace.seconds:.2g} s an episode: {pace.source})"
    named = f"{len(pools)} pool{'s' * (len(pools) > 1)} of {split} ({', '.join(pools)})"
    return (
        f"testing {tested['checkpoint']} ({counts_text(counts)}) on {named}: {trials} trial{'s' * (trials > 1)} x "
        f"{robots} robots each, {episodes} episodes; {when}"
    )


class EvaluationClock:
    """Plain progress lines of an evaluation (`progress`), with the time left at the pace
    measured so far: a line every `LINE_EVERY_EPISODES` episodes of a pool and at its end, and,
    where no pace was said before (`known`), one after the first episode if it will take
    more than `FIRST_LINE_SECONDS`."""

    def __init__(self, episodes: int, known: bool, report: Callable[[str], None] | None = None) -> None:
        self.episodes = episodes
        self.known = known
        self.report = report or (lambda line: print(line, file=sys.stderr, flush=True))
        self.started = time.perf_counter()
        self.finished = 0  # episodes of the pools done

    def progress(self, pool: str, total: int, pools_after: int) -> Callable[[int, int], None]:
        """`evaluate_pool`'s progress callback for `pool` (`total` episodes)."""

        def report(done: int, _total: int) -> None:
            so_far = self.finished + done
            if done == total:
                self.finished += total
                self.report(f"  {pool}: {done}/{total} episodes")  # the next pool's lines say the time left
                return
            left = (time.perf_counter() - self.started) / so_far * (self.episodes - so_far)
            first = so_far == 1 and not self.known and left > FIRST_LINE_SECONDS
            if done % LINE_EVERY_EPISODES == 0 or first:
                after = f" ({pools_after} more pool{'s' * (pools_after > 1)} after it)" if pools_after else ""
                self.report(f"  {pool}: {done}/{total} episodes, about {left / 60:.1f} min left{after}")

        return report


class EvaluationFile:
    """One evaluation of a run, in `DIR/evaluations/`: begun with what it tests, rewritten as
    each pool's result comes (`add`), and finished (`finish`)."""

    def __init__(self, directory: str | Path, record: dict[str, Any], all_test_pools: bool, run_split: str) -> None:
        now = datetime.datetime.now(datetime.timezone.utc)
        arguments = record["arguments"]
        self.path = _free_path(Path(directory) / EVALUATIONS, now, arguments, all_test_pools, run_split)
        commit = git_commit()
        self.started = time.perf_counter()
        self.data = {
            **record,
            "git_commit": commit,
            "started_at": now.isoformat(timespec="seconds"),
            "finished_at": None,
            "seconds": 0.0,
            "episodes": 0,
            "results": [],
        }
        self._write()

    def add(self, result) -> None:
        """Keeps a pool's result (a PoolResult)."""
        arguments = self.data["arguments"]
        self.data["results"].append(result.to_dict())
        self.data["episodes"] += arguments["trials"] * arguments["robots"]
        self._write()

    def finish(self) -> Path:
        """Marks the evaluation finished; its path."""
        self.data["finished_at"] = datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")
        self._write()
        return self.path

    def discard(self) -> None:
        """Removes the file: results that are not one policy's (its checkpoint was replaced)."""
        self.path.unlink(missing_ok=True)

    def _write(self) -> None:
        self.data["seconds"] = round(time.perf_counter() - self.started, 1)
        write_json(self.path, self.data)


def _free_path(folder: Path, now: datetime.datetime, arguments: dict, all_test_pools: bool, run_split: str) -> Path:
    """`folder/TIME-POOLS.json`, with `-2`, `-3`, ... where an evaluation of the same second has it."""
    pools = ALL_TEST_POOLS if all_test_pools else "+".join(pool_file_name(pool) for pool in arguments["pools"])
    if arguments["split"] != run_split:
        pools = f"{arguments['split']}-{pools}"
    stem = f"{now.strftime('%Y%m%dT%H%M%SZ')}-{pools}"
    path, number = folder / f"{stem}.json", 1
    while path.exists():
        number += 1
        path = folder / f"{stem}-{number}.json"
    return path


def run_test_sizes(info: dict[str, Any]) -> tuple[int, int]:
    """The trials and robots of a run's own final test (its `run.json`'s `protocol`, else its
    preset's): what `eval --run` tests by default."""
    from hcp_bench.runner.plan import PROTOCOLS

    protocol = info.get("protocol") or {}
    preset = PROTOCOLS.get(info.get("preset"), PROTOCOLS["paper"])
    return int(protocol.get("test_trials", preset.test_trials)), int(protocol.get("test_robots", preset.test_robots))
