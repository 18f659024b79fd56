"""`hcp-bench run`: train a registered algorithm on a split's training pool, validate it as it
goes, test it with the paper's protocol at the end, and resume it when it was interrupted.

The run directory (`OUT/ALGO-SPLIT-seedN/`) holds:
- `run.json`: what was run (the algorithm, its distribution and version, preset and resolved
  config, the split and the hashes of its manifest and robot bank, task, seed, budget, the
  protocol's sizes, device, versions, git commit and command line);
- `progress.csv`: a row every `every` episodes (or steps): episodes, env steps, wall seconds,
  and the deterministic policy's validation score on the split's `val` pool (success rate,
  or mean return on the hopper) over `val_robots` robots; and, for each of the protocol's
  `zero_shot_pools` (asked for with `--zero-shot`), the score on as many of that test pool's
  robots, in a column `POOL_score`: a zero-shot curve to report, never to choose anything by;
- `checkpoint.pt`: the algorithm's state after the last row;
- `best.pt` and `best.json`, under the protocol's `test_policy` `best-val` only: the checkpoint
  of the best validation row so far (`best_row`) and that row;
- `evaluation.json`: the final test on every test pool of the split (`test_trials` trials of
  `test_robots` robots, `hcp_bench.runner.evaluation`), written when training has finished.

Every file is written atomically, by one process at a time (`holding_run`: a second one is
refused). `resume(directory)` continues from the checkpoint. Each row
is written before the checkpoint it describes, so a run killed between the two writes leaves
a row ahead of the checkpoint; resume drops it and writes it again, and no row is lost. Resume
tells how far the checkpoint is from the algorithm's own `episodes`/`steps` counters; for a
plug-in without them, `checkpoint-count.json` records the count of each checkpoint with its
SHA-256 (a checkpoint newer than that record is the last row's).
"""

from __future__ import annotations

import contextlib
import csv
import dataclasses
import datetime
import json
import math
import os
import platform
import shutil
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from hcp_bench.algorithms import Algorithm, Budget, Progress, UnsupportedEnv, construct, get_algorithm
from hcp_bench.algorithms.config import with_overrides
from hcp_bench.algorithms.protocol import EnvFactory, recorded_config
from hcp_bench.envs.tasks import UNCHECKED, get_task
from hcp_bench.files import BrokenFile, atomic_path, read_json, remove_stale_temporaries
from hcp_bench.robots.splits import load_split, split_sha256
from hcp_bench.runner.invocation import recorded_command

PRESETS = ("smoke", "cpu", "paper")
PRESET_BUDGETS: dict[str, dict[str, Budget]] = {
    "smoke": {"manipulator": Budget(episodes=10), "hopper": Budget(episodes=10)},
    "cpu": {"manipulator": Budget(episodes=4_000), "hopper": Budget(steps=1_000_000)},
    "paper": {},
}
"""What `run` trains for when neither --episodes nor --steps is given, by preset and robot
family. `smoke`: a minute. `cpu`: hours on one core of the 2-core machine, about 3 on the
reacher, one on the hopper, more on the peg, whose final test alone is 3-4 h for a policy
that never succeeds (README; docs/algorithms.md: `hcp-e` on reacher-E reached 96 % validation
success at 3,000 episodes, about 2.5 s an episode, with an earlier `cpu` and the tool's
position in its input, and 2-16 % to 6,000 episodes with today's at the authors' input; PPO
reached a return of 1,500 on the nominal hopper within 150 k steps, and 1 M steps is issue
11's budget). `paper`: none; the
paper gives no training length and the authors' code trains until it is stopped (its
`--num_iters` defaults to 500,000 episodes, or PPO rollouts), so a
`paper` run names its budget."""

REFERENCE_BUDGET = Budget(episodes=10)
"""The budget an algorithm that does not learn (`oracle`, `zero-action`, `random`) records: it
trains nothing (its leaderboard rows say `trained_episodes` 0). It is the default every run had
before presets had budgets, so that reference rows keep one leaderboard key across commits."""


class CannotRun(ValueError):
    """The algorithm cannot be built on the task's env (raised before anything is written)."""


class RunExists(FileExistsError):
    """The run directory holds a run already: one to resume, or a finished one (raised before
    anything is written). Any other FileExistsError from a run is a bug and keeps its traceback."""


class RunBusy(FileExistsError):
    """Another process is training or testing the run in this directory (a `--resume` beside
    a sweep's worker, two sweeps on one `--out`): raised before anything is written."""


RUN_LOCK = ".run.lock"
"""The file a process holds an exclusive `flock` on while it writes the run in its directory
(released when the process ends, however it ends: the processes it forks, PPO's actors and
DDPG+HER's explorer, close their copy, so one that outlives it holds nothing)."""

_HELD_LOCKS: set = set()
"""The lock files this process holds open (`holding_run`), closed in a forked child."""


def _close_held_locks_in_child() -> None:
    for handle in list(_HELD_LOCKS):
        handle.close()  # the child's copy only: the parent keeps its lock
    _HELD_LOCKS.clear()


os.register_at_fork(after_in_child=_close_held_locks_in_child)


@contextlib.contextmanager
def holding_run(directory: Path):
    """Holds the run directory's lock; a RunBusy where another process holds it. Where the file
    system has no `flock` (some network mounts), the run goes on unguarded."""
    import fcntl

    directory.mkdir(parents=True, exist_ok=True)
    with (directory / RUN_LOCK).open("a") as handle:
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise RunBusy(f"{directory} is being run by another process now: wait for it, or stop it") from None
        except OSError:  # no locks on this file system: nothing to guard with
            pass
        _HELD_LOCKS.add(handle)
        try:
            yield
        finally:
            _HELD_LOCKS.discard(handle)


TEST_POLICIES = ("last", "best-val")
"""`Protocol.test_policy`'s choices."""

DEFAULT_TEST_POLICY = TEST_POLICIES[0]
"""The policy a run tests unless told otherwise, and the one a run recorded before
`test_policy` existed tested: the last."""


