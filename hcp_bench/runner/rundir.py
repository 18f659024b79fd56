"""The run directory: what a run folder holds, and how it is read and written.

`hcp-bench run` writes one folder per run, `OUT/ALGO-SPLIT-seedN/` (`RunRequest.directory`;
`OUT/ALGO-SPLIT-TASK-seedN/` on a split with several tasks). It holds:

- `run.json` (`RUN_INFO`): what was run: the algorithm, its distribution and version, preset,
  `--set` overrides and resolved config, the split with the hashes of its manifest and robot
  bank, task, training pool, seed, budget, the protocol's sizes, requested and resolved
  device, versions, git commit, machine and command line (`provenance`); and `resumes`, one
  entry per resume with the counts it went on from, its device, machine, commit, command and
  time (`record_resume`). Read back with `info_of`, and as the request that made it with
  `request_of`.
- `progress.csv` (`PROGRESS`): a row every `every` episodes (or steps): episodes, env steps,
  wall seconds, and the deterministic policy's validation score on the split's `val` pool
  (success rate, or mean return on the hopper) over `val_robots` robots, with its metric and
  mean final distance; and, for each of the protocol's `zero_shot_pools`, the score on as many
  of that test pool's robots, in a column `POOL_score` (a zero-shot curve to report, never to
  choose anything by). The columns are `Protocol.progress_fields()`. `read_progress`,
  `write_progress`.
- `checkpoint.pt` (`CHECKPOINT`): the algorithm's state after the last row (`Algorithm.save`).
  Each row is written before the checkpoint it describes, so a run killed between the two
  leaves a row ahead of the checkpoint; a resume drops it and trains it again.
- `checkpoint-count.json` (`CHECKPOINT_COUNT`), for a plug-in that keeps no `episodes`/`steps`
  of its own only: the count of `checkpoint.pt` and its SHA-256
  (`hcp_bench.runner.checkpoints`).
- `best.pt` and `best.json` (`BEST_CHECKPOINT`, `BEST_RECORD`), under the protocol's
  `test_policy` `best-val` only: the checkpoint of the best validation row so far (`best_row`)
  and that row with the checkpoint's SHA-256 (`hcp_bench.runner.checkpoints`).
- `tested/POOL.json` (`TESTED`; `test:E` is written `test-E`): each finished pool of the final
  test, with the counts of the policy it tested and the protocol's sizes, kept so that a run
  killed during its final test resumes with the pools left (`hcp_bench.runner.final_test`).
- `evaluation.json` (`EVALUATION`): the final test on every test pool of the split
  (`test_trials` trials of `test_robots` robots each, `hcp_bench.runner.evaluation`), the
  episodes and steps trained, the training's wall seconds, the policy tested and its counts,
  the pools reused from other runs, the time it finished. Written last: a run is finished
  once it exists, and the leaderboard counts only such runs.
- `sweep.log` (`SWEEP_LOG`): a sweep's report lines for this run (`RunLog`).
- `finetune/POOL/` (`FINETUNE`): `hcp-bench finetune`'s arms (`hcp_bench.runner.finetune`).
- `.run.lock` (`RUN_LOCK`): held (`flock`) by the one process writing the run (`holding_run`).

Beside the run directories, `OUT/.reused-results/` (`REUSED_RESULTS`) holds the test results
of the rows that learn nothing, which other splits testing the same robots reuse.

Every file is written atomically (`write_json`, `write_progress`), by one process at a time.

To read a run: `info_of(directory)` (its `run.json`, checked), `read_progress(directory)` (its
rows), `load_run(directory, tested=True)` (the algorithm as its final test tests it: `best.pt`
under `best-val`, else `checkpoint.pt`), `tested_checkpoint(directory)` (that file's path).
The leaderboard reads run directories through this module, never through the trainer.
"""

from __future__ import annotations

import contextlib
import csv
import dataclasses
import datetime
import json
import os
import platform
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from hcp_bench.algorithms import Algorithm, Budget, construct, get_algorithm
from hcp_bench.algorithms.protocol import recorded_config
from hcp_bench.algorithms.renames import migrated_run_info
from hcp_bench.files import BrokenFile, atomic_path, read_json, remove_stale_temporaries
from hcp_bench.robots.splits import load_split, split_sha256
from hcp_bench.runner.invocation import recorded_command
from hcp_bench.runner.plan import (
    DEFAULT_TEST_POLICY,
    TEST_POLICIES,
    Protocol,
    RunPlan,
    RunRequest,
    resolve_device,
    split_task,
    training_env_factory,
)

