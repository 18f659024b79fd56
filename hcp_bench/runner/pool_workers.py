"""Test pools side by side in worker processes: `hcp-bench run --test-workers N` and
`hcp-bench eval --workers N`.

A reacher split's final test is nine pools of 10 trials x 100 robots, an hour or more on one
core. A pool's result depends only on the policy tested, the pool's robots and the protocol's
seeds, not on which pools were tested before it (a learned policy acts deterministically; the
rows that learn nothing draw from a fresh generator per env), so pools can be tested side by
side. Each worker builds the policy once, when it starts: a run's tested checkpoint
(`load_run(tested=True)`), or the untrained algorithm as `eval --algo` builds it.

In a run, each worker writes its pools to the run's `tested/` folder, as the run's own process
would; the run reads each file back through `stored_result`, which accepts it only where it
names the policy the run tests (its episodes and steps and the protocol's sizes), and tests
any pool left itself. A worker's error stops the test with its traceback; the pools finished
stay in `tested/` for the resume.
"""

from __future__ import annotations

import functools
import multiprocessing
import os
import sys
import time
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Any

from hcp_bench.runner.checkpoints import counts_of
from hcp_bench.runner.final_test import tested
from hcp_bench.runner.plan import RunRequest
from hcp_bench.runner.processes import exit_with_parent, stop_pool
from hcp_bench.runner.rundir import RunLog, load_run

_policy = None
"""In a worker: the policy it tests, built when it started."""


def _start_worker(parent: int, build: Callable[[], Any]) -> None:
    global _policy
    exit_with_parent(parent)
    _policy = build()


def in_workers(
    build: Callable[[], Any],
    work: Callable[[Any, str], Any],
    pools: Sequence[str],
    workers: int,
    report: Callable[[str], None] = print,
) -> Iterator[tuple[str, Any]]:
    """(pool, `work(policy, pool)`) as each pool is done, in up to `workers` spawned processes
    that each build the policy with `build()` (both picklable); a line as each is done."""
    count = min(workers, len(pools))
    report(f"testing {len(pools)} pools in {count} processes, a line as each is done: {', '.join(pools)}")
    started = time.perf_counter()
    executor = ProcessPoolExecutor(
        max_workers=count,
        mp_context=multiprocessing.get_context("spawn"),  # nothing of this process's simulators or threads
        initializer=_start_worker,
        initargs=(os.getpid(), build),
    )
    try:
        futures = {executor.submit(_with_policy, work, pool): pool for pool in pools}
        for done, future in enumerate(as_completed(futures), start=1):
            value = future.result()  # a worker's error is the caller's, with its traceback
            left = (time.perf_counter() - started) / done * (len(pools) - done)
            report(f"{futures[future]}: tested ({done}/{len(pools)} pools), about {left / 60:.1f} min left")
            yield futures[future], value
    except BaseException:  # Ctrl-C, a worker's error, or the caller stopped reading
        stop_pool(executor)
        raise
    executor.shutdown(wait=True)


def _with_policy(work: Callable[[Any, str], Any], pool: str) -> Any:
    return work(_policy, pool)


def final_test_in_workers(
    directory: Path,
    request: RunRequest,
    task: str,
    pools: Sequence[str],
    workers: int,
    report: Callable[[str], None] = print,
) -> None:
    """Tests `pools` of the run in `directory` in up to `workers` processes, each writing its
    pools to the run's `tested/`."""
    build = functools.partial(tested_policy_of, directory, request.device)
    work = functools.partial(_final_test_of, directory, request, task, _worker_report(report))
    for _ in in_workers(build, work, pools, workers, report):
        pass


def _final_test_of(directory: Path, request: RunRequest, task: str, report, policy, pool: str) -> None:
    tested(policy, request, task, pool, None, report=report, directory=directory)  # a line a minute


def _worker_report(report: Callable[[str], None]) -> Callable[[str], None]:
    """What a worker reports its pool's minute lines with: a sweep's run log (`RunLog`), which
    it appends to as the run does; anything else (print, a list's append, a logger) would act
    in the worker's own copy, so the worker prints, flushed at each line."""
    return report if isinstance(report, RunLog) else functools.partial(print, flush=True)


def evaluate_in_workers(
    build: Callable[[], Any],
    split: str,
    pools: Sequence[str],
    task: str,
    workers: int,
    report: Callable[[str], None] = print,
    episode_lines: bool = False,
    **evaluation: Any,
) -> tuple[list[Any], list[dict[str, int]]]:
    """`evaluate_pool` of each pool (in the order of `pools`) with the algorithm `build()`
    returns, in up to `workers` processes; with the counts (`counts_of`) of the policy each
    pool was tested with, which differ only where a checkpoint was replaced meanwhile.
    With `episode_lines`, each worker prints its pool's `episode_line`s on stderr."""
    from hcp_bench.runner.evaluation import PoolResult

    work = functools.partial(_evaluation_of, split, task, episode_lines, evaluation)
    done = dict(in_workers(build, work, pools, workers, report))
    return [PoolResult.from_dict(done[pool][0]) for pool in pools], [done[pool][1] for pool in pools]


def _evaluation_of(
    split: str, task: str, episode_lines: bool, evaluation: dict[str, Any], policy, pool: str
) -> tuple[dict, dict]:
    from hcp_bench.runner.evaluation import evaluate_pool

    progress = functools.partial(episode_line, pool) if episode_lines else None
    return evaluate_pool(policy, split, pool, task, progress=progress, **evaluation).to_dict(), counts_of(policy)


def episode_line(pool: str, done: int, total: int) -> None:
    """`evaluate_pool`'s progress as plain lines on stderr: one every 100 episodes and at the end."""
    if done % 100 == 0 or done == total:
        print(f"  {pool}: {done}/{total} episodes", file=sys.stderr, flush=True)


def tested_policy_of(directory: str | Path, device: str = "auto"):
    """The policy a run's final test tests."""
    return load_run(directory, device=device, tested=True)[0]
