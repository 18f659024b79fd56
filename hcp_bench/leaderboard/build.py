"""Leaderboard rows from finished run directories: `hcp-bench leaderboard build`.

A run directory counts once it has `evaluation.json` (written by `hcp-bench run` when its
training and final test are done). Runs are grouped by (task, split, test pool, algorithm,
its distribution's version, preset, budget, config, the test's trials and robots, the policy
it tests, split and bank hashes, the benchmark's version); each group is one row (`COLUMNS`,
documented in docs/leaderboards.md), and a seed may appear in it once (`DuplicateSeed`):

- `mean`, `std`: over every trial of every seed (success rates, or returns on the hopper),
  as the paper reports a single model's 10 trials;
- `iqm`, `iqm_low`, `iqm_high`: the interquartile mean of the seeds' scores (each seed's mean
  over its trials) with a 95 % bootstrap interval over seeds (scipy, 2,000 resamples, seeded;
  with one seed the interval is that seed's score). The IQM trims a quarter of the seeds at
  each end, rounded down as rliable does: below four seeds it trims none and is their mean.
  A stratified bootstrap (rliable's) resamples runs within each task; a row holds one pool,
  the one stratum, so resampling its seeds is that bootstrap;
- `normalised`: the mean between its pool's `random` (0) and `oracle` (100) rows on the board;
- provenance: distribution and version, config, split and bank hashes, git commits, hardware,
  finish date, and the command that reproduces the row.

`build` writes `leaderboards/<task>.csv` for every task it found, under a lock, so that two
builders (sweep workers finishing at once) run one after the other, and each file is
replaced atomically. A board's rows that the runs do not rebuild are kept; a rebuilt row
replaces the board's only if it holds every seed of it (`build`). The repository's own boards
take no result of a test smaller than the paper's, nor of a run with uncommitted changes,
unless asked (`repository_refusal`).
"""

from __future__ import annotations

import csv
import fcntl
import functools
import hashlib
import json
import shlex
from collections import defaultdict
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

from hcp_bench.algorithms.renames import migrated_run_info
from hcp_bench.files import BrokenFile, atomic_path, read_json
from hcp_bench.leaderboard.schema import KEY, KEY_DEFAULTS
from hcp_bench.leaderboard.schema import sort_key as _sort_key

COLUMNS = (
    "task",
    "split",
    "pool",
    "algorithm",
    "distribution",
    "distribution_version",
    "preset",
    "budget_episodes",
    "budget_steps",
    "trained_episodes",
    "trained_steps",
    "seeds",
    "seed_list",
    "metric",
    "mean",
    "std",
    "iqm",
    "iqm_low",
    "iqm_high",
    "trials",
    "robots",
    "test_policy",
    "final_distance",
    "episode_length",
    "wall_seconds",
    "hardware",
    "config_sha256",
    "split_sha256",
    "bank_sha256",
    "git_commit",
    "date",
    "command",
    "record",
    "record_sha256",
    "stage_restarts",
    "benchmark_version",
    "normalised",
)
"""A row's columns. `record`: the records of its seeds (`records/TASK/NAME` under the boards,
in seed order, `-` for a seed without one) and `record_sha256` the SHA-256 of each one's
`record.json`; `stage_restarts`: where a seed's run went on from a stage record with an empty
replay, because its run folder was lost (`seed 1 at 3000 episodes`); `benchmark_version`: the
version of the benchmark's definition the runs were made under (`hcp_bench.definition`);
`normalised`: the mean between the pool's `random` row (0) and its `oracle` row (100), empty
where the board has no such pair (`hcp_bench.leaderboard.normalised`)."""
BOOTSTRAP_RESAMPLES = 2000
class DuplicateSeed(ValueError):
    """Two finished runs of one seed fall in one row (a copy of a run under `runs`, an old run
    kept beside its rerun): which to count is for the user to say, by moving one out."""


def claim_seed(claimed: dict[Any, Any], key: Any, directory: Any, seed: Any, of: str) -> None:
    """Records `directory` as the run of `key` (a row's, or a plot's line, with the seed); a
    DuplicateSeed naming both directories where another run has it already."""
    before = claimed.setdefault(key, directory)
    if before != directory:
        where = "move one of them out of the runs folder"
        raise DuplicateSeed(f"{before} and {directory} are both seed {seed} of {of}: {where}")