RUN_INFO = "run.json"
PROGRESS = "progress.csv"
CHECKPOINT = "checkpoint.pt"
CHECKPOINT_COUNT = "checkpoint-count.json"
"""The count of `checkpoint.pt` (and its SHA-256), for an algorithm that does not keep its own."""
BEST_CHECKPOINT = "best.pt"
"""Under `test_policy` `best-val`: the checkpoint of the best validation row so far."""
BEST_RECORD = "best.json"
"""The row whose checkpoint `BEST_CHECKPOINT` is (`row`, counted from 1, and its fields), and
the checkpoint's `checkpoint_sha256`."""
TESTED = "tested"
"""The folder, in a run directory, of its final test's finished pools (kept across a resume)."""
EVALUATION = "evaluation.json"
SWEEP_LOG = "sweep.log"
FINETUNE = "finetune"
RUN_LOCK = ".run.lock"
"""The file a process holds an exclusive `flock` on while it writes the run in its directory
(released when the process ends, however it ends: the processes it forks, PPO's actors and
DDPG+HER's explorer, close their copy, so one that outlives it holds nothing)."""
REUSED_RESULTS = ".reused-results"
"""The folder, beside the run directories, of the test results that other splits may reuse."""


class RunExists(FileExistsError):
    """The run directory holds a run already: one to resume, or a finished one (raised before
    anything is written). Any other FileExistsError from a run is a bug and keeps its traceback."""


class RunBusy(FileExistsError):
    """Another process is training or testing the run in this directory (a `--resume` beside
    a sweep's worker, two sweeps on one `--out`): raised before anything is written."""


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


def write_json(path: Path, data: dict[str, Any]) -> None:
    """Writes `data` to `path` as indented JSON, atomically (a kill leaves the old file or the new)."""
    with atomic_path(path) as temporary:
        temporary.write_text(json.dumps(data, indent=2) + "\n")


