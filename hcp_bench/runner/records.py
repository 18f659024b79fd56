"""Records: a finished run published with its trained policy, and stage records of long training.

A **record** is a folder `BOARDS/records/TASK/NAME/` (`record_directory`) that holds what a
reader needs to trust a learned row and to use its policy without training:

- `run.json`, `progress.csv`, `evaluation.json`: the run's own (`run.json` under today's
  algorithm names), so `leaderboard build --runs BOARDS/records` rebuilds the rows from them
  and `plot curves` draws their learning curves;
- `policy.pt`: the tested policy's `published_state` (networks and counters: no replay, no
  optimiser; a checkpoint file read with `weights_only=True`);
- `record.json` (`MANIFEST`): the record's id (`TASK/NAME`), the run it came from, the
  policy's counts, and the SHA-256 of each file above.

A board row names its records (`record`, one per seed) and the SHA-256 of each `record.json`
(`record_sha256`): the row pins the manifest, the manifest pins the files, and a record that
does not match is refused in one line (`RecordMismatch`).

A **stage record** (`BOARDS/stages/NAME/`) is what a long run commits every so often so that it
survives a lost run folder: `run.json`, `progress.csv`, the finished `tested/` pools and
`stage.pt`, the algorithm's `published_state(optimisers=True)` (no replay). A run folder rebuilt
from it (`restore_stage`) goes on from the stage with an empty replay, and its `run.json` says
so (`stage_restarts`).
"""

from __future__ import annotations

import csv
import dataclasses
import hashlib
import shutil
from pathlib import Path
from typing import Any

from hcp_bench.algorithms import Algorithm, construct, get_algorithm
from hcp_bench.algorithms.checkpoint import read_checkpoint, write_checkpoint
from hcp_bench.algorithms.renames import migrated_run_info
from hcp_bench.files import atomic_path, read_json
from hcp_bench.runner.rundir import (
    BEST_CHECKPOINT,
    CHECKPOINT,
    EVALUATION,
    PROGRESS,
    RUN_INFO,
    TESTED,
    info_of,
    run_config,
    tested_checkpoint,
    write_json,
)

RECORDS = "records"
STAGES = "stages"
POLICY = "policy.pt"
MANIFEST = "record.json"
STAGE = "stage.pt"
STAGE_INFO = "stage.json"
COPIED = (RUN_INFO, PROGRESS, EVALUATION)
"""The run's files a record keeps as they are (`run.json` renamed to today's names)."""
FORMAT = 1


class RecordMismatch(ValueError):
    """A record whose files do not match its manifest, or whose manifest does not match the
    board row that names it."""