RUN_NEEDS = frozenset({"task", "split", "algorithm", "preset", "seed"})
"""What a row reads from a run's `run.json` without a default (a file without one is broken)."""


def finished_runs(runs: Path) -> Iterator[tuple[Path, dict[str, Any], dict[str, Any]]]:
    """(directory, run.json, evaluation.json) of every finished run under `runs`, in name order."""
    for evaluation_path in sorted(Path(runs).glob("**/evaluation.json")):
        directory = evaluation_path.parent
        if any(part.startswith(".") for part in directory.relative_to(runs).parts):
            continue  # a folder being written (a record being published), or hidden
        run_path = directory / "run.json"
        if not run_path.is_file():
            continue
        run = {**migrated_run_info(read_json(run_path, RUN_NEEDS)), "_directory": str(directory)}
        if (directory / RECORD_MANIFEST).is_file():  # a published record: the row names it
            manifest = read_json(directory / RECORD_MANIFEST, {"id"})
            run["_record"] = {"id": f"records/{manifest['id']}", "sha256": _sha256(directory / RECORD_MANIFEST)}
        evaluation = read_json(evaluation_path, {"results"})
        check_results(evaluation_path, evaluation["results"])
        yield directory, run, evaluation


RECORD_MANIFEST = "record.json"
"""What makes a run directory a published record (`hcp_bench.runner.records`)."""