@dataclass(frozen=True, kw_only=True)
class Protocol:
    """How often and on how many robots a run is validated, and how it is tested at the end."""

    every_episodes: int
    every_steps: int
    val_robots: int
    test_trials: int
    test_robots: int
    zero_shot_pools: tuple[str, ...] = ()
    """Test pools scored beside `val` at every row (on `val_robots` robots each): the paper's
    zero-shot curves. Held out still: a curve to report, not a signal to tune or stop on."""
    test_policy: str = DEFAULT_TEST_POLICY
    """Which policy the final test tests (`TEST_POLICIES`): `last`, the one at the end of the
    budget, or `best-val`, the checkpoint of the best validation row (`best_row`), as the
    authors test their `model_best.pth`. Chosen on `val` (the training types' unseen robots),
    never on a test pool."""

    def __post_init__(self) -> None:
        object.__setattr__(self, "zero_shot_pools", tuple(self.zero_shot_pools))  # a list from run.json
        if self.test_policy not in TEST_POLICIES:
            raise ValueError(f"test policy {self.test_policy!r}: expected one of {list(TEST_POLICIES)}")

    def with_changes(self, **changes: Any) -> Protocol:
        """This protocol with the fields given (not None) replaced."""
        return dataclasses.replace(self, **{k: v for k, v in changes.items() if v is not None})

    def progress_fields(self) -> tuple[str, ...]:
        """The columns of `progress.csv` under this protocol."""
        return PROGRESS_FIELDS + tuple(zero_shot_column(pool) for pool in self.zero_shot_pools)


HELD_OUT = "held-out"
"""Names the split's first test pool, its held-out type's (`test:E` in reacher-E), in
`--zero-shot`: one word for every split of a sweep."""


def test_pools_named(split: str, names: Sequence[str]) -> tuple[str, ...]:
    """`names` with `held-out` replaced by the split's held-out test pool, and each as the split
    spells it (`test:e` is `test:E`); a ValueError for a name that is not one of the split's
    test pools (`--zero-shot`, `finetune --pool`)."""
    from hcp_bench.runner.evaluation import pools_to_test

    tests, named = list(pools_to_test(split)), load_split(split).pool_named
    return tuple(
        dict.fromkeys(tests[0] if name == HELD_OUT else named(name, among=tests, kind="test pool") for name in names)
    )


def zero_shot_column(pool: str) -> str:
    """The `progress.csv` column of a zero-shot pool's score (`test:E` -> `test:E_score`)."""
    return f"{pool}_score"


PROTOCOLS = {
    "smoke": Protocol(every_episodes=5, every_steps=2_048, val_robots=2, test_trials=1, test_robots=2),
    "cpu": Protocol(every_episodes=500, every_steps=98_304, val_robots=50, test_trials=10, test_robots=100),
    "paper": Protocol(every_episodes=500, every_steps=98_304, val_robots=50, test_trials=10, test_robots=100),
}
"""Per preset; `cpu` and `paper` test with the paper's 10 trials of 100 robots. Validating 50
robots every 500 episodes costs a manipulator run at most 10 % more env steps; on the hopper
(validation episodes of up to 1000 steps every 98,304 steps) up to half as many again."""
PLAIN_PROGRESS_SECONDS = 60.0
"""Without a progress bar (`--quiet`, or stdout not a terminal), a plain line this often."""
VALIDATION_HOPPER_STEPS = 1000
"""A validation episode on the hopper is as long as a training one; the final test's are 2048."""
VALIDATION_SEED = 1_000_000
"""First reset seed of a validation (the final test starts at 0)."""
PROGRESS_FIELDS = ("episodes", "steps", "wall_seconds", "val_score", "val_metric", "val_distance")
"""`val_distance`: the validation's mean final distance to the goal (m), or distance travelled
on the hopper; blank in rows that versions before it wrote."""


@dataclass(frozen=True, kw_only=True)
class RunRequest:
    """One `hcp-bench run`: which algorithm, on which split, for how long, where."""

    algorithm: str
    split: str
    preset: str = "smoke"
    budget: Budget | None = None
    """None: `default_budget` (the preset's budget for the task, `PRESET_BUDGETS`)."""
    seed: int = 0
    out: Path = Path("runs")
    task: str | None = None
    """The split's task; needed only for splits with several (`dynamics-only`, `novel`)."""
    device: str = "auto"
    protocol: Protocol | None = None
    """None: the preset's (`PROTOCOLS`)."""
    overrides: tuple[str, ...] = ()
    """`FIELD=VALUE` changes to the preset's config (`--set`), applied in order."""
    test_workers: int = 1
    """Processes testing the final test's pools side by side (`pool_workers`): how the run is
    tested, not what it is (the results are the same), so not part of its identity (only the
    command lines in `run.json` show it)."""

    @property
    def directory(self) -> Path:
        """`OUT/ALGO-SPLIT-seedN`, or `OUT/ALGO-SPLIT-TASK-seedN` on a split with several tasks
        (`dynamics-only`, `novel`), whose tasks would otherwise share one directory."""
        name = f"{self.algorithm}-{self.split}"
        if self.task is not None and len(load_split(self.split).tasks) > 1:
            name += f"-{self.task}"
        return Path(self.out) / f"{name}-seed{self.seed}"

    @property
    def sizes(self) -> Protocol:
        return self.protocol or PROTOCOLS[self.preset]


def split_task(split: str, task: str | None) -> str:
    """The task to train on: the split's only task, or `task`, which must be one of its tasks."""
    tasks = load_split(split).tasks
    if task is None:
        if len(tasks) > 1:
            raise ValueError(f"split {split!r} has tasks {list(tasks)}: choose one with --task")
        return tasks[0]
    if task not in tasks:
        raise ValueError(f"split {split!r} has tasks {list(tasks)}, not {task!r}")
    return task


def training_env_factory(algorithm: type[Algorithm], split: str, task: str, pool: str = "train") -> EnvFactory:
    """Makes worker `index`'s env: the task on `pool` of `split`, with the hardware the algorithm needs."""

    def make(index: int):
        env = get_task(task).make(split=split, pool=pool, **UNCHECKED)
        if algorithm.hardware is not None:
            from hcp_bench.wrappers import HardwareObservation

            env = HardwareObservation(env, algorithm.hardware)
        return env

    return make


def resolve_device(device: str) -> str:
    """`auto`: CUDA where torch sees a GPU, else the CPU. Nothing requires a GPU: a ValueError
    for a device that is not `auto`, `cpu`, `cuda` or `cuda:N`, or a CUDA device torch does not see."""
    import torch

    kind, colon, index = device.partition(":")
    if kind not in ("auto", "cpu", "cuda") or (colon and (kind != "cuda" or not index.isdigit())):
        raise ValueError(f"--device {device!r}: expected auto, cpu, cuda or cuda:N")
    if kind == "auto":
        return "cuda" if torch.cuda.is_available() else "cpu"
    if kind == "cuda" and not torch.cuda.is_available():
        raise ValueError(f"--device {device}: torch sees no CUDA device here; use --device auto or cpu")
    if kind == "cuda" and colon and int(index) >= torch.cuda.device_count():
        raise ValueError(f"--device {device}: torch sees {torch.cuda.device_count()} CUDA devices")
    return device


