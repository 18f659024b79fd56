"""The final test's pools side by side in worker processes (`hcp-bench run --test-workers N`).

A reacher split's final test is nine pools of 10 trials x 100 robots, an hour or more on one
core after the training. A pool's result depends only on the policy tested, the pool's robots
and the protocol's seeds, not on which pools were tested before it, so pools can be tested
side by side: each worker loads the checkpoint the final test tests (`tested_checkpoint`) and
writes its pool to the run's `tested/` folder, as the run's own process would. The run then
reads each file back through `stored_result`, which accepts it only where it names the policy
the run tests (its episodes and steps and the protocol's sizes), and tests any pool left
itself. A worker's error stops the test with its traceback; the pools finished stay in
`tested/` for the resume.
"""

from __future__ import annotations

import multiprocessing
import os
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

from hcp_bench.runner.sweep import exit_with_parent, stop_pool
from hcp_bench.runner.train import RunRequest


def final_test_in_workers(
    directory: Path,
    request: RunRequest,
    task: str,
    pools: Sequence[str],
    workers: int,
    report: Callable[[str], None] = print,
) -> None:
    """Tests `pools` of the run in `directory` in up to `workers` spawned processes, a line as
    each pool is done."""
    count = min(workers, len(pools))
    report(f"testing {len(pools)} pools in {count} processes: {', '.join(pools)}")
    started = time.perf_counter()
    executor = ProcessPoolExecutor(
        max_workers=count,
        mp_context=multiprocessing.get_context("spawn"),  # nothing of this process's simulators or threads
        initializer=exit_with_parent,
        initargs=(os.getpid(),),
    )
    try:
        futures = {executor.submit(_final_test_of, directory, request, task, pool): pool for pool in pools}
        for done, future in enumerate(as_completed(futures), start=1):
            future.result()  # a worker's error is the run's, with its traceback
            left = (time.perf_counter() - started) / done * (len(pools) - done)
            report(f"{futures[future]}: tested ({done}/{len(pools)} pools), about {left / 60:.1f} min left")
    except BaseException:  # Ctrl-C or a worker's error: the pools done are kept in tested/
        stop_pool(executor)
        raise
    executor.shutdown(wait=True)


def _final_test_of(directory: Path, request: RunRequest, task: str, pool: str) -> None:
    """In a worker: one pool's final test, written to the run's `tested/`."""
    from hcp_bench.runner.train import load_run, tested

    algorithm, _ = load_run(directory, device=request.device, tested=True)
    try:
        tested(algorithm, request, task, pool, None, report=lambda line: None, directory=directory)
    finally:
        if hasattr(algorithm, "close"):  # PPO's actor processes
            algorithm.close()