def _sha256(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


RESULT_NEEDS = frozenset({"pool", "metric", "trials"})
TRIAL_NEEDS = frozenset({"robots", "score", "distance", "length"})


def check_results(path: Path, results: Any) -> None:
    """A BrokenFile naming `path` where its `results` are not the pools' results a final test
    writes (each with its trials, each trial with its robots and scores)."""

    def broken(problem: str) -> BrokenFile:
        return BrokenFile(f"{path} is not an evaluation hcp-bench wrote: {problem}")

    if not isinstance(results, list):
        raise broken("its results are not a list")
    for result in results:
        if not isinstance(result, dict) or not RESULT_NEEDS <= set(result):
            raise broken(f"a result lacks {sorted(RESULT_NEEDS)}")
        trials = result["trials"]
        if not isinstance(trials, list) or not trials:
            raise broken(f"{result['pool']} has no trials")
        for trial in trials:
            if not isinstance(trial, dict) or not TRIAL_NEEDS <= set(trial) or not trial["robots"]:
                raise broken(f"a trial of {result['pool']} lacks {sorted(TRIAL_NEEDS)} or its robots")


def config_sha256(config: dict[str, Any], added: dict[str, Any] | None = None) -> str:
    """SHA-256 of `config` as sorted JSON, leaving out each field added to its class since
    (`added`, the class's `FIELDS_ADDED`) where it holds the value that configs recorded before
    the field ran with: a run recorded before a field came and one recorded after it, at that
    value, are one row, and a field added later leaves every row's hash as it was."""
    added = _as_json(added or {})
    same = {name: value for name, value in config.items() if name not in added or value != added[name]}
    return hashlib.sha256(json.dumps(same, sort_keys=True).encode()).hexdigest()


def _as_json(values: dict[str, Any]) -> dict[str, Any]:
    """`values` as a run.json holds them (tuples as lists)."""
    return json.loads(json.dumps(values))


@functools.cache
def fields_added(algorithm: str) -> dict[str, Any]:
    """The `FIELDS_ADDED` of `algorithm`'s config class; none where it is not installed, or
    fails to load (its rows then hash their recorded config as it is)."""
    from hcp_bench.algorithms import get_algorithm

    try:
        return dict(getattr(get_algorithm(algorithm).Config, "FIELDS_ADDED", {}))
    except Exception:  # noqa: BLE001 - not installed here, or a plug-in that cannot load
        return {}


def hashed_before(runs: Path) -> dict[str, set[str]]:
    """Each config hash of the runs under `runs` -> the hashes their recorded configs had as
    boards before 2026-12-18 hashed them (the raw config), where those differ: a board built
    then holds these runs' rows under the old hash, which `build` replaces."""
    before = defaultdict(set)
    for _, run, _ in finished_runs(runs):
        config = run.get("config", {})
        now, raw = config_sha256(config, fields_added(run["algorithm"])), config_sha256(config)
        if now != raw:
            before[now].add(raw)
    return before


def interquartile_mean(scores: np.ndarray) -> float:
    from scipy.stats import trim_mean

    return float(trim_mean(scores, 0.25))


def iqm_interval(scores: list[float], seed: int = 0) -> tuple[float, float, float]:
    """The IQM of `scores` with a 95 % percentile bootstrap interval (the point itself for one score)."""
    values = np.asarray(scores, dtype=float)
    point = interquartile_mean(values)
    if len(values) < 2 or np.ptp(values) == 0:
        return point, point, point
    from scipy.stats import bootstrap

    result = bootstrap(
        (values,),
        interquartile_mean,
        n_resamples=BOOTSTRAP_RESAMPLES,
        confidence_level=0.95,
        method="percentile",
        rng=np.random.default_rng(seed),
    )
    return point, float(result.confidence_interval.low), float(result.confidence_interval.high)


def leaderboard_rows(
    runs: Path, leave_out: Callable[[dict[str, Any], dict[str, Any]], str | None] | None = None
) -> list[dict[str, Any]]:
    """One row per task and `KEY` (`normalised` among these rows); a DuplicateSeed where two runs
    of a seed would share one. A pool's result for which `leave_out(run, result)` gives a reason
    counts in no row."""
    from hcp_bench.leaderboard.normalised import with_normalised

    groups: dict[tuple, list[tuple[dict, dict, dict]]] = defaultdict(list)
    for _, run, evaluation in finished_runs(runs):
        for result in evaluation["results"]:
            if leave_out is not None and leave_out(run, result):
                continue
            fields = key_fields(run, result)
            groups[tuple(fields[column] for column in ("task", *KEY))].append((run, evaluation, result))
    rows = []
    for _, members in sorted(groups.items(), key=lambda item: _sort_key(item[0])):
        _check_seeds_once(members)
        rows.append(_row(members))
    return with_normalised(rows)


def key_fields(run: dict[str, Any], result: dict[str, Any]) -> dict[str, Any]:
    """The task and `KEY` columns of the row that `result` (one pool of `run`'s evaluation) counts in."""
    fields = run_key_fields(run)
    fields.update(pool=result["pool"], trials=len(result["trials"]), robots=len(result["trials"][0]["robots"]))
    return {column: fields[column] for column in ("task", *KEY)}


def run_key_fields(run: dict[str, Any]) -> dict[str, Any]:
    """The task and `KEY` columns that every pool of `run` shares (all but the pool and its
    protocol): what a plot's line stands for."""
    budget = run.get("budget") or {}
    return {
        "task": run["task"],
        "split": run["split"],
        "algorithm": run["algorithm"],
        "distribution_version": run.get("distribution_version"),
        "preset": run["preset"],
        "budget_episodes": budget.get("episodes"),
        "budget_steps": budget.get("steps"),
        "config_sha256": config_sha256(run.get("config", {}), fields_added(run["algorithm"])),
        "test_policy": (run.get("protocol") or {}).get("test_policy", KEY_DEFAULTS["test_policy"]),
        "split_sha256": run.get("split_sha256"),
        "bank_sha256": run.get("bank_sha256"),
        "benchmark_version": run.get("benchmark_version") or _benchmark_version(),
    }


def _benchmark_version() -> str:
    """Today's version: that of a run which records none (runs made before `run.json` recorded
    `benchmark_version`, on 2026-12-24, all under version 1.0)."""
    from hcp_bench.benchmark_version import BENCHMARK_VERSION

    return BENCHMARK_VERSION


def _check_seeds_once(members: list[tuple[dict, dict, dict]]) -> None:
    claimed: dict[Any, str] = {}
    for run, _, result in members:
        row = f"the row {run['algorithm']} on {run['split']} {result['pool']}"
        claim_seed(claimed, run["seed"], run["_directory"], run["seed"], row)


def _row(members: list[tuple[dict, dict, dict]]) -> dict[str, Any]:
    members = sorted(members, key=lambda member: member[0]["seed"])
    first, result = members[0][0], members[0][2]
    trial_scores = [t["score"] for _, _, result in members for t in result["trials"]]
    seed_scores = [float(np.mean([t["score"] for t in result["trials"]])) for _, _, result in members]
    iqm, low, high = iqm_interval(seed_scores)
    seeds = [run["seed"] for run, _, _ in members]
    commits = sorted({str(commit) for run, _, _ in members for commit in run_commits(run)})
    return {
        **key_fields(first, result),
        "distribution": first.get("distribution"),
        "trained_episodes": _mean_count(members, "episodes"),
        "trained_steps": _mean_count(members, "steps"),
        "seeds": len(seeds),
        "seed_list": " ".join(str(seed) for seed in seeds),
        "metric": members[0][2]["metric"],
        "mean": round(float(np.mean(trial_scores)), 6),
        "std": round(float(np.std(trial_scores)), 6),
        "iqm": round(iqm, 6),
        "iqm_low": round(low, 6),
        "iqm_high": round(high, 6),
        "final_distance": round(float(np.mean([t["distance"] for _, _, r in members for t in r["trials"]])), 6),
        "episode_length": round(float(np.mean([t["length"] for _, _, r in members for t in r["trials"]])), 2),
        "wall_seconds": round(float(np.mean([_training_seconds(run, e) for run, e, _ in members])), 1),
        "hardware": "; ".join(dict.fromkeys(machine for run, _, _ in members for machine in run_machines(run))),
        "git_commit": " ".join(commits),
        "date": max(str(e.get("finished_at", "")) for _, e, _ in members),
        "command": reproducing_command(first, seeds),
        "record": _record_cell(members, "id"),
        "record_sha256": _record_cell(members, "sha256"),
        "stage_restarts": "; ".join(
            f"seed {run['seed']} at {_counts(restart)} (empty replay)"
            for run, _, _ in members
            for restart in run.get("stage_restarts", ())
        ),
    }


def _record_cell(members: list[tuple[dict, dict, dict]], field: str) -> str:
    """The members' records' `field`, in seed order (`-` for one without); empty for none."""
    values = [run.get("_record", {}).get(field, "-") for run, _, _ in members]
    return "" if set(values) == {"-"} else " ".join(values)


def _counts(restart: dict[str, Any]) -> str:
    return ", ".join(f"{restart[unit]} {unit}" for unit in ("episodes", "steps") if restart.get(unit) is not None)


def run_machines(run: dict[str, Any]) -> list[str]:
    """The machines a run trained on: the one it started on and each it was resumed on (resumes
    record theirs from 2026-12-17 on)."""
    started = run.get("machine") or run.get("platform")
    resumed = [resume.get("machine") for resume in run.get("resumes", ())]
    return [str(machine) for machine in (started, *resumed) if machine]


def run_commits(run: dict[str, Any]) -> list[Any]:
    """The commits a run was made with: the one it started at and each it was resumed at."""
    return [run.get("git_commit"), *(resume.get("git_commit") for resume in run.get("resumes", ()))]


def _mean_count(members: list[tuple[dict, dict, dict]], unit: str) -> int | str:
    """The seeds' mean count of episodes or env steps trained (`evaluation.json`); empty where
    a run did not record it."""
    counts = [evaluation.get(unit) for _, evaluation, _ in members]
    return "" if None in counts else round(float(np.mean(counts)))


def _training_seconds(run: dict[str, Any], evaluation: dict[str, Any]) -> float:
    """The run's training wall time: from evaluation.json, else its progress.csv's last row."""
    from hcp_bench.runner.rundir import read_progress

    if "training_seconds" in evaluation:
        return float(evaluation["training_seconds"])
    rows = read_progress(Path(run.get("_directory", ".")))
    return float(rows[-1]["wall_seconds"]) if rows else 0.0


def reproducing_command(run: dict[str, Any], seeds: Iterable[int]) -> str:
    """The `hcp-bench run` line for each seed (N in the seeds listed), with the protocol's
    settings where they differ from the preset's and the config's `--set` changes."""
    from hcp_bench.runner.plan import PROTOCOLS

    budget = run.get("budget", {})
    parts = ["hcp-bench run", f"--algo {run['algorithm']}", f"--split {run['split']}", f"--task {run['task']}"]
    parts.append(f"--preset {run['preset']}")
    if budget.get("episodes") is not None:
        parts.append(f"--episodes {budget['episodes']}")
    if budget.get("steps") is not None:
        parts.append(f"--steps {budget['steps']}")
    protocol, default = run.get("protocol") or {}, PROTOCOLS.get(run["preset"])
    if default is not None and protocol:
        every = "every_steps" if budget.get("steps") is not None else "every_episodes"
        if protocol.get(every, getattr(default, every)) != getattr(default, every):
            parts.append(f"--eval-every {protocol[every]}")
        if protocol.get("val_robots", default.val_robots) != default.val_robots:
            parts.append(f"--val-robots {protocol['val_robots']}")
        if protocol.get("zero_shot_pools"):
            parts.append(f"--zero-shot {','.join(protocol['zero_shot_pools'])}")
        if protocol.get("test_policy", default.test_policy) != default.test_policy:
            parts.append(f"--test-policy {protocol['test_policy']}")
    overrides = list(run.get("overrides", ()))
    named = {assignment.partition("=")[0].strip() for assignment in overrides}
    overrides += [change for change in preset_changes_since(run) if change.partition("=")[0] not in named]
    parts += [f"--set {shlex.quote(assignment)}" for assignment in overrides]
    seed_list = sorted(seeds)
    parts.append("--seed N" if len(seed_list) > 1 else f"--seed {seed_list[0]}")
    command = " ".join(parts)
    return f"{command} (N in {' '.join(map(str, seed_list))})" if len(seed_list) > 1 else command


def preset_changes_since(run: dict[str, Any]) -> list[str]:
    """`FIELD=VALUE` for each field whose value in the run's recorded config differs from its
    preset's today (a preset changed since the run: `cpu` took lr 1e-3 on 2026-12-17), so
    that the command trains the config the row was made with, not today's preset. Empty
    where the algorithm is not installed, its config is not a dataclass or the run records
    none."""
    import dataclasses

    from hcp_bench.algorithms import get_algorithm
    from hcp_bench.algorithms.protocol import recorded_config

    if not isinstance(run.get("config"), dict):
        return []
    try:
        algorithm_class = get_algorithm(run["algorithm"])
        preset = algorithm_class.preset(run["preset"])
        recorded = recorded_config(algorithm_class, run["config"], "run.json")
    except (ValueError, LookupError):
        return []
    if not dataclasses.is_dataclass(preset):
        return []
    changes = []
    for field in dataclasses.fields(preset):
        then = getattr(recorded, field.name)
        if then != getattr(preset, field.name):
            changes.append(f"{field.name}={_command_value(then)}")
    return changes


def _command_value(value: Any) -> str:
    """A config value as `--set` reads it back (`hcp_bench.algorithms.config.parse_value`)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (tuple, list)):
        return ",".join(_command_value(part) for part in value)
    return repr(value) if isinstance(value, float) else str(value)


@contextmanager
def locked(directory: Path) -> Iterator[None]:
    """Holds an exclusive lock on `directory/.lock` (other builders wait)."""
    directory.mkdir(parents=True, exist_ok=True)
    with (directory / ".lock").open("w") as handle:
        fcntl.flock(handle, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


def write_rows(path: Path, rows: list[dict[str, Any]]) -> None:
    with atomic_path(path) as temporary:
        with temporary.open("w", newline="") as stream:
            writer = csv.DictWriter(stream, fieldnames=COLUMNS, extrasaction="ignore")  # a column since dropped
            writer.writeheader()
            writer.writerows(rows)


def build(
    runs: Path = Path("runs"),
    out: Path = Path("leaderboards"),
    report: Callable[[str], None] = print,
    *,
    check_floor: bool = True,
    allow_small: bool = False,
    allow_dirty: bool = False,
) -> dict[str, Path]:
    """Writes `out/<task>.csv` from the finished runs under `runs`; task -> path.

    A task's file keeps its rows of runs that are no longer under `runs` (committed reference
    rows, runs made elsewhere): rows are merged by their key. A rebuilt row replaces the
    board's when it holds all of that row's seeds; one with fewer (seed 5 rebuilt from a new
    folder, where the board has seeds 0-4 from another) leaves the board's row as it is, and
    `report` says so: build from a folder holding every seed to replace it. Every row's
    `normalised` score is computed again among the board's rows.

    Where `out` is the checkout's own `leaderboards/` (`is_repository_boards`), the results of
    a test smaller than the paper's (unless `allow_small`) and of a run made with uncommitted
    changes (unless `allow_dirty`) count in no row, and `report` says so in one line per run.

    With `check_floor`, `report` names each hopper pool without its `zero-action` floor (a
    sweep builds after every run and checks once, at its end).
    """
    from hcp_bench.leaderboard.normalised import with_normalised

    out = Path(out)
    left_out: dict[str, dict[str, list[str]]] = defaultdict(lambda: defaultdict(list))  # run -> reason -> pools

    def leave_out(run: dict[str, Any], result: dict[str, Any]) -> str | None:
        reason = repository_refusal(run, result, allow_small=allow_small, allow_dirty=allow_dirty)
        if reason:
            left_out[run["_directory"]][reason].append(result["pool"])
        return reason

    by_task: dict[str, list[dict[str, Any]]] = defaultdict(list)
    refusing = is_repository_boards(out) and not (allow_small and allow_dirty)
    rows = leaderboard_rows(Path(runs), leave_out if refusing else None)  # before the lock: a broken run
    for row in rows:  # leaves no folder behind
        by_task[row["task"]].append(row)
    for directory, reasons in left_out.items():
        report(
            f"{directory}: left out of {out} (the repository's boards): "
            + "; ".join(f"{_pools(pools)}, {reason}" for reason, pools in reasons.items())
        )
    renamed = hashed_before(Path(runs))
    with locked(out):
        written = {}
        for task, rows in by_task.items():
            path = out / f"{task}.csv"
            merged = {_key(row): row for row in read_rows(path)}
            for row in rows:
                for raw in renamed.get(row["config_sha256"], ()):  # the row as a board before 2026-12-18 keyed it
                    old = merged.get(_key({**row, "config_sha256": raw}))
                    if old is not None and set(_seeds(old)) <= set(_seeds(row)):
                        del merged[_key(old)]
                        report(
                            f"{path}: the row of {row['algorithm']} on {row['split']} {row['pool']} under config "
                            f"{raw[:8]} (as hashed before 2026-12-18) is now under {row['config_sha256'][:8]}"
                        )
                kept = merged.get(_key(row))
                if kept is not None and not set(_seeds(kept)) <= set(_seeds(row)):
                    report(
                        f"{path}: kept the row of seeds {kept['seed_list']} of {row['algorithm']} on "
                        f"{row['split']} {row['pool']}; the runs rebuild it from seeds {row['seed_list']} only"
                    )
                    continue
                merged[_key(row)] = row
            write_rows(path, with_normalised(sorted(merged.values(), key=lambda row: _sort_key(_key(row)))))
            written[task] = path
            for split, pool in _without_floor(merged.values()) if check_floor else ():
                report(
                    f"{path}: no {FLOOR} row on {split} {pool}, the do-nothing floor every hopper row is read "
                    f"against (hcp-bench sweep --algos {FLOOR} --splits {split} --preset cpu)"
                )
        return written


def _pools(pools: list[str]) -> str:
    return f"its {len(pools)} pools ({', '.join(pools)})" if len(pools) > 1 else f"its pool {pools[0]}"


REPOSITORY_BOARDS = Path(__file__).resolve().parents[2] / "leaderboards"
"""The boards of the checkout hcp-bench runs from (the root `hcp_bench.runner.rundir.git_commit`
finds, and its output folder `OUTPUT_FOLDERS` names): the published rows."""


def is_repository_boards(out: Path) -> bool:
    """Whether `out` is the checkout's own `leaderboards/` (by any path that resolves to it)."""
    return Path(out).resolve() == REPOSITORY_BOARDS.resolve()