@dataclass(frozen=True)
class RunPlan:
    """A request with its names resolved: the algorithm's class, its preset's config, the task."""

    request: RunRequest
    algorithm_class: type[Algorithm]
    config: Any
    task: str


def plan_run(request: RunRequest) -> RunPlan:
    """Resolves `request`'s algorithm, preset and task; a ValueError names whichever is wrong."""
    algorithm_class = get_algorithm(request.algorithm)
    config = with_overrides(algorithm_class.preset(request.preset), request.overrides)
    resolved = test_pools_named(request.split, request.sizes.zero_shot_pools)
    if resolved != request.sizes.zero_shot_pools:  # `held-out` named
        request = dataclasses.replace(request, protocol=request.sizes.with_changes(zero_shot_pools=resolved))
    if not algorithm_class.learns and request.sizes.test_policy != DEFAULT_TEST_POLICY:  # one policy: one row
        request = dataclasses.replace(request, protocol=request.sizes.with_changes(test_policy=DEFAULT_TEST_POLICY))
    task = split_task(request.split, request.task)
    check_family(algorithm_class, task)
    check_trial_sizes(request.split, request.sizes)
    resolve_device(request.device)  # a device this machine lacks, before anything is written
    if request.seed < 0:
        raise ValueError(f"--seed {request.seed}: expected a seed of 0 or more")
    if request.test_workers < 1:
        raise ValueError(f"--test-workers {request.test_workers}: expected 1 or more processes")
    if request.budget is None:
        request = dataclasses.replace(request, budget=default_budget(algorithm_class, request.preset, task))
    unit, count = (
        ("steps", request.budget.steps) if request.budget.steps is not None else ("episodes", request.budget.episodes)
    )
    if algorithm_class.learns and count == 0:  # it would be tested, and ranked, untrained
        raise ValueError(f"--{unit} 0: {request.algorithm} learns; give it a budget of 1 or more")
    return RunPlan(request, algorithm_class, config, task)


def default_budget(algorithm_class: type[Algorithm], preset: str, task: str) -> Budget:
    """What a run trains for without --episodes or --steps: the preset's budget on the task, or
    REFERENCE_BUDGET for an algorithm that does not learn."""
    return preset_budget(preset, task) if algorithm_class.learns else REFERENCE_BUDGET


def check_trial_sizes(split: str, sizes: Protocol) -> None:
    """A ValueError where a validation or test trial would hold more robots than its pool (a
    robot twice in one score), before anything is trained."""
    from hcp_bench.runner.evaluation import pools_to_test, trial_robots

    for pool in ("val", *sizes.zero_shot_pools):
        trial_robots(split, pool, 1, sizes.val_robots)
    for pool in pools_to_test(split):
        trial_robots(split, pool, 1, sizes.test_robots)


def check_family(algorithm_class: type[Algorithm], task: str) -> None:
    """A ValueError if the algorithm cannot act on the task's robots (`Algorithm.families`)."""
    family = get_task(task).family
    if family not in algorithm_class.families:
        raise ValueError(
            f"{algorithm_class.name} acts on {' and '.join(algorithm_class.families)} tasks; {task} is a {family} task"
        )


def preset_budget(preset: str, task: str) -> Budget:
    """The preset's training budget on `task` (`PRESET_BUDGETS`); a ValueError for `paper`."""
    if preset not in PRESET_BUDGETS:
        raise ValueError(f"preset: expected one of {list(PRESETS)}, got {preset!r}")
    budget = PRESET_BUDGETS[preset].get(get_task(task).family)
    if budget is None:
        raise ValueError(
            f"preset {preset!r} has no training budget (the paper gives none, and the authors' code trains "
            "until stopped): give --episodes or --steps"
        )
    return budget


def run_training(run: RunRequest | RunPlan, report: Callable[[str], None] = print, bar: bool = False) -> Path:
    """Trains, validates and tests as the request (or its plan) says; the run directory.

    `report` gets a line per validation and per tested pool; `bar` adds a progress bar (tqdm)
    of episodes or steps with the recent success or return and the time left."""
    plan = run if isinstance(run, RunPlan) else plan_run(run)
    request = plan.request
    directory = request.directory
    if (directory / "run.json").exists():
        raise RunExists(
            f"{directory} already holds a run; resume it with --resume {directory}, or choose another --out or --seed"
        )
    factory = training_env_factory(plan.algorithm_class, request.split, plan.task)
    device = resolve_device(request.device)
    try:
        algorithm = construct(plan.algorithm_class, plan.config, factory, seed=request.seed, device=device)
    except UnsupportedEnv as error:  # the algorithm refuses the task's env (DDPG+HER on the hopper)
        raise CannotRun(f"{request.algorithm} cannot train on {plan.task}: {error}") from error
    with holding_run(directory):
        if (directory / "run.json").exists():  # another process began it meanwhile
            raise RunBusy(f"{directory} was begun by another process meanwhile; resume it with --resume {directory}")
        _remove_stale_writes(directory)  # a kill while run.json was first written left them
        write_json(directory / "run.json", _provenance(request, plan.algorithm_class, plan.config, plan.task, device))
        return _continue(algorithm, plan, directory, [], report, bar)


def resume(
    directory: str | Path, report: Callable[[str], None] = print, bar: bool = False, test_workers: int = 1
) -> Path:
    """Continues the run in `directory` from its last checkpoint to its budget, then tests it
    (its pools in `test_workers` processes).

    A run killed before its first checkpoint starts again from the beginning."""
    return continue_run(reopen(directory, test_workers=test_workers), report, bar)


@dataclass(frozen=True)
class Reopened:
    """A run directory read back and its algorithm loaded, ready to continue (`continue_run`)."""

    algorithm: Algorithm
    plan: RunPlan
    directory: Path
    rows: list[dict]
    """`progress.csv`'s rows up to the checkpoint."""
    files: tuple | None = None
    """The run's files as they were read (`_files_now`): another process that wrote them since
    makes `continue_run` refuse to go on from what it read."""


