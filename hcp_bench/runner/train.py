"""`hcp-bench run`: train a registered algorithm on a split's training pool, validate it as it
goes, test it with the paper's protocol at the end, and resume it when it was interrupted.

What a run is comes from `hcp_bench.runner.plan` (`RunRequest` -> `plan_run` -> `RunPlan`);
what its directory holds, and how each file is read and written, from
`hcp_bench.runner.rundir`; its checkpoints from `hcp_bench.runner.checkpoints`; the test of
each pool from `hcp_bench.runner.final_test`. This module is the loop that ties them:
`run_training` begins a run, `resume` (`reopen`, then `continue_run`) goes on with one.

Every file is written atomically, by one process at a time (`holding_run`: a second one is
refused). `resume(directory)` continues from the checkpoint. Each row is written before the
checkpoint it describes, so a run killed between the two writes leaves a row ahead of the
checkpoint; resume drops it and writes it again, and no row is lost. Resume tells how far the
checkpoint is from the algorithm's own `episodes`/`steps` counters; for a plug-in without
them, `checkpoint-count.json` records the count of each checkpoint with its SHA-256 (a
checkpoint newer than that record is the last row's).
"""

from __future__ import annotations

import dataclasses
import datetime
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hcp_bench.algorithms import Algorithm, Progress, UnsupportedEnv, construct
from hcp_bench.runner.checkpoints import (
    best_row,
    check_best,
    counts_of,
    keep_best,
    load_best,
    recorded_count,
    save_checkpoint,
    train_chunk,
)
from hcp_bench.runner.final_test import read_tested, stored_result, tested
from hcp_bench.runner.plan import (
    PROTOCOLS,  # noqa: F401 (importable from here, as below)
    VALIDATION_HOPPER_STEPS,
    VALIDATION_SEED,
    CannotRun,
    RunPlan,
    RunRequest,
    plan_run,
    resolve_device,
    split_task,  # noqa: F401 (importable from here, as below)
    training_env_factory,
    zero_shot_column,
)
from hcp_bench.runner.reporting import counts_text, plain_line_due, score_text
from hcp_bench.runner.rundir import (
    BEST_CHECKPOINT,
    CHECKPOINT,
    CHECKPOINT_COUNT,
    EVALUATION,
    PROGRESS,
    RUN_INFO,
    TESTED,
    RunBusy,
    RunExists,
    check_same_robots,
    files_now,
    git_commit,  # noqa: F401 (importable from here, as below)
    holding_run,
    info_of,
    load_run,
    provenance,
    read_progress,
    record_resume,
    remove_stale_writes,
    request_of,
    run_config,
    write_json,
    write_progress,
)
from hcp_bench.runner.rundir import machine_text as _machine  # noqa: F401 (importable from here, as below)

# `PROTOCOLS`, `split_task`, `git_commit` and `_machine` are importable from here as before the
# run directory had modules of its own, for callers outside the runner (hcp_bench/definition.py,
# benchmarks/train_speed.py, tests/baselines, tests/algorithms, tests/test_plugin_example.py);
# new code imports them from `plan` and `rundir`.


class RunStopped(Exception):
    """A run stopped by its caller (`RunEvents.stop`) at a checkpoint or between two pools of
    its final test, everything written: `resume` goes on from there."""


@dataclass(frozen=True)
class RunEvents:
    """What a caller that drives runs (the campaign) hears of one, and how it stops it."""

    after_checkpoint: Callable[[Path, dict[str, int]], None] | None = None
    """Called with the directory and the counts after each checkpoint is written."""
    after_pool: Callable[[Path, str], None] | None = None
    """Called with the directory and the pool after each pool of the final test is kept."""
    stop: Callable[[], bool] | None = None
    """Asked after each checkpoint and before each pool of the final test: True stops the run
    there (`RunStopped`)."""

    def should_stop(self) -> bool:
        return self.stop is not None and bool(self.stop())


NO_EVENTS = RunEvents()