def repository_refusal(
    run: dict[str, Any], result: dict[str, Any], *, allow_small: bool = False, allow_dirty: bool = False
) -> str | None:
    """Why the result of one pool of `run` may not enter the repository's boards (None if it
    may): a test smaller than the paper's (fewer trials or robots than its 10 x 100, unless
    `allow_small`), or a run made at a commit with local changes (`+dirty`, unless
    `allow_dirty`)."""
    trials, robots = len(result["trials"]), len(result["trials"][0]["robots"])
    reasons = []
    if not allow_small and is_small_test(trials, robots):
        paper = "{} x {}".format(*paper_test())
        reasons.append(
            f"a test of {trials} x {robots} (trials x robots), smaller than the paper's {paper} (--allow-small adds it)"
        )
    dirty = [str(commit) for commit in run_commits(run) if is_dirty(commit)]
    if not allow_dirty and dirty:
        reasons.append(f"made with uncommitted changes ({' '.join(dirty)}; --allow-dirty adds it)")
    return " and ".join(reasons) or None


def paper_test() -> tuple[int, int]:
    """The paper's test protocol: (trials, robots), 10 x 100."""
    from hcp_bench.runner.plan import PROTOCOLS

    paper = PROTOCOLS["paper"]
    return paper.test_trials, paper.test_robots