def file_sha256(path: Path) -> str:
    """The SHA-256 of the file at `path`, read in blocks (a checkpoint may be hundreds of MB)."""
    import hashlib

    digest = hashlib.sha256()
    with path.open("rb") as stream:
        for block in iter(lambda: stream.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def pool_file_name(pool: str) -> str:
    """`pool` as a file or folder name (`test:E` -> `test-E`)."""
    return pool.replace(":", "-")


def remove_stale_writes(directory: Path) -> None:
    """Removes the temporaries a kill mid-write left in a run directory and its `tested/`
    (only while this process holds the run: no other writes there)."""
    for folder in (directory, directory / TESTED):
        remove_stale_temporaries(folder)


def files_now(directory: Path) -> tuple:
    """(name, modification time, size) of the files a resume goes on from: another process
    that wrote one since they were read changes them."""
    names = (RUN_INFO, PROGRESS, CHECKPOINT, CHECKPOINT_COUNT, BEST_RECORD)
    stats = [(name, (directory / name).stat()) for name in names if (directory / name).exists()]
    return tuple((name, stat.st_mtime_ns, stat.st_size) for name, stat in stats)


class RunLog:
    """Appends report lines to a run's sweep log (the runs of a sweep print nothing)."""

    def __init__(self, path: Path) -> None:
        self.path = path

    def __call__(self, line: str) -> None:
        self.path.parent.mkdir(parents=True, exist_ok=True)
        with self.path.open("a") as stream:
            stream.write(line + "\n")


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


def info_of(directory: Path) -> dict[str, Any]:
    """The run's `run.json` (an algorithm renamed since under its name of today,
    `hcp_bench.algorithms.renames`); a ValueError or FileNotFoundError that says what is wrong."""
    path = Path(directory) / RUN_INFO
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
    return migrated_run_info(info)  # a renamed algorithm under its name of today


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


def request_of(info: dict[str, Any], directory: Path) -> RunRequest:
    """The request a run directory was made by (its `run.json`, as `info_of` read it)."""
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
    path = Path(directory) / PROGRESS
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
    with atomic_path(Path(directory) / PROGRESS) as temporary:
        with temporary.open("w", newline="") as stream:
            writer = csv.DictWriter(stream, fieldnames=fields)
            writer.writeheader()
            writer.writerows(rows)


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


def check_same_input(info: dict[str, Any], algorithm_class: type[Algorithm], directory: str | Path) -> None:
    """A ValueError where the run in `directory` was made with another hardware vector than the
    algorithm of that name takes today (`hcp-e-dyn`, whose vector became the per-step one on
    2026-12-24): going on, or testing it, would feed its networks another input. A run.json of
    a renamed algorithm is read under its name of today first (`info_of`)."""
    if "hardware" in info and info["hardware"] != algorithm_class.hardware:
        raise ValueError(
            f"{directory} was trained on the hardware vector {info['hardware']!r}; {algorithm_class.name} "
            f"takes {algorithm_class.hardware!r} today, so this run cannot go on or be tested as it"
        )


def run_config(algorithm_class: type[Algorithm], info: dict[str, Any], directory: str | Path):
    """The config the run's `run.json` records (None for one that records none): a run goes on,
    or is tested, with the config it was made with, whatever its preset is today."""
    if "config" not in info:
        return None
    return recorded_config(algorithm_class, info["config"], Path(directory) / RUN_INFO)


def tested_checkpoint(directory: str | Path, info: dict[str, Any] | None = None) -> Path:
    """The checkpoint the run's final test tests: `best.pt` under `test_policy` `best-val`
    (a FileNotFoundError before its first row), else `checkpoint.pt`. `info`: its `run.json`
    where the caller has read it already."""
    directory = Path(directory)
    protocol = (info_of(directory) if info is None else info).get("protocol") or {}
    if protocol.get("test_policy", DEFAULT_TEST_POLICY) != "best-val":
        return directory / CHECKPOINT
    if not (directory / BEST_CHECKPOINT).is_file():
        raise FileNotFoundError(f"{directory} tests its best validation's policy, and has no {BEST_CHECKPOINT} yet")
    return directory / BEST_CHECKPOINT


def load_run(directory: str | Path, device: str = "auto", tested: bool = False) -> tuple[Algorithm, dict[str, Any]]:
    """The trained algorithm of a run directory, from its last checkpoint (or, `tested`, from
    the checkpoint its final test tests, `tested_checkpoint`), and its `run.json`; a
    ValueError or FileNotFoundError that says what is missing or wrong. An algorithm that
    learns nothing and has no checkpoint is built from its recorded config."""
    device = resolve_device(device)
    info = info_of(Path(directory))
    check_same_robots(info, directory)
    checkpoint = tested_checkpoint(directory, info) if tested else Path(directory) / CHECKPOINT
    algorithm_class = get_algorithm(info["algorithm"])
    check_same_input(info, algorithm_class, directory)
    factory = training_env_factory(algorithm_class, info["split"], info["task"], info.get("pool", "train"))
    if not checkpoint.is_file():
        if algorithm_class.learns:
            raise FileNotFoundError(f"{directory} has no checkpoint.pt yet (the run stopped before its first row)")
        config = run_config(algorithm_class, info, directory)
        config = algorithm_class.preset(info["preset"]) if config is None else config
        return construct(algorithm_class, config, factory, seed=int(info["seed"])), info
    return algorithm_class.load(checkpoint, factory, device=device), info


def provenance(plan: RunPlan, device: str) -> dict[str, Any]:
    """What `run.json` records of a new run: the plan, resolved, and where and how it runs."""
    import hcp_bench
    from hcp_bench.algorithms import registrations

    request = plan.request
    registration = registrations().get(request.algorithm)
    from hcp_bench.benchmark_version import BENCHMARK_VERSION

    return {
        "algorithm": request.algorithm,
        "benchmark_version": BENCHMARK_VERSION,
        "distribution": registration.distribution if registration else None,
        "distribution_version": registration.version if registration else None,
        "preset": request.preset,
        "overrides": list(request.overrides),
        "config": dataclasses.asdict(plan.config),
        "split": request.split,
        "split_sha256": split_sha256(request.split),
        "bank_sha256": plan.split.bank_sha256,
        "task": plan.task,
        "pool": "train",
        "hardware": plan.algorithm_class.hardware,
        "seed": request.seed,
        "budget": dataclasses.asdict(plan.budget),
        "protocol": dataclasses.asdict(plan.sizes),
        "requested_device": request.device,
        "device": device,
        "hcp_bench_version": hcp_bench.__version__,
        "git_commit": git_commit(),
        "packages": package_versions(),
        "python": sys.version.split()[0],
        "platform": platform.platform(),
        "machine": machine_text(device),
        "command": recorded_command(),
    }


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
        "machine": machine_text(resolved),
        "git_commit": git_commit(),
        "command": recorded_command(),
        "at": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
    }
    write_json(directory / RUN_INFO, {**info, "resumes": [*info.get("resumes", ()), resume]})


def machine_text(device: str) -> str:
    """The CPU model and core count, and the GPU when the run uses CUDA."""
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


def package_versions() -> dict[str, str]:
    """The versions of the packages a run's results depend on, as installed."""
    from importlib.metadata import PackageNotFoundError, version

    versions = {}
    for package in ("pybullet", "pin", "gymnasium", "numpy", "torch"):
        try:
            versions[package] = version(package)
        except PackageNotFoundError:
            pass
    return versions