def run_training(
    run: RunRequest | RunPlan, report: Callable[[str], None] = print, bar: bool = False, events: RunEvents = NO_EVENTS
) -> Path:
    """Trains, validates and tests as the request (or its plan) says; the run directory.

    `report` gets a line per validation and per tested pool; `bar` adds a progress bar (tqdm)
    of episodes or steps with the recent success or return and the time left; `events`, the
    caller's hooks and its stop (a `RunStopped` where it stops the run)."""
    plan = run if isinstance(run, RunPlan) else plan_run(run)
    request = plan.request
    directory = request.directory
    if (directory / RUN_INFO).exists():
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
        if (directory / RUN_INFO).exists():  # another process began it meanwhile
            raise RunBusy(f"{directory} was begun by another process meanwhile; resume it with --resume {directory}")
        remove_stale_writes(directory)  # a kill while run.json was first written left them
        write_json(directory / RUN_INFO, provenance(plan, device))
        return _continue(algorithm, plan, directory, [], report, bar, events)


def resume(
    directory: str | Path,
    report: Callable[[str], None] = print,
    bar: bool = False,
    test_workers: int = 1,
    events: RunEvents = NO_EVENTS,
) -> Path:
    """Continues the run in `directory` from its last checkpoint to its budget, then tests it
    (its pools in `test_workers` processes).

    A run killed before its first checkpoint starts again from the beginning; one whose
    checkpoint is gone after it (`reopen`) is refused."""
    return continue_run(reopen(directory, test_workers=test_workers), report, bar, events)


@dataclass(frozen=True)
class Reopened:
    """A run directory read back and its algorithm loaded, ready to continue (`continue_run`)."""

    algorithm: Algorithm
    plan: RunPlan
    directory: Path
    rows: list[dict]
    """`progress.csv`'s rows up to the checkpoint."""
    files: tuple | None = None
    """The run's files as they were read (`files_now`): another process that wrote them since
    makes `continue_run` refuse to go on from what it read."""


def reopen(directory: str | Path, device: str | None = None, test_workers: int = 1) -> Reopened:
    """Reads the run in `directory` and loads its checkpoint, writing nothing: a ValueError or
    FileNotFoundError for a missing or broken run directory, a RunExists for a finished
    run (the command line reports these as the user's; what `continue_run` raises is not).

    Without `checkpoint.pt`, a run that learns starts again from the beginning only where it
    was killed before its first checkpoint (`progress.csv` holds at most the first row, which
    is written before it); one that got further has lost its checkpoint, and going on from
    episode 0 would train over its curve: a FileNotFoundError names what is missing."""
    directory = Path(directory)
    files = files_now(directory)
    info = info_of(directory)
    check_same_robots(info, directory)
    request = dataclasses.replace(request_of(info, directory), test_workers=test_workers)
    if device is not None:  # where it runs now, not what it is: a CUDA run may go on on a CPU
        request = dataclasses.replace(request, device=device)
    if (directory / EVALUATION).exists():  # before the plan: a finished run need not fit today's presets
        raise RunExists(f"{directory} has finished (its evaluation.json is written); nothing to resume")
    plan = plan_run(request)
    for kept in sorted((directory / TESTED).glob("*.json")):  # a broken one would stop the final test
        read_tested(kept)
    if plan.algorithm_class.learns and not (directory / CHECKPOINT).exists():
        _check_not_past_a_checkpoint(directory, plan)
    if (directory / CHECKPOINT).exists() or not plan.algorithm_class.learns:
        algorithm, _ = load_run(directory, device=plan.request.device)
    else:
        factory = training_env_factory(plan.algorithm_class, plan.request.split, plan.task)
        device = resolve_device(plan.request.device)
        config = run_config(plan.algorithm_class, info, directory)  # as it was made, not as today's preset
        config = plan.config if config is None else config
        algorithm = construct(plan.algorithm_class, config, factory, seed=plan.request.seed, device=device)
    counts = counts_of(algorithm) or recorded_count(directory)
    fields = plan.sizes.progress_fields()
    rows = [row for row in read_progress(directory, fields) if all(int(row[k]) <= v for k, v in counts.items())]
    if plan.algorithm_class.learns and not (directory / CHECKPOINT).exists():
        rows = []  # killed before its first checkpoint: it starts again, and so does its curve
    if plan.sizes.test_policy == "best-val":
        check_best(directory, rows)
    return Reopened(algorithm, plan, directory, rows, files)