def is_small_test(trials: int | str, robots: int | str) -> bool:
    """Whether a test of `trials` x `robots` has fewer trials or robots than the paper's."""
    paper_trials, paper_robots = paper_test()
    return int(trials) < paper_trials or int(robots) < paper_robots


def is_dirty(commit: Any) -> bool:
    """Whether a recorded commit was a checkout with local changes (`rundir.git_commit`'s `+dirty`)."""
    return str(commit).endswith("+dirty")


FLOOR = "zero-action"
"""The row the hopper's are read against: a do-nothing policy earns about 1000 on many hoppers,
which joint friction holds up (`leaderboard build` says where a board lacks it)."""


FLOOR_KEY = ("split", "pool", "trials", "robots", "split_sha256", "bank_sha256")
"""What a floor row shares with the rows it is read against: the same robots under the same
protocol (a smoke run's 2 x 2 `zero-action` is no floor for a 10 x 100 row)."""


def _without_floor(rows: Iterable[dict[str, Any]]) -> list[tuple[str, str]]:
    """(split, pool) of the hopper rows with no `zero-action` row of the same robots and
    protocol beside them."""
    hopper = [row for row in rows if row["task"] == "hopper"]
    floors = {_floor_key(row) for row in hopper if row["algorithm"] == FLOOR}
    return sorted({(row["split"], row["pool"]) for row in hopper if _floor_key(row) not in floors})


