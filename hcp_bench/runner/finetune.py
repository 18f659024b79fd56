"""`hcp-bench finetune`: a trained run's policy (the one its final test tests: `best.pt` under
`--test-policy best-val`, else the last checkpoint) trained further on new robots (a test pool),
beside the same algorithm trained from scratch on them for the same budget (SEED, abstract:
fine-tuning HCP-E on a held-out type needs far fewer episodes than starting over).

Both arms train on the pool with the run's config and seed and are scored every `every`
episodes (or steps), and once before they start, with the deterministic policy on `robots`
robots of the same pool (the first in its frozen order; reset seeds from `SCORE_SEED`, not
those of the final test). The finetuning directory `RUN/finetune/POOL/` (`test:E` is written
`test-E`) holds:
- `finetune.json`: the source run, pool, budget, schedule, and where the trained policy's
  counters stood when fine-tuning began, with the checkpoint it began from and its SHA-256;
- `pretrained/` and `scratch/`: each a `progress.csv` (episodes and env steps since the arm
  began, wall seconds, the score and its metric) and the `checkpoint.pt` of its last row.

Running the same command again continues an interrupted arm from its checkpoint (each row is
written before its checkpoint; a row after the last checkpoint is dropped and trained again)
and skips a finished one; a different budget or schedule is refused.

Algorithms whose state names their training robots (HCP-I's table of learned vectors) cannot
be moved to new robots this way: they fit new robots with `adapt`.
"""

from __future__ import annotations

import dataclasses
import datetime
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from hcp_bench.algorithms import Algorithm, construct, get_algorithm
from hcp_bench.algorithms.protocol import recorded_config
from hcp_bench.files import read_json
from hcp_bench.runner.checkpoints import counted, recorded_count, save_checkpoint, train_chunk
from hcp_bench.runner.evaluation import check_evaluation, evaluate_pool
from hcp_bench.runner.invocation import recorded_command
from hcp_bench.runner.plan import (
    VALIDATION_HOPPER_STEPS,
    CannotRun,
    resolve_device,
    test_pools_named,
    training_env_factory,
)
from hcp_bench.runner.rundir import (
    FINETUNE,
    check_same_robots,
    file_sha256,
    git_commit,
    info_of,
    pool_file_name,
    read_progress,
    tested_checkpoint,
    write_json,
    write_progress,
)

ARMS = ("pretrained", "scratch")
FIELDS = ("episodes", "steps", "wall_seconds", "score", "metric")
PLAN_NEEDS = frozenset({"algorithm", "split", "pool", "schedule", "start"})
"""What `finetune.json` must hold (read back to go on, and to plot)."""
SCORE_SEED = 2_000_000
"""First reset seed of a fine-tuning score (validation starts at 1,000,000, the test at 0)."""


@dataclass(frozen=True, kw_only=True)
class FinetuneRequest:
    """One `hcp-bench finetune`: which run, on which pool, for how long, scored how often."""

    run: Path
    pool: str
    unit: str = "episodes"
    """What `budget` and `every` count: `episodes` or `steps`."""
    budget: int
    every: int | None = None
    """None: a tenth of the budget (ten scored rows per arm)."""
    robots: int | None = None
    """Robots per score; None: the run's validation size."""
    scratch: bool = True
    """Also train the from-scratch arm."""
    device: str = "auto"

    @property
    def directory(self) -> Path:
        return finetune_directory(self.run, self.pool)


def finetune_directory(run: str | Path, pool: str) -> Path:
    """Where the fine-tuning of `run` on `pool` lives: `RUN/finetune/POOL/`."""
    return Path(run) / FINETUNE / pool_file_name(pool)


def finetune(request: FinetuneRequest, report: Callable[[str], None] = print) -> Path:
    """Runs (or continues) both arms of `request`; the finetuning directory."""
    return run_finetune(prepare_finetune(request), report)


@dataclass(frozen=True)
class FinetunePlan:
    """A checked fine-tuning request, its `finetune.json` written: what `run_finetune` trains."""

    request: FinetuneRequest
    info: dict
    """The source run's `run.json`."""
    algorithm_class: type[Algorithm]
    factory: Any
    device: str
    schedule: dict
    start: dict
    """The source run's episodes and steps when fine-tuning began."""
    pretrained: Algorithm | None
    """The source run's policy on the new pool, if loaded while checking."""
    arms: dict[str, Algorithm]
    """The arms that had begun (`ARM/checkpoint.pt`), loaded while checking."""