def _check_not_past_a_checkpoint(directory: Path, plan: RunPlan) -> None:
    """A FileNotFoundError where the run in `directory`, which has no `checkpoint.pt`, shows it
    had one: more than the first row in `progress.csv`, a `checkpoint-count.json`, a best
    validation's checkpoint, or pools of its final test kept."""
    rows = read_progress(directory, plan.sizes.progress_fields())
    signs = [f"{PROGRESS} has {len(rows)} rows"] if len(rows) > 1 else []
    signs += [f"{name} is there" for name in (CHECKPOINT_COUNT, BEST_CHECKPOINT) if (directory / name).exists()]
    signs += [f"{TESTED}/ holds pools of its final test"] if any((directory / TESTED).glob("*.json")) else []
    if signs:
        raise FileNotFoundError(
            f"{directory / CHECKPOINT} is missing, though the run got past its first checkpoint ({', '.join(signs)}): "
            f"it cannot go on from there; restore {CHECKPOINT}, or remove {directory} to start over"
        )


def continue_run(
    run: Reopened, report: Callable[[str], None] = print, bar: bool = False, events: RunEvents = NO_EVENTS
) -> Path:
    """Trains a reopened run on to its budget and tests it; its directory."""
    counts = counts_of(run.algorithm)
    with holding_run(run.directory):
        changed = run.files is not None and files_now(run.directory) != run.files
        if changed or (run.directory / EVALUATION).exists():
            raise RunBusy(f"{run.directory} was written by another process since it was read: resume it again")
        remove_stale_writes(run.directory)
        # the curve agrees with the checkpoint from here on
        write_progress(run.directory, run.rows, run.plan.sizes.progress_fields())
        if run.plan.sizes.test_policy == "best-val" and run.rows:
            keep_best(run.algorithm, run.directory, run.rows)  # a kill may have come before it
        record_resume(run.directory, counts, run.plan.request.device)
        report(f"resuming {run.directory} {_resumed_at(run.algorithm, counts)}")
        return _continue(run.algorithm, run.plan, run.directory, run.rows, report, bar, events)


def _resumed_at(algorithm: Algorithm, counts: dict[str, int]) -> str:
    """Where a resumed run goes on from, in words: its counts, or its final test for a
    reference row, which trains nothing."""
    if not algorithm.learns:
        return "at its final test (it trains nothing)"
    if not counts:
        return "at its last checkpoint (the algorithm keeps no count of episodes or steps)"
    return f"at {counts_text(counts)}"