def _floor_key(row: dict[str, Any]) -> tuple[str, ...]:
    return tuple(str(row.get(field, "")) for field in FLOOR_KEY)


def _key(row: dict[str, Any]) -> tuple:
    filled = {**KEY_DEFAULTS, **{field: value for field, value in row.items() if value not in (None, "")}}
    return tuple(str(filled.get(field, "")) for field in KEY)


def _seeds(row: dict[str, Any]) -> list[str]:
    return str(row["seed_list"]).split()


def read_rows(path: Path) -> list[dict[str, str]]:
    """The rows of the board at `path` (none if there is no file), a key column added since
    filled in (`KEY_DEFAULTS`); a BrokenFile for a file that is not a board (not text, or
    without the columns that name a row)."""
    if not Path(path).is_file():
        return []
    try:
        with Path(path).open(newline="") as stream:
            reader = csv.DictReader(stream)
            rows = list(reader)
    except (ValueError, csv.Error) as error:  # UnicodeDecodeError is a ValueError
        raise BrokenFile(f"{path} is not a leaderboard CSV ({type(error).__name__}: {error})") from error
    missing = [column for column in READ_NEEDS if column not in (reader.fieldnames or ())]
    if missing:
        raise BrokenFile(f"{path} is not a leaderboard CSV: it lacks the columns {missing}")
    for line, row in enumerate(rows, start=2):  # the header is line 1
        row.update({field: value for field, value in KEY_DEFAULTS.items() if not row.get(field)})
        for column in NUMBERS:
            try:
                float(row[column])
            except (TypeError, ValueError):
                raise BrokenFile(f"{path} line {line}: {column} {row[column]!r} is not a number") from None
    return rows


NUMBERS = ("mean", "std", "iqm", "iqm_low", "iqm_high")
"""The columns a board's reader computes with (`leaderboard export`)."""
READ_NEEDS = ("task", *(field for field in KEY if field not in KEY_DEFAULTS), "metric", *NUMBERS, "seeds")
READ_NEEDS += ("seed_list", "command")
"""The columns a board must have to be merged and exported. The others may be missing (a board
from before they were added: a rebuild fills them in)."""