def prepare_finetune(request: FinetuneRequest) -> FinetunePlan:
    """Checks `request` against its source run and writes `finetune.json` on the first call: a
    ValueError, FileNotFoundError or CannotRun for a request that cannot run (the command line
    reports these as the user's; what `run_finetune` raises is not)."""
    info = info_of(Path(request.run))
    check_same_robots(info, request.run)
    if request.unit not in ("episodes", "steps") or request.budget < 1:
        raise ValueError(f"finetune: expected a budget of at least 1 episode or step, got {request.budget}")
    (pool,) = test_pools_named(info["split"], [request.pool])  # a ValueError for a pool it does not test
    request = dataclasses.replace(request, pool=pool)  # `held-out` named: the split's held-out pool
    algorithm_class = get_algorithm(info["algorithm"])
    if not algorithm_class.learns:
        raise ValueError(f"{info['algorithm']} does not learn: there is nothing to fine-tune")
    checkpoint = tested_checkpoint(request.run)  # best.pt where the run tests its best validation's policy
    if not checkpoint.is_file():
        raise FileNotFoundError(f"{request.run} has no {checkpoint.name} to fine-tune")
    every = request.every if request.every is not None else max(1, request.budget // 10)
    robots = request.robots if request.robots is not None else int(info.get("protocol", {}).get("val_robots", 50))
    if every < 1 or robots < 1:
        raise ValueError("finetune: --eval-every and --robots must be at least 1")
    check_evaluation(info["split"], pool, 1, robots)  # before anything is written: a pool too small
    factory = training_env_factory(algorithm_class, info["split"], info["task"], request.pool)
    device = resolve_device(request.device)
    schedule = {"unit": request.unit, "budget": request.budget, "every": every, "robots": robots}
    directory = request.directory
    arms = {  # loaded here to refuse a broken one as the user's, before anything is written
        arm: _load_onto_pool(algorithm_class, directory / arm / "checkpoint.pt", factory, device)
        for arm in ARMS[: 2 if request.scratch else 1]
        if (directory / arm / "checkpoint.pt").is_file()
    }
    for arm in ARMS:  # read here to refuse a broken file as the user's: the arm reads them to go on
        read_progress(directory / arm)
        recorded_count(directory / arm)
    pretrained = None
    if not (directory / "finetune.json").exists():  # loaded here to refuse before anything is written
        pretrained = _load_onto_pool(algorithm_class, checkpoint, factory, device)
    plan = _plan(directory, info, request, schedule, pretrained)
    begun = "pretrained" in arms  # it goes on from its own checkpoint, else from the run's
    if pretrained is None and not begun and plan.get("checkpoint_sha256") not in (None, file_sha256(checkpoint)):
        raise ValueError(  # its arm would load a later policy against the counts it started from
            f"{request.run}'s checkpoint has changed since {directory} began (the run went on): "
            "remove that folder to fine-tune the run as it is now"
        )
    return FinetunePlan(request, info, algorithm_class, factory, device, schedule, plan["start"], pretrained, arms)


def run_finetune(plan: FinetunePlan, report: Callable[[str], None] = print) -> Path:
    """Trains the arms of a prepared fine-tuning; the finetuning directory."""
    request, info, algorithm_class = plan.request, plan.info, plan.algorithm_class
    factory, device = plan.factory, plan.device

    def score(algorithm: Algorithm):
        return evaluate_pool(
            algorithm,
            info["split"],
            request.pool,
            info["task"],
            trials=1,
            robots=plan.schedule["robots"],
            seed=SCORE_SEED,
            hopper_steps=VALIDATION_HOPPER_STEPS,
        )

    def fresh() -> Algorithm:  # the run's config as it ran (a field added since as FIELDS_ADDED says)
        config = recorded_config(algorithm_class, info["config"], Path(request.run) / "run.json")
        return construct(algorithm_class, config, factory, seed=int(info["seed"]), device=device)

    for arm in ARMS[: 2 if request.scratch else 1]:
        arm_directory = request.directory / arm
        start = plan.start if arm == "pretrained" else {"episodes": 0, "steps": 0}
        if arm in plan.arms:
            algorithm = plan.arms.pop(arm)  # not kept once its arm is done
        elif arm == "pretrained":
            checkpoint = tested_checkpoint(request.run)
            algorithm = plan.pretrained or _load_onto_pool(algorithm_class, checkpoint, factory, device)
        else:
            algorithm = fresh()
        _train_arm(algorithm, arm, arm_directory, start, plan.schedule, score, report)
    return request.directory


def _load_onto_pool(algorithm_class: type[Algorithm], checkpoint: Path, factory, device: str) -> Algorithm:
    """The algorithm saved at `checkpoint`, its envs drawing from the new pool."""
    try:
        return algorithm_class.load(checkpoint, factory, device=device)
    except ValueError as error:
        if "training robots" in str(error):  # HCP-I: a learned vector per training robot
            raise CannotRun(
                f"{algorithm_class.name} keeps a vector per training robot and cannot train on new ones "
                "as it is; fit new robots with its adapt(robots, episodes, mode)"
            ) from error
        raise


def _plan(directory: Path, info: dict, request: FinetuneRequest, schedule: dict, pretrained: Algorithm | None) -> dict:
    """`finetune.json`: written on the first call, and the same schedule required of every later one."""
    path = directory / "finetune.json"
    if path.exists():
        plan = read_json(path, PLAN_NEEDS)
        if plan["schedule"] != schedule:
            raise ValueError(
                f"{directory} was started with {plan['schedule']}, not {schedule}: "
                "continue it with the same budget and schedule, or remove it"
            )
        return plan
    checkpoint = tested_checkpoint(request.run)
    plan = {
        "run": str(request.run),
        "algorithm": info["algorithm"],
        "split": info["split"],
        "task": info["task"],
        "pool": request.pool,
        "seed": info["seed"],
        "schedule": schedule,
        "start": {unit: counted(pretrained, unit) or 0 for unit in ("episodes", "steps")},
        "checkpoint": checkpoint.name,
        "checkpoint_sha256": file_sha256(checkpoint),
        "score_seed": SCORE_SEED,
        "git_commit": git_commit(),
        "command": recorded_command(),
        "started_at": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
    }
    write_json(path, plan)
    return plan


def _train_arm(algorithm: Algorithm, arm: str, directory: Path, start: dict, schedule: dict, score, report) -> None:
    """Trains one arm to the budget from its last row, scoring and saving at every row."""
    unit, budget, every = schedule["unit"], schedule["budget"], schedule["every"]

    def since_start(name: str, fallback: int | str) -> int | str:
        value = counted(algorithm, name)
        return value - start[name] if value is not None else fallback

    limit = since_start(unit, recorded_count(directory).get(unit, budget))  # the checkpoint's count
    rows = [row for row in read_progress(directory) if int(row[unit]) <= limit]
    done = int(rows[-1][unit]) if rows else 0
    started = time.perf_counter() - (float(rows[-1]["wall_seconds"]) if rows else 0.0)
    if rows and done >= budget:
        report(f"{arm}: finished ({done} {unit})")
        return
    while not rows or done < budget:
        if rows:  # the first row scores the arm before it trains
            done = train_chunk(algorithm, unit, min(every, budget - done), done + start[unit]) - start[unit]
        result = score(algorithm)
        other = "steps" if unit == "episodes" else "episodes"
        rows.append(
            {
                unit: done,
                other: since_start(other, ""),  # blank: a plug-in that counts the budget's unit only
                "wall_seconds": f"{time.perf_counter() - started:.1f}",
                "score": f"{result.mean:.6g}",
                "metric": result.metric,
            }
        )
        write_progress(directory, rows, FIELDS)
        save_checkpoint(algorithm, directory, unit, done)  # after the row, as in `hcp-bench run`
        value = f"{100 * result.mean:.1f} %" if result.metric == "success" else f"{result.mean:.1f}"
        report(f"{arm}: {unit} {done}/{budget}  {result.pool} {result.metric} {value}")


__all__ = ["ARMS", "FinetunePlan", "FinetuneRequest", "finetune", "prepare_finetune", "run_finetune"]