def reopen(directory: str | Path, device: str | None = None, test_workers: int = 1) -> Reopened:
    """Reads the run in `directory` and loads its checkpoint, writing nothing: a ValueError or
    FileNotFoundError for a missing or broken run directory, a RunExists for a finished
    run (the command line reports these as the user's; what `continue_run` raises is not)."""
    directory = Path(directory)
    files = _files_now(directory)
    info = info_of(directory)
    check_same_robots(info, directory)
    request = dataclasses.replace(_request_of(info, directory), test_workers=test_workers)
    if device is not None:  # where it runs now, not what it is: a CUDA run may go on on a CPU
        request = dataclasses.replace(request, device=device)
    if (directory / "evaluation.json").exists():  # before the plan: a finished run need not fit today's presets
        raise RunExists(f"{directory} has finished (its evaluation.json is written); nothing to resume")
    plan = plan_run(request)
    for kept in sorted((directory / TESTED).glob("*.json")):  # a broken one would stop the final test
        read_tested(kept)
    if (directory / "checkpoint.pt").exists() or not plan.algorithm_class.learns:
        algorithm, _ = load_run(directory, device=plan.request.device)
    else:
        factory = training_env_factory(plan.algorithm_class, plan.request.split, plan.task)
        device = resolve_device(plan.request.device)
        config = _run_config(plan.algorithm_class, info, directory)  # as it was made, not as today's preset
        config = plan.config if config is None else config
        algorithm = construct(plan.algorithm_class, config, factory, seed=plan.request.seed, device=device)
    counts = counts_of(algorithm) or recorded_count(directory)
    fields = plan.request.sizes.progress_fields()
    rows = [row for row in read_progress(directory, fields) if all(int(row[k]) <= v for k, v in counts.items())]
    if plan.algorithm_class.learns and not (directory / "checkpoint.pt").exists():
        rows = []  # killed before its first checkpoint: it starts again, and so does its curve
    if plan.request.sizes.test_policy == "best-val":
        check_best(directory, rows)
    return Reopened(algorithm, plan, directory, rows, files)


def _files_now(directory: Path) -> tuple:
    """(name, modification time, size) of the files a resume goes on from."""
    names = ("run.json", "progress.csv", "checkpoint.pt", CHECKPOINT_COUNT, BEST_RECORD)
    stats = [(name, (directory / name).stat()) for name in names if (directory / name).exists()]
    return tuple((name, stat.st_mtime_ns, stat.st_size) for name, stat in stats)


CHECKPOINT_COUNT = "checkpoint-count.json"
"""The count of `checkpoint.pt` (and its SHA-256), for an algorithm that does not keep its own."""


def save_checkpoint(algorithm: Algorithm, directory: Path, unit: str, done: int) -> None:
    """Saves `checkpoint.pt`, after the row of `done` (a kill between leaves a row resume
    drops); for an algorithm without its own count, records `done` beside it."""
    path = directory / "checkpoint.pt"
    algorithm.save(path)
    if algorithm.learns and counted(algorithm, unit) is None:
        write_json(directory / CHECKPOINT_COUNT, {unit: done, "checkpoint_sha256": file_sha256(path)})


def recorded_count(directory: Path) -> dict[str, int]:
    """The count `save_checkpoint` recorded for the checkpoint in `directory`; empty where there
    is none, or where the checkpoint is newer than the record (a kill between the two writes:
    the checkpoint then holds the last row's count)."""
    path = directory / CHECKPOINT_COUNT
    if not path.is_file() or not (directory / "checkpoint.pt").is_file():
        return {}
    record = read_json(path)
    if not isinstance(record, dict):
        raise BrokenFile(f"{path} is not a count hcp-bench wrote (not a JSON object)")
    if record.get("checkpoint_sha256") != file_sha256(directory / "checkpoint.pt"):
        return {}
    try:
        return {unit: int(record[unit]) for unit in ("episodes", "steps") if unit in record}
    except (TypeError, ValueError) as error:
        raise BrokenFile(f"{path} is not a count hcp-bench wrote ({error})") from None


