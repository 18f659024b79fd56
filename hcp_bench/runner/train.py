"""`hcp-bench run`: train a registered algorithm on a split's training pool and save it.

The run directory (`OUT/ALGO-SPLIT-seedN/`) gets `run.json` (what was run: the algorithm,
preset and resolved config, the split and the hashes of its manifest and robot bank, the
task, seed, budget and versions) and `checkpoint.pt`. The runner issue adds evaluation,
leaderboard rows and resuming; until then an existing run directory is refused rather than
overwritten.
"""

from __future__ import annotations

import dataclasses
import json
import platform
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from hcp_bench.algorithms import Algorithm, Budget, Progress, get_algorithm
from hcp_bench.algorithms.protocol import EnvFactory
from hcp_bench.envs.tasks import get_task
from hcp_bench.files import atomic_path
from hcp_bench.robots.splits import load_split, split_sha256

PRESETS = ("smoke", "cpu", "paper")
DEFAULT_BUDGET = Budget(episodes=10)
"""What `run` trains for when neither --episodes nor --steps is given (a smoke-sized run)."""


@dataclass(frozen=True, kw_only=True)
class RunRequest:
    """One `hcp-bench run`: which algorithm, on which split, for how long, where."""

    algorithm: str
    split: str
    preset: str = "smoke"
    budget: Budget = DEFAULT_BUDGET
    seed: int = 0
    out: Path = Path("runs")
    task: str | None = None
    """The split's task; needed only for splits with several (`dynamics-only`, `novel`)."""
    device: str = "auto"

    @property
    def directory(self) -> Path:
        return Path(self.out) / f"{self.algorithm}-{self.split}-seed{self.seed}"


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
        env = get_task(task).make(split=split, pool=pool)
        if algorithm.hardware is not None:
            from hcp_bench.wrappers import HardwareObservation

            env = HardwareObservation(env, algorithm.hardware)
        return env

    return make


def resolve_device(device: str) -> str:
    """`auto`: CUDA where torch sees a GPU, else the CPU. Nothing requires a GPU."""
    if device != "auto":
        return device
    try:
        import torch
    except ImportError:
        return "cpu"
    return "cuda" if torch.cuda.is_available() else "cpu"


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
    config = algorithm_class.preset(request.preset)
    return RunPlan(request, algorithm_class, config, split_task(request.split, request.task))


def run_training(run: RunRequest | RunPlan, report: Callable[[str], None] = print) -> Path:
    """Trains and saves as the request (or its plan) says; the run directory."""
    plan = run if isinstance(run, RunPlan) else plan_run(run)
    request, algorithm_class, config, task = plan.request, plan.algorithm_class, plan.config, plan.task
    directory = request.directory
    if (directory / "checkpoint.pt").exists():
        raise FileExistsError(f"{directory} already holds a run; choose another --out or --seed, or remove it")
    factory = training_env_factory(algorithm_class, request.split, task)
    device = resolve_device(request.device)
    algorithm = algorithm_class(config, factory, seed=request.seed, device=device)
    _write_json(directory / "run.json", _provenance(request, algorithm_class, config, task, device))
    started = time.perf_counter()

    def progress(update: Progress) -> None:
        metrics = " ".join(f"{name} {value:.3g}" for name, value in update.metrics.items())
        report(f"episode {update.episodes} step {update.steps} {metrics}".rstrip())

    algorithm.train(request.budget, progress)
    path = algorithm.save(directory / "checkpoint.pt")
    report(f"saved {path} after {time.perf_counter() - started:.1f} s")
    return directory


def load_run(directory: str | Path, device: str = "auto") -> tuple[Algorithm, dict[str, Any]]:
    """The trained algorithm of a run directory, and its `run.json`; a ValueError (or
    FileNotFoundError) that says what is missing or wrong."""
    directory = Path(directory)
    info_path, checkpoint = directory / "run.json", directory / "checkpoint.pt"
    if not info_path.is_file() or not checkpoint.is_file():
        raise FileNotFoundError(f"{directory} is not a run directory (it needs run.json and checkpoint.pt)")
    try:
        info = json.loads(info_path.read_text())
        name, split, task = info["algorithm"], info["split"], info["task"]
    except (json.JSONDecodeError, KeyError, TypeError) as error:
        raise ValueError(f"{info_path} is not a readable run description ({error})") from error
    algorithm_class = get_algorithm(name)
    factory = training_env_factory(algorithm_class, split, task, info.get("pool", "train"))
    return algorithm_class.load(checkpoint, factory, device=resolve_device(device)), info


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
        "config": dataclasses.asdict(config),
        "split": request.split,
        "split_sha256": split_sha256(request.split),
        "bank_sha256": split.bank_sha256,
        "task": task,
        "pool": "train",
        "hardware": algorithm_class.hardware,
        "seed": request.seed,
        "budget": dataclasses.asdict(request.budget),
        "device": device,
        "hcp_bench_version": hcp_bench.__version__,
        "git_commit": _git_commit(),
        "packages": _package_versions(),
        "python": sys.version.split()[0],
        "platform": platform.platform(),
        "command": " ".join(sys.argv),
    }


def _git_commit() -> str | None:
    """The commit of the hcp-bench checkout that runs (with `+dirty` if it has changes), if any."""
    import subprocess

    root = Path(__file__).resolve().parents[2]
    try:
        commit = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True, check=True
        ).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain"], cwd=root, capture_output=True, text=True).stdout
    except (OSError, subprocess.CalledProcessError):
        return None
    return commit + ("+dirty" if dirty.strip() else "")


def _package_versions() -> dict[str, str]:
    from importlib.metadata import PackageNotFoundError, version

    versions = {}
    for package in ("pybullet", "pin", "gymnasium", "numpy", "torch"):
        try:
            versions[package] = version(package)
        except PackageNotFoundError:
            pass
    return versions


def _write_json(path: Path, data: dict[str, Any]) -> None:
    with atomic_path(path) as temporary:
        temporary.write_text(json.dumps(data, indent=2) + "\n")
