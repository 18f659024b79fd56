"""A run's final test, one pool at a time: the paper's protocol (`test_trials` trials of
`test_robots` robots, `hcp_bench.runner.evaluation`) on a test pool, kept in the run's
`tested/POOL.json` with the policy it tested, so that a run killed during its final test
(nine pools of a reacher split take hours) resumes with the pools still to test; and, for the
rows that learn nothing, stored in `OUT/.reused-results/` for other splits that test the same
robots (`tested`, `stored_result`).

The trainer (`hcp_bench.runner.train`) tests every pool of a split with these, in its own
process or in workers (`hcp_bench.runner.pool_workers`), and writes `evaluation.json`.
"""

from __future__ import annotations

import dataclasses
import json
import time
from pathlib import Path
from typing import Any

from hcp_bench.algorithms import Algorithm
from hcp_bench.files import BrokenFile, read_json, remove_stale_temporaries
from hcp_bench.robots.splits import load_split
from hcp_bench.runner.checkpoints import counts_of
from hcp_bench.runner.plan import RunRequest
from hcp_bench.runner.reporting import plain_line_due
from hcp_bench.runner.rundir import REUSED_RESULTS, TESTED, git_commit, pool_file_name, write_json

STALE_SHARED_SECONDS = 3600.0
"""A temporary this old in `REUSED_RESULTS` is a killed write's (a live one, of a small JSON
file, takes milliseconds): removed before each write there."""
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
    own = own_result_path(directory, pool)
    policy = tested_policy(algorithm, request)
    if stored is not None:
        result, reused, where = stored
        if where == own:
            report(f"{pool}: tested before the interruption ({own})")
            return result, reused
        report(f"{pool}: reused {where} (the same robots, seeds and code)")
        return _kept(own, result, policy, reused=True), True
    key = _reuse_key(algorithm, request, task, pool)
    store = Path(request.out) / REUSED_RESULTS / f"{key}.json" if key else None
    from tqdm import tqdm

    line_due, started = plain_line_due(), time.perf_counter()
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
    return _kept(own, result, policy, reused=False), False


def stored_result(algorithm: Algorithm, request: RunRequest, task: str, pool: str, directory=None):
    """The final test of `pool` as already written, with whether it was reused and the file
    it was read from: the run's own `tested/` file for the policy at hand, else the shared
    result of a reference row (`OUT/.reused-results/`); None where it must be run."""
    from hcp_bench.runner.evaluation import PoolResult

    own = own_result_path(directory, pool)
    if own is not None and own.is_file():
        before, result = read_tested(own)
        if before["policy"] == tested_policy(algorithm, request):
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


def own_result_path(directory, pool: str) -> Path | None:
    """Where the run in `directory` keeps its final test of `pool` (`tested/POOL.json`); None
    for a test outside a run directory."""
    return Path(directory) / TESTED / f"{pool_file_name(pool)}.json" if directory is not None else None


def tested_policy(algorithm: Algorithm, request: RunRequest) -> dict[str, Any]:
    """What a run's `tested/` file names: the policy's counts and the protocol's size."""
    return {"counts": counts_of(algorithm), "trials": request.sizes.test_trials, "robots": request.sizes.test_robots}


def _kept(path: Path | None, result, policy: dict[str, Any], reused: bool):
    """`result`, written to the run's `tested/` folder first (when it has one)."""
    if path is not None:
        write_json(path, {"policy": policy, "reused": reused, "result": result.to_dict()})
    return result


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