def file_sha256(path: Path) -> str:
    import hashlib

    digest = hashlib.sha256()
    with path.open("rb") as stream:
        for block in iter(lambda: stream.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


BEST_CHECKPOINT = "best.pt"
"""Under `test_policy` `best-val`: the checkpoint of the best validation row so far."""
BEST_RECORD = "best.json"
"""The row whose checkpoint `BEST_CHECKPOINT` is (`row`, counted from 1, and its fields), and
the checkpoint's `checkpoint_sha256`."""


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
    source, target = directory / "checkpoint.pt", directory / BEST_CHECKPOINT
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


def tested_checkpoint(directory: str | Path, info: dict[str, Any] | None = None) -> Path:
    """The checkpoint the run's final test tests: `best.pt` under `test_policy` `best-val`
    (a FileNotFoundError before its first row), else `checkpoint.pt`. `info`: its `run.json`
    where the caller has read it already."""
    directory = Path(directory)
    protocol = (info_of(directory) if info is None else info).get("protocol") or {}
    if protocol.get("test_policy", DEFAULT_TEST_POLICY) != "best-val":
        return directory / "checkpoint.pt"
    if not (directory / BEST_CHECKPOINT).is_file():
        raise FileNotFoundError(f"{directory} tests its best validation's policy, and has no {BEST_CHECKPOINT} yet")
    return directory / BEST_CHECKPOINT


def _remove_stale_writes(directory: Path) -> None:
    """Removes the temporaries a kill mid-write left in a run directory and its `tested/`
    (only while this process holds the run: no other writes there)."""
    for folder in (directory, directory / TESTED):
        remove_stale_temporaries(folder)


def continue_run(run: Reopened, report: Callable[[str], None] = print, bar: bool = False) -> Path:
    """Trains a reopened run on to its budget and tests it; its directory."""
    counts = counts_of(run.algorithm)
    with holding_run(run.directory):
        changed = run.files is not None and _files_now(run.directory) != run.files
        if changed or (run.directory / "evaluation.json").exists():
            raise RunBusy(f"{run.directory} was written by another process since it was read: resume it again")
        _remove_stale_writes(run.directory)
        # the curve agrees with the checkpoint from here on
        write_progress(run.directory, run.rows, run.plan.request.sizes.progress_fields())
        if run.plan.request.sizes.test_policy == "best-val" and run.rows:
            keep_best(run.algorithm, run.directory, run.rows)  # a kill may have come before it
        record_resume(run.directory, counts, run.plan.request.device)
        report(f"resuming {run.directory} {_resumed_at(run.algorithm, counts)}")
        return _continue(run.algorithm, run.plan, run.directory, run.rows, report, bar)


def _resumed_at(algorithm: Algorithm, counts: dict[str, int]) -> str:
    """Where a resumed run goes on from, in words: its counts, or its final test for a
    reference row, which trains nothing."""
    if not algorithm.learns:
        return "at its final test (it trains nothing)"
    if not counts:
        return "at its last checkpoint (the algorithm keeps no count of episodes or steps)"
    return f"at {_counts_text(counts)}"


def _counts_text(counts: dict[str, int]) -> str:
    """`{"episodes": 500, "steps": 100000}` as `episode 500, step 100000`."""
    return ", ".join(f"{unit[:-1]} {value}" for unit, value in counts.items()) or "a policy without counts"


def record_resume(directory: Path, counts: dict[str, int], device: str = "auto") -> None:
    """Appends this resume (the counts it goes on from, the requested and resolved device, the
    machine, the commit and command that go on, the time) to `run.json`'s `resumes`: a run
    resumed across commits or machines names every one of them."""
    info = info_of(directory)
    resolved = resolve_device(device)
    resume = {
        **counts,
        "requested_device": device,
        "device": resolved,
        "machine": _machine(resolved),
        "git_commit": git_commit(),
        "command": recorded_command(),
        "at": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
    }
    write_json(directory / "run.json", {**info, "resumes": [*info.get("resumes", ()), resume]})


def _continue(algorithm: Algorithm, plan: RunPlan, directory: Path, rows: list[dict], report, bar: bool) -> Path:
    from tqdm import tqdm

    from hcp_bench.runner.evaluation import evaluate_pool, pools_to_test

    request, sizes = plan.request, plan.request.sizes
    by_steps = request.budget.steps is not None
    target = request.budget.steps if by_steps else request.budget.episodes
    every = sizes.every_steps if by_steps else sizes.every_episodes
    elapsed = float(rows[-1]["wall_seconds"]) if rows else 0.0
    started = time.perf_counter() - elapsed

    unit = "steps" if by_steps else "episodes"
    done = counted(algorithm, unit)
    done = done if done is not None else (int(rows[-1][unit]) if rows else 0)
    progress_bar = tqdm(total=target, initial=done, unit=unit[:-1], disable=not bar, dynamic_ncols=True)
    if bar:
        report = progress_bar.write  # lines above the bar
    recent: list[float] = []
    line_due = _every(PLAIN_PROGRESS_SECONDS)
    reported: dict[str, int] = {}  # the last progress's counts

    def trained(of: str) -> int | None:
        """Episodes or steps trained so far: the algorithm's own count, else the budget's (`done`)
        or its last progress's; None where a plug-in keeps neither (not 0: it did train)."""
        own = counted(algorithm, of)
        if own is not None:
            return own
        if of == unit:
            return done
        if not algorithm.learns:
            return 0
        if of in reported:
            return reported[of]
        last = rows[-1].get(of) if rows else None
        return int(last) if last not in (None, "") else None

    def on_progress(update: Progress) -> None:
        reported.update(episodes=int(update.episodes), steps=int(update.steps))
        count = update.steps if by_steps else update.episodes
        progress_bar.update(count - progress_bar.n)
        score = update.metrics.get("success", update.metrics.get("return"))
        name = "success" if "success" in update.metrics else "return"
        if score is not None and np.isfinite(score):
            recent[:] = [*recent[-99:], float(score)]
            progress_bar.set_postfix({f"recent {name}": f"{np.mean(recent):.3g}"}, refresh=False)
        if not bar and line_due():  # plain lines between validations
            wall = time.perf_counter() - started
            left = wall / max(count, 1) * max(target - count, 0)  # PPO's rollouts may pass an episode budget
            scored = f"  recent {name} {np.mean(recent):.3g}" if recent else ""
            report(f"{unit} {count}/{target}{scored}  {wall / 60:.1f} min, about {left / 60:.1f} min left")

    checkpointed = (directory / "checkpoint.pt").exists()  # at `done`, where the run resumes
    best_kept = sizes.test_policy == "best-val"
    while algorithm.learns and done < target:
        done = train_chunk(algorithm, unit, min(every, target - done), done, on_progress)
        validation, *zero_shot = [
            evaluate_pool(
                algorithm,
                request.split,
                pool,
                plan.task,
                trials=1,
                robots=sizes.val_robots,
                seed=VALIDATION_SEED,
                hopper_steps=VALIDATION_HOPPER_STEPS,
            )
            for pool in ("val", *sizes.zero_shot_pools)
        ]
        wall = time.perf_counter() - started
        rows.append(
            {
                "episodes": _blank_if_none(trained("episodes")),
                "steps": _blank_if_none(trained("steps")),
                "wall_seconds": f"{wall:.1f}",
                "val_score": f"{validation.mean:.6g}",
                "val_metric": validation.metric,
                "val_distance": f"{validation.distance:.6g}",
                **{zero_shot_column(r.pool): f"{r.mean:.6g}" for r in zero_shot},
            }
        )
        write_progress(directory, rows, sizes.progress_fields())
        save_checkpoint(algorithm, directory, unit, done)
        if best_kept:
            keep_best(algorithm, directory, rows)
        checkpointed = True
        left = wall / max(done, 1) * max(target - done, 0)
        zero_shot_text = "".join(f"  {r.pool} {_score(r)}" for r in zero_shot)
        best = f" (best so far: {BEST_CHECKPOINT})" if best_kept and best_row(rows) == len(rows) - 1 else ""
        report(
            f"{unit} {done}/{target}  val {validation.metric} {_score(validation)}{best}{zero_shot_text}  "
            f"{wall / 60:.1f} min, about {left / 60:.1f} min left"
        )
    progress_bar.close()
    if not checkpointed:  # a reference row, which trains nothing
        save_checkpoint(algorithm, directory, unit, done)
    policy = algorithm  # the one the final test tests
    if sizes.test_policy == "best-val" and algorithm.learns:
        check_best(directory, rows, last_may_lag=False)  # best.pt is the best row's checkpoint
        if hasattr(algorithm, "close"):  # PPO's actor processes: the trained policy acts no more
            algorithm.close()
        policy = load_best(plan, directory)
        report(f"testing the best validation's policy ({BEST_CHECKPOINT}: {_counts_text(counts_of(policy))})")
    pools = pools_to_test(request.split)
    stored = {pool: stored_result(policy, request, plan.task, pool, directory) for pool in pools}
    to_run = [pool for pool in pools if stored[pool] is None]  # for the time left
    in_workers = set()
    if request.test_workers > 1 and len(to_run) > 1:
        from hcp_bench.runner.pool_workers import final_test_in_workers

        final_test_in_workers(directory, request, plan.task, to_run, request.test_workers, report)
        stored = {pool: stored[pool] or stored_result(policy, request, plan.task, pool, directory) for pool in pools}
        in_workers = {pool for pool in to_run if stored[pool] is not None}
        for pool in (pool for pool in to_run if pool not in in_workers):
            report(f"{pool}: no result of its worker names the policy tested here; testing it here")
    tests = [  # a pool with no result yet is looked up again: a sweep's other run may have tested it since
        tested(
            policy,
            request,
            plan.task,
            pool,
            stored[pool] or stored_result(policy, request, plan.task, pool, directory),
            (lambda line: None) if pool in in_workers else report,  # its worker's line said it
            directory,
            bar,
            _after(pool, to_run),
        )
        for pool in pools
    ]
    results = [result for result, _ in tests]
    training_seconds = float(rows[-1]["wall_seconds"]) if rows else 0.0
    write_json(
        directory / "evaluation.json",
        {
            "algorithm": request.algorithm,
            "episodes": trained("episodes"),
            "steps": trained("steps"),
            "training_seconds": training_seconds,
            "test_policy": sizes.test_policy,
            "tested_counts": counts_of(policy),
            "finished_at": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
            "results": [r.to_dict() for r in results],
            "reused_pools": [result.pool for result, reused in tests if reused],
        },
    )
    for result in results:
        report(result.summary())
    report(f"finished {directory} in {(time.perf_counter() - started) / 60:.1f} min")
    return directory


REUSED_RESULTS = ".reused-results"
"""The folder, beside the run directories, of the test results that other splits may reuse."""
STALE_SHARED_SECONDS = 3600.0
"""A temporary this old in `REUSED_RESULTS` is a killed write's (a live one, of a small JSON
file, takes milliseconds): removed before each write there."""

TESTED = "tested"
"""The folder, in a run directory, of its final test's finished pools (kept across a resume)."""
TESTED_KEYS = frozenset({"policy", "reused", "result"})
"""What each file of `TESTED` holds."""


def tested(
    algorithm: Algorithm,
    request: RunRequest,
    task: str,
    pool: str,
    stored=None,
    report=print,
    directory=None,
    bar: bool = False,
    pools_after: int = 0,
):
    """The final test of `pool` under the request's protocol, and whether it was reused;
    `stored` is its `stored_result`, where there is one.

    Its progress is a bar (`bar`), or else a line a minute with the time left for this pool
    and the `pools_after` it, reckoned at this pool's pace.

    Each finished pool is kept in `DIR/tested/` with the counts of the policy it tested, so a
    run killed during its final test (nine pools of a reacher split take hours) resumes with
    the pools still to test, not all of them.

    For a `repeatable` algorithm that learns nothing (oracle, zero-action, random) the result
    depends only on the robots, reset seeds, task and code, not on the split: it is stored in
    `OUT/.reused-results/` under a key of all of them and reused by any split that tests the
    same robots (reacher-E's and reacher-H's `test:A` are the same 1000 robots), which saves
    half or more of a reference sweep. The same trials, from a clean checkout only (a
    `+dirty` commit is never reused)."""
    from hcp_bench.runner.evaluation import evaluate_pool

    sizes = request.sizes
    own = _own_result_path(directory, pool)
    tested_policy = _tested_policy(algorithm, request)
    if stored is not None:
        result, reused, where = stored
        if where == own:
            report(f"{pool}: tested before the interruption ({own})")
            return result, reused
        report(f"{pool}: reused {where} (the same robots, seeds and code)")
        return _kept(own, result, tested_policy, reused=True), True
    key = _reuse_key(algorithm, request, task, pool)
    store = Path(request.out) / REUSED_RESULTS / f"{key}.json" if key else None
    from tqdm import tqdm

    line_due, started = _every(PLAIN_PROGRESS_SECONDS), time.perf_counter()
    episodes = sizes.test_trials * sizes.test_robots
    progress_bar = tqdm(total=episodes, desc=f"testing {pool}", unit="episode", disable=not bar, dynamic_ncols=True)

    def progress(done: int, total: int) -> None:  # a 10 x 100 test takes minutes to hours: say where it is
        progress_bar.update(done - progress_bar.n)
        if not bar and line_due():
            left = (time.perf_counter() - started) / done * (total - done + total * pools_after)
            after = f", {pools_after} more pool{'s' * (pools_after > 1)} after it" if pools_after else ""
            report(f"testing {pool}: episode {done}/{total}, about {left / 60:.1f} min left{after}")

    with progress_bar:
        result = evaluate_pool(
            algorithm, request.split, pool, task, trials=sizes.test_trials, robots=sizes.test_robots, progress=progress
        )
    if store is not None:
        remove_stale_temporaries(store.parent, older_than=STALE_SHARED_SECONDS)  # other runs' kills
        write_json(store, result.to_dict())
    return _kept(own, result, tested_policy, reused=False), False


def stored_result(algorithm: Algorithm, request: RunRequest, task: str, pool: str, directory=None):
    """The final test of `pool` as already written, with whether it was reused and the file
    it was read from: the run's own `tested/` file for the policy at hand, else the shared
    result of a reference row (`OUT/.reused-results/`); None where it must be run."""
    from hcp_bench.runner.evaluation import PoolResult

    own = _own_result_path(directory, pool)
    if own is not None and own.is_file():
        before, result = read_tested(own)
        if before["policy"] == _tested_policy(algorithm, request):
            return result, before["reused"], own
    key = _reuse_key(algorithm, request, task, pool)
    store = Path(request.out) / REUSED_RESULTS / f"{key}.json" if key else None
    if store is not None and store.is_file():
        result = dataclasses.replace(PoolResult.from_dict(json.loads(store.read_text())), split=request.split)
        return result, True, store
    return None


def read_tested(path: Path) -> tuple[dict[str, Any], Any]:
    """A `tested/POOL.json` and the PoolResult it holds; a BrokenFile naming it for one that is
    not what the final test writes."""
    from hcp_bench.runner.evaluation import PoolResult

    kept = read_json(path, TESTED_KEYS)
    try:
        return kept, PoolResult.from_dict(kept["result"])
    except (KeyError, TypeError, ValueError) as error:
        raise BrokenFile(f"{path} is not a pool result hcp-bench wrote ({type(error).__name__}: {error})") from None


def _own_result_path(directory, pool: str) -> Path | None:
    return Path(directory) / TESTED / f"{pool_file_name(pool)}.json" if directory is not None else None


def _tested_policy(algorithm: Algorithm, request: RunRequest) -> dict[str, Any]:
    """What a run's `tested/` file names: the policy's counts and the protocol's size."""
    return {"counts": counts_of(algorithm), "trials": request.sizes.test_trials, "robots": request.sizes.test_robots}


def _after(pool: str, to_run: list[str]) -> int:
    """How many of the pools still to run come after `pool` (the time left counts those only)."""
    return len(to_run) - 1 - to_run.index(pool) if pool in to_run else 0


def pool_file_name(pool: str) -> str:
    """`pool` as a file or folder name (`test:E` -> `test-E`)."""
    return pool.replace(":", "-")


def _kept(path: Path | None, result, policy: dict[str, Any], reused: bool):
    """`result`, written to the run's `tested/` folder first (when it has one)."""
    if path is not None:
        write_json(path, {"policy": policy, "reused": reused, "result": result.to_dict()})
    return result


def counts_of(algorithm: Algorithm) -> dict[str, int]:
    """The algorithm's episodes and steps, as far as it counts them: which policy was tested."""
    return {unit: value for unit in ("episodes", "steps") if (value := counted(algorithm, unit)) is not None}


def _reuse_key(algorithm: Algorithm, request: RunRequest, task: str, pool: str) -> str | None:
    """What a reusable test result depends on, hashed; None where it may not be reused."""
    import hashlib

    import hcp_bench
    from hcp_bench.envs.tasks import get_task
    from hcp_bench.runner.evaluation import HOPPER_TEST_STEPS, trial_robots

    commit = git_commit()
    if algorithm.learns or not type(algorithm).repeatable or commit is None or commit.endswith("+dirty"):
        return None
    sizes = request.sizes
    definition = get_task(task)
    parts = {
        "algorithm": algorithm.name,
        "seed": algorithm.seed,
        "task": [definition.env_id, dict(definition.kwargs)],
        "bank": load_split(request.split).bank_sha256,
        "robots": trial_robots(request.split, pool, sizes.test_trials, sizes.test_robots),
        "hopper_steps": HOPPER_TEST_STEPS,
        "hcp_bench": [hcp_bench.__version__, commit],
    }
    return hashlib.sha256(json.dumps(parts, sort_keys=True, default=list).encode()).hexdigest()


def _every(seconds: float) -> Callable[[], bool]:
    """A clock that says True at most once per `seconds`, counted from now."""
    last = [time.perf_counter()]

    def due() -> bool:
        now = time.perf_counter()
        if now - last[0] < seconds:
            return False
        last[0] = now
        return True

    return due


def _blank_if_none(value: int | None) -> int | str:
    return "" if value is None else value


def counted(algorithm: Algorithm, unit: str) -> int | None:
    """The algorithm's own count of `unit` (episodes or steps), if it keeps one (ours do; a
    plug-in need not)."""
    value = getattr(algorithm, unit, None)
    return int(value) if isinstance(value, (int, np.integer)) else None


def train_chunk(algorithm: Algorithm, unit: str, chunk: int, done: int, callback=None) -> int:
    """Trains `chunk` more `unit`s (episodes or steps) from `done`; the count reached: the
    algorithm's own where it keeps one, else `done + chunk` (it trained the chunk it got)."""
    before = counted(algorithm, unit)
    algorithm.train(Budget(**{unit: chunk}), callback)
    after = counted(algorithm, unit)
    return after if before is not None and after is not None and after > before else done + chunk


def _score(result) -> str:
    return f"{100 * result.mean:.1f} %" if result.metric == "success" else f"{result.mean:.1f}"


def info_of(directory: Path) -> dict[str, Any]:
    """The run's `run.json`; a ValueError or FileNotFoundError that says what is wrong."""
    path = Path(directory) / "run.json"
    if not path.is_file():
        raise FileNotFoundError(f"{directory} is not a run directory (it has no run.json)")
    info = read_json(path, RUN_KEYS)
    wrong = [
        f"{key} {info[key]!r} is not {kind.__name__}"
        for key, kind in RUN_TYPES.items()
        if key in info and not isinstance(info[key], kind)
    ]
    wrong += _protocol_problems(info.get("protocol"))  # none: a run from before protocols were recorded
    if not all(isinstance(assignment, str) for assignment in info.get("overrides", [])):
        wrong.append(f"overrides {info['overrides']!r} are not FIELD=VALUE texts")
    if wrong:
        raise BrokenFile(f"{path} is not a run hcp-bench wrote: {'; '.join(wrong)}")
    try:
        split_task(info["split"], info["task"])  # a split that is gone, or a task it does not have
    except ValueError as error:
        raise BrokenFile(f"{path}: {error}") from None
    return info


RUN_KEYS = frozenset({"algorithm", "split", "task", "preset", "seed", "budget"})
"""What every `run.json` holds."""
RUN_TYPES = {
    "algorithm": str,
    "split": str,
    "task": str,
    "preset": str,
    "seed": int,
    "budget": dict,
    "protocol": dict,
    "overrides": list,
    "config": dict,
}
"""The type of each field of `run.json` that a run is read back by."""


def _protocol_problems(protocol: Any) -> list[str]:
    """What is wrong with a `run.json`'s `protocol` (a field `Protocol` lacks or needs, a count
    that is not an integer, zero-shot pools that are not a list of names)."""
    if not isinstance(protocol, dict):
        return []  # RUN_TYPES says so
    fields = {field.name: field for field in dataclasses.fields(Protocol)}
    problems = [f"protocol has no field {name!r}" for name in protocol if name not in fields]
    needed = [name for name, field in fields.items() if field.default is dataclasses.MISSING]
    problems += [f"protocol lacks {name!r}" for name in needed if name not in protocol]
    problems += [
        f"protocol {name} {protocol[name]!r} is not int"
        for name in needed
        if name in protocol and (not isinstance(protocol[name], int) or isinstance(protocol[name], bool))
    ]
    pools = protocol.get("zero_shot_pools", [])
    if not isinstance(pools, list) or not all(isinstance(pool, str) for pool in pools):
        problems.append(f"protocol zero_shot_pools {pools!r} is not a list of pool names")
    if protocol.get("test_policy", DEFAULT_TEST_POLICY) not in TEST_POLICIES:
        problems.append(f"protocol test_policy {protocol['test_policy']!r} is not one of {list(TEST_POLICIES)}")
    return problems


def _request_of(info: dict[str, Any], directory: Path) -> RunRequest:
    """The request a run directory was made by (its `run.json`)."""
    budget = info["budget"]
    return RunRequest(
        algorithm=info["algorithm"],
        split=info["split"],
        preset=info["preset"],
        budget=Budget(episodes=budget.get("episodes"), steps=budget.get("steps")),
        seed=int(info["seed"]),
        out=Path(directory).parent,
        task=info["task"],
        device=info.get("requested_device", "auto"),
        protocol=Protocol(**info["protocol"]) if "protocol" in info else None,
        overrides=tuple(info.get("overrides", ())),
    )


def read_progress(directory: Path, fields: Sequence[str] | None = None) -> list[dict[str, str]]:
    """The rows of the run's `progress.csv`; a BrokenFile naming the file and line of one that
    is not a row it wrote, or, given the run's `fields`, a file with a column the run does not
    write (one it lacks, from an earlier version, is written back blank)."""
    path = Path(directory) / "progress.csv"
    if not path.exists():
        return []
    try:
        with path.open(newline="") as stream:
            reader = csv.DictReader(stream)
            rows, header = list(reader), reader.fieldnames or []
    except (ValueError, csv.Error) as error:  # not text (UnicodeDecodeError), not CSV
        raise BrokenFile(f"{path} is not a CSV file ({type(error).__name__}: {error})") from error
    unknown = [column for column in header if fields is not None and column not in fields]
    if unknown:
        raise BrokenFile(f"{path} has columns this run does not write: {unknown} (its columns: {list(fields)})")
    for line, row in enumerate(rows, start=2):
        try:  # a count may be blank: a plug-in that reports one unit only
            if None in row:
                raise ValueError(f"{len(header) + len(row[None])} fields under a header of {len(header)}")
            [int(row[unit]) for unit in ("episodes", "steps") if row[unit] != ""], float(row["wall_seconds"])
        except (KeyError, TypeError, ValueError) as error:
            problem = f"{type(error).__name__}: {error}"
            raise BrokenFile(f"{path} line {line} is not a row hcp-bench wrote ({problem})") from None
    return rows


def write_progress(directory: Path, rows: list[dict], fields: tuple[str, ...]) -> None:
    """Rewrites `progress.csv` (columns `fields`) whole, atomically: a killed run never
    leaves half a row."""
    with atomic_path(Path(directory) / "progress.csv") as temporary:
        with temporary.open("w", newline="") as stream:
            writer = csv.DictWriter(stream, fieldnames=fields)
            writer.writeheader()
            writer.writerows(rows)


def load_run(directory: str | Path, device: str = "auto", tested: bool = False) -> tuple[Algorithm, dict[str, Any]]:
    """The trained algorithm of a run directory, from its last checkpoint (or, `tested`, from
    the checkpoint its final test tests, `tested_checkpoint`), and its `run.json`; a
    ValueError or FileNotFoundError that says what is missing or wrong."""
    device = resolve_device(device)
    info = info_of(Path(directory))
    check_same_robots(info, directory)
    checkpoint = tested_checkpoint(directory, info) if tested else Path(directory) / "checkpoint.pt"
    algorithm_class = get_algorithm(info["algorithm"])
    factory = training_env_factory(algorithm_class, info["split"], info["task"], info.get("pool", "train"))
    if not checkpoint.is_file():
        if algorithm_class.learns:
            raise FileNotFoundError(f"{directory} has no checkpoint.pt yet (the run stopped before its first row)")
        config = _run_config(algorithm_class, info, directory)
        config = algorithm_class.preset(info["preset"]) if config is None else config
        return construct(algorithm_class, config, factory, seed=int(info["seed"])), info
    return algorithm_class.load(checkpoint, factory, device=device), info


def _run_config(algorithm_class, info: dict[str, Any], directory: str | Path):
    """The config the run's `run.json` records (None for one that records none): a run goes on,
    or is tested, with the config it was made with, whatever its preset is today."""
    if "config" not in info:
        return None
    return recorded_config(algorithm_class, info["config"], Path(directory) / "run.json")


def check_same_robots(info: dict[str, Any], directory: str | Path) -> None:
    """A ValueError where the split's manifest or the bank has changed since the run in
    `directory` was made (`bank generate --force`): going on, or testing it, would use other
    robots than its `run.json` names."""
    split = load_split(info["split"])
    for name, now in (("split_sha256", split_sha256(info["split"])), ("bank_sha256", split.bank_sha256)):
        then = info.get(name)
        if then is not None and then != now:
            raise ValueError(
                f"{directory} was made on other robots: its {name} is {then[:12]}..., the split "
                f"{info['split']} has {now[:12]}... now (the bank was generated again?); go on with "
                "the bank it was made with, or start a new run"
            )


def _provenance(request: RunRequest, algorithm_class, config, task: str, device: str) -> dict[str, Any]:
    import hcp_bench
    from hcp_bench.algorithms import registrations

    split = load_split(request.split)
    registration = registrations().get(request.algorithm)
    return {
        "algorithm": request.algorithm,
        "distribution": registration.distribution if registration else None,
        "distribution_version": registration.version if registration else None,
        "preset": request.preset,
        "overrides": list(request.overrides),
        "config": dataclasses.asdict(config),
        "split": request.split,
        "split_sha256": split_sha256(request.split),
        "bank_sha256": split.bank_sha256,
        "task": task,
        "pool": "train",
        "hardware": algorithm_class.hardware,
        "seed": request.seed,
        "budget": dataclasses.asdict(request.budget),
        "protocol": dataclasses.asdict(request.sizes),
        "requested_device": request.device,
        "device": device,
        "hcp_bench_version": hcp_bench.__version__,
        "git_commit": git_commit(),
        "packages": _package_versions(),
        "python": sys.version.split()[0],
        "platform": platform.platform(),
        "machine": _machine(device),
        "command": recorded_command(),
    }


def _machine(device: str) -> str:
    """The CPU model and core count, and the GPU when the run uses CUDA."""
    import os

    model = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    text = f"{model}, {os.cpu_count()} cores"
    if device.startswith("cuda"):
        import torch

        text += f", {torch.cuda.get_device_name(torch.device(device))}"
    return text


OUTPUT_FOLDERS = ("leaderboards",)
"""Folders of the checkout that hold what runs write, not code: a change there (a sweep's
`--boards leaderboards` writing into the checkout it runs from) does not make it `+dirty`."""


def git_commit(root: Path | None = None) -> str | None:
    """The commit of the hcp-bench checkout that runs (with `+dirty` if it has changes outside
    `OUTPUT_FOLDERS`, untracked files included), if any: None where hcp-bench is not a
    checkout's own (installed into another project's tree) or git cannot say."""
    import subprocess

    root = (root or Path(__file__).resolve().parents[2]).resolve()
    outside = ["--", ".", *(f":(exclude){folder}" for folder in OUTPUT_FOLDERS)]

    def git(*args: str) -> str:
        return subprocess.run(["git", *args], cwd=root, capture_output=True, text=True, check=True).stdout.strip()

    try:
        if Path(git("rev-parse", "--show-toplevel")).resolve() != root:
            return None
        commit = git("rev-parse", "HEAD")
        dirty = git("status", "--porcelain", "--untracked-files=normal", *outside)
    except (OSError, subprocess.CalledProcessError):
        return None
    return commit + ("+dirty" if dirty else "")


def _package_versions() -> dict[str, str]:
    from importlib.metadata import PackageNotFoundError, version

    versions = {}
    for package in ("pybullet", "pin", "gymnasium", "numpy", "torch"):
        try:
            versions[package] = version(package)
        except PackageNotFoundError:
            pass
    return versions


def write_json(path: Path, data: dict[str, Any]) -> None:
    with atomic_path(path) as temporary:
        temporary.write_text(json.dumps(data, indent=2) + "\n")