def _continue(
    algorithm: Algorithm, plan: RunPlan, directory: Path, rows: list[dict], report, bar: bool, events: RunEvents
) -> Path:
    """Trains `algorithm` from `rows` on to the plan's budget, a row and a checkpoint every
    `every` episodes (or steps), then runs the final test (`_final_test`); the directory."""
    from tqdm import tqdm

    from hcp_bench.runner.evaluation import evaluate_pool

    request, sizes, budget = plan.request, plan.sizes, plan.budget
    by_steps = budget.steps is not None
    target = budget.steps if by_steps else budget.episodes
    every = sizes.every_steps if by_steps else sizes.every_episodes
    elapsed = float(rows[-1]["wall_seconds"]) if rows else 0.0
    started = time.perf_counter() - elapsed

    unit = "steps" if by_steps else "episodes"
    done = counts_of(algorithm).get(unit)
    done = done if done is not None else (int(rows[-1][unit]) if rows else 0)
    initial_done = done
    progress_bar = tqdm(total=target, initial=done, unit=unit[:-1], disable=not bar, dynamic_ncols=True)
    if bar:
        report = progress_bar.write  # lines above the bar
    recent: list[float] = []
    line_due = plain_line_due()
    reported: dict[str, int] = {}  # the last progress's counts

    def trained(of: str) -> int | None:
        """Episodes or steps trained so far: the algorithm's own count, else the budget's (`done`)
        or its last progress's; None where a plug-in keeps neither (not 0: it did train)."""
        own = counts_of(algorithm).get(of)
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

    checkpointed = (directory / CHECKPOINT).exists()  # at `done`, where the run resumes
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
        if events.after_checkpoint is not None:
            events.after_checkpoint(directory, counts_of(algorithm) or {unit: done})
        left = wall / max(done, 1) * max(target - done, 0)
        zero_shot_text = "".join(f"  {r.pool} {score_text(r)}" for r in zero_shot)
        best = f" (best so far: {BEST_CHECKPOINT})" if best_kept and best_row(rows) == len(rows) - 1 else ""
        report(
            f"{unit} {done}/{target}  val {validation.metric} {score_text(validation)}{best}{zero_shot_text}  "
            f"{wall / 60:.1f} min, about {left / 60:.1f} min left"
        )
        if done < target and events.should_stop():
            progress_bar.close()
            raise RunStopped(f"{directory} stopped at {unit} {done} of {target}, its checkpoint written")
    progress_bar.close()
    if not checkpointed:  # a reference row, which trains nothing
        save_checkpoint(algorithm, directory, unit, done)
    policy = algorithm  # the one the final test tests
    if sizes.test_policy == "best-val" and algorithm.learns:
        check_best(directory, rows, last_may_lag=False)  # best.pt is the best row's checkpoint
        if hasattr(algorithm, "close"):  # PPO's actor processes: the trained policy acts no more
            algorithm.close()
        policy = load_best(plan, directory)
        report(f"testing the best validation's policy ({BEST_CHECKPOINT}: {counts_text(counts_of(policy))})")
    trained_here = done > initial_done  # a stop goes between two steps of work, never before the first
    tests = _final_test(policy, plan, directory, report, bar, events, trained_here)
    results = [result for result, _ in tests]
    training_seconds = float(rows[-1]["wall_seconds"]) if rows else 0.0
    write_json(
        directory / EVALUATION,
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


def _final_test(
    policy: Algorithm, plan: RunPlan, directory: Path, report, bar: bool, events: RunEvents, worked: bool
) -> list:
    """(PoolResult, reused) of every test pool of the plan's split, in its order: each kept from
    before (`stored_result`), else tested in the request's `test_workers` processes or here.
    `events.stop` is asked before each pool once this process has done some work (`worked`:
    it trained), so that a run stopped again at once still tests a pool each time."""
    request, task, pools = plan.request, plan.task, plan.test_pools
    stored = {pool: stored_result(policy, request, task, pool, directory) for pool in pools}
    to_run = [pool for pool in pools if stored[pool] is None]  # for the time left
    in_workers = set()
    if request.test_workers > 1 and len(to_run) > 1:
        from hcp_bench.runner.pool_workers import final_test_in_workers

        final_test_in_workers(directory, request, task, to_run, request.test_workers, report)
        stored = {pool: stored[pool] or stored_result(policy, request, task, pool, directory) for pool in pools}
        in_workers = {pool for pool in to_run if stored[pool] is not None}
        for pool in (pool for pool in to_run if pool not in in_workers):
            report(f"{pool}: no result of its worker names the policy tested here; testing it here")
    results = []
    for pool in pools:
        # a pool with no result yet is looked up again: a sweep's other run may have tested it since
        kept = stored[pool] or stored_result(policy, request, task, pool, directory)
        if kept is None and worked and events.should_stop():
            raise RunStopped(f"{directory} stopped before testing {pool}, {len(results)} of {len(pools)} pools kept")
        quiet = (lambda line: None) if pool in in_workers else report  # its worker's line said it
        results.append(tested(policy, request, task, pool, kept, quiet, directory, bar, _after(pool, to_run)))
        if kept is None:
            worked = True
            if events.after_pool is not None:
                events.after_pool(directory, pool)
    return results


def _after(pool: str, to_run: list[str]) -> int:
    """How many of the pools still to run come after `pool` (the time left counts those only)."""
    return len(to_run) - 1 - to_run.index(pool) if pool in to_run else 0


def _blank_if_none(value: int | None) -> int | str:
    return "" if value is None else value