def sha256_of(path: Path) -> str:
    digest = hashlib.sha256()
    with Path(path).open("rb") as stream:
        for block in iter(lambda: stream.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def record_name(info: dict[str, Any]) -> str:
    """A record's folder name: the run's algorithm, split (and task where the split has
    several), seed and budget (`e4000`, `s1000000`), so that two budgets of a cell differ."""
    budget = info.get("budget") or {}
    count = f"e{budget['episodes']}" if budget.get("episodes") is not None else f"s{budget.get('steps')}"
    task = f"-{info['task']}" if _several_tasks(info["split"]) else ""
    return f"{info['algorithm']}-{info['split']}{task}-seed{info['seed']}-{count}"


def _several_tasks(split: str) -> bool:
    from hcp_bench.robots.splits import load_split

    return len(load_split(split).tasks) > 1


def record_directory(boards: Path, info: dict[str, Any]) -> Path:
    return Path(boards) / RECORDS / info["task"] / record_name(info)


def publish_record(run: Path, boards: Path) -> Path:
    """Publishes the finished run in `run` as a record under `boards` (replacing one of the
    same name) and returns its folder. A ValueError for a run that is not finished."""
    run = Path(run)
    if not (run / EVALUATION).is_file():
        raise ValueError(f"{run} is not finished (no {EVALUATION}): its final test has not been written")
    info = migrated_run_info(info_of(run))
    algorithm = _tested_algorithm(run, info)
    target = record_directory(boards, info)
    staging = Path(boards) / f".{target.name}.publishing"  # beside the boards: no build reads it half-written
    shutil.rmtree(staging, ignore_errors=True)
    staging.mkdir(parents=True)
    write_json(staging / RUN_INFO, info)
    for name in COPIED[1:]:
        shutil.copyfile(run / name, staging / name)
    state = algorithm.published_state()
    write_checkpoint(staging / POLICY, algorithm.name, dataclasses.asdict(algorithm.config), algorithm.seed, state)
    counts = {key: int(state[key]) for key in ("episodes", "steps") if isinstance(state.get(key), int)}
    manifest = {
        "format": FORMAT,
        "id": f"{info['task']}/{target.name}",
        "algorithm": info["algorithm"],
        "split": info["split"],
        "task": info["task"],
        "seed": info["seed"],
        "policy": {"tested": tested_checkpoint(run, info).name, **counts},
        "files": {name: sha256_of(staging / name) for name in (*COPIED, POLICY)},
    }
    write_json(staging / MANIFEST, manifest)
    if target.exists():
        shutil.rmtree(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    staging.rename(target)
    return target


def _tested_algorithm(run: Path, info: dict[str, Any]) -> Algorithm:
    """The run's tested policy, built under today's name (a checkpoint may name a former one)."""
    algorithm_class = get_algorithm(info["algorithm"])
    checkpoint = read_checkpoint(tested_checkpoint(run, info), algorithm_class.name)
    algorithm = _built(algorithm_class, info, run, checkpoint["seed"])
    algorithm.load_state_dict(checkpoint["state"])
    return algorithm


def _built(algorithm_class: type[Algorithm], info: dict[str, Any], where: Path, seed: int, device: str = "cpu"):
    from hcp_bench.runner.plan import training_env_factory
    from hcp_bench.runner.rundir import check_same_input

    check_same_input(info, algorithm_class, where)
    config = run_config(algorithm_class, info, where) or algorithm_class.preset(info["preset"])
    factory = training_env_factory(algorithm_class, info["split"], info["task"], info.get("pool", "train"))
    return construct(algorithm_class, config, factory, seed=seed, device=device)


def verify_record(record: Path, expected_sha256: str | None = None) -> dict[str, Any]:
    """The record's manifest, after checking every file against it (and the manifest against
    `expected_sha256`, a board row's `record_sha256`); a RecordMismatch in one line otherwise."""
    record = Path(record)
    if not (record / MANIFEST).is_file():
        raise FileNotFoundError(f"no record at {record} (no {MANIFEST})")
    if expected_sha256 is not None and sha256_of(record / MANIFEST) != expected_sha256:
        raise RecordMismatch(f"{record}: its {MANIFEST} is not the one its board row names (sha256 differs)")
    manifest = read_json(record / MANIFEST, {"id", "files", "algorithm"})
    missing = sorted({*COPIED, POLICY} - set(manifest["files"]))
    if missing:
        raise RecordMismatch(f"{record}: its {MANIFEST} does not list {', '.join(missing)}")
    for name, digest in manifest["files"].items():
        if not (record / name).is_file():
            raise RecordMismatch(f"{record}: {name} is missing")
        if sha256_of(record / name) != digest:
            raise RecordMismatch(f"{record}: {name} does not match its record (sha256 differs from {MANIFEST}'s)")
    return manifest


def load_record(record: Path, device: str = "cpu", expected_sha256: str | None = None) -> tuple[Algorithm, dict]:
    """The published policy of `record`, built as its run built it (config, seed, training
    pool), with a fresh replay and fresh optimisers, and the record's `run.json`; checked
    first (`verify_record`)."""
    verify_record(record, expected_sha256)
    info = info_of(Path(record))
    algorithm_class = get_algorithm(info["algorithm"])
    policy = read_checkpoint(Path(record) / POLICY, algorithm_class.name)
    algorithm = _built(algorithm_class, info, Path(record), policy["seed"], device)
    algorithm.load_published_state(policy["state"])
    return algorithm, info


# -- stage records ----------------------------------------------------------------------------


def stage_directory(boards: Path, name: str) -> Path:
    return Path(boards) / STAGES / name


def write_stage(run: Path, boards: Path, name: str) -> Path:
    """Writes (replaces) the stage record `name` from the run folder `run`'s last checkpoint:
    its `run.json`, `progress.csv`, finished `tested/` pools, and the algorithm without its
    replay. Returns its folder."""
    run = Path(run)
    info = migrated_run_info(info_of(run))
    algorithm_class = get_algorithm(info["algorithm"])
    checkpoint = read_checkpoint(run / CHECKPOINT, algorithm_class.name)
    algorithm = _built(algorithm_class, info, run, checkpoint["seed"])
    algorithm.load_state_dict(checkpoint["state"])
    target = stage_directory(boards, name)
    staging = Path(boards) / f".{target.name}.writing"
    shutil.rmtree(staging, ignore_errors=True)
    staging.mkdir(parents=True)
    write_json(staging / RUN_INFO, info)
    if (run / PROGRESS).is_file():
        shutil.copyfile(run / PROGRESS, staging / PROGRESS)
    if (run / TESTED).is_dir():
        shutil.copytree(run / TESTED, staging / TESTED)
    state = algorithm.published_state(optimisers=True)
    write_checkpoint(staging / STAGE, algorithm.name, dataclasses.asdict(algorithm.config), algorithm.seed, state)
    counts = {key: int(state[key]) for key in ("episodes", "steps") if isinstance(state.get(key), int)}
    files = {str(path.relative_to(staging)): sha256_of(path) for path in sorted(staging.rglob("*")) if path.is_file()}
    write_json(staging / STAGE_INFO, {"format": FORMAT, "name": name, **counts, "sha256": files[STAGE], "files": files})
    if target.exists():
        shutil.rmtree(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    staging.rename(target)
    return target


def stage_counts(stage: Path) -> dict[str, int]:
    """The episodes and steps a stage record was written at."""
    info = read_json(Path(stage) / STAGE_INFO)
    return {key: int(info[key]) for key in ("episodes", "steps") if key in info}


def restore_stage(stage: Path, run: Path) -> Path:
    """Rebuilds the run folder `run` from the stage record `stage` (the folder must not
    exist): its `run.json` (with a `stage_restarts` entry: the counts it went on from, with an
    empty replay), `progress.csv` cut to the stage, `tested/`, and `checkpoint.pt` of the
    algorithm at the stage with an empty replay, so that `hcp-bench run --resume` goes on."""
    from hcp_bench.runner.rundir import read_progress

    stage, run = Path(stage), Path(run)
    if run.exists():
        raise FileExistsError(f"{run} exists: a stage is restored into a new folder only")
    stage_info = read_json(stage / STAGE_INFO, {"sha256"})
    files = stage_info.get("files", {STAGE: stage_info["sha256"]})  # stages before the list: stage.pt only
    for relative, digest in files.items():
        if not (stage / relative).is_file() or sha256_of(stage / relative) != digest:
            raise RecordMismatch(f"{stage}: {relative} does not match its {STAGE_INFO} (missing, or sha256 differs)")
    info = info_of(stage)
    algorithm_class = get_algorithm(info["algorithm"])
    saved = read_checkpoint(stage / STAGE, algorithm_class.name)
    algorithm = _built(algorithm_class, info, stage, saved["seed"])
    algorithm.load_published_state(saved["state"])
    counts = stage_counts(stage)
    run.mkdir(parents=True)
    restarts = [*info.get("stage_restarts", ()), {**counts, "replay": "empty", "stage": stage.name}]
    write_json(run / RUN_INFO, {**info, "stage_restarts": restarts})
    if (stage / PROGRESS).is_file():
        shutil.copyfile(stage / PROGRESS, run / PROGRESS)
        rows = read_progress(run)
        unit = "episodes" if "episodes" in counts else "steps"
        kept = [row for row in rows if int(row[unit]) <= counts.get(unit, 0)]
        if len(kept) != len(rows):  # rows written after the stage, whose checkpoint is not here
            _write_rows(run / PROGRESS, kept)
    if (stage / TESTED).is_dir():
        shutil.copytree(stage / TESTED, run / TESTED)
    algorithm.save(run / CHECKPOINT)
    return run


def _write_rows(path: Path, rows: list[dict[str, str]]) -> None:
    with Path(path).open(newline="") as stream:
        fields = next(csv.reader(stream))
    with atomic_path(path) as temporary, temporary.open("w", newline="") as stream:
        writer = csv.DictWriter(stream, fieldnames=fields)
        writer.writeheader()
        writer.writerows(rows)


def record_summary(record: Path) -> str:
    """One line: the record's id, algorithm, split, seed and policy's counts."""
    manifest = read_json(Path(record) / MANIFEST)
    counts = ", ".join(f"{k} {v}" for k, v in manifest.get("policy", {}).items() if k != "tested")
    return f"{manifest['id']}: {manifest['algorithm']} on {manifest['split']}, seed {manifest['seed']} ({counts})"


def check_drivable(info: dict[str, Any], specs: list) -> None:
    """A ValueError naming the first robot that a record trained as `info` says cannot drive:
    one of another family than its task's, or with more actuated joints than any robot of its
    training pool had (the policy never moved that joint)."""
    from hcp_bench.envs.tasks import get_task
    from hcp_bench.robots.splits import load_split

    family = get_task(info["task"]).family
    trained = load_split(info["split"]).robots(info.get("pool", "train"))
    most = max(spec.dof for spec in trained)
    for spec in specs:
        if spec.family != family:
            raise ValueError(
                f"robot {spec.robot_id!r} is a {spec.family}; the record's policy drives {family} robots "
                f"({info['task']})"
            )
        if spec.dof > most:
            raise ValueError(
                f"robot {spec.robot_id!r} has {spec.dof} actuated joints; the record's policy was trained on "
                f"robots of at most {most} ({info['split']}'s training pool) and never moved more"
            )


def materialize_record(record: Path, out: Path) -> Path:
    """A run directory under `out` made from `record` (its files, and a `checkpoint.pt` of its
    policy with an empty replay and fresh optimisers), for the commands that take a run
    (`finetune`); kept and reused while the record is the same."""
    manifest = verify_record(record)
    directory = Path(out) / Path(manifest["id"]).name
    marker = directory / MANIFEST
    if marker.is_file() and sha256_of(marker) == sha256_of(Path(record) / MANIFEST):
        return directory
    algorithm, info = load_record(record)
    directory.mkdir(parents=True, exist_ok=True)
    for name in COPIED:
        shutil.copyfile(Path(record) / name, directory / name)
    algorithm.save(directory / CHECKPOINT)
    if manifest.get("policy", {}).get("tested") == BEST_CHECKPOINT:  # the run tested its best validation's
        shutil.copyfile(directory / CHECKPOINT, directory / BEST_CHECKPOINT)
    shutil.copyfile(Path(record) / MANIFEST, marker)
    return directory
