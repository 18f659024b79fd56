"""`hcp-bench sweep`: every (algorithm, split, seed) as a resumable run, on this machine or on Ray.

Each combination is one `RunRequest`; its run directory is `OUT/ALGO-SPLIT-seedN/` as for
`hcp-bench run`. A run that has finished (its `evaluation.json` exists) is skipped, one that
was interrupted is resumed from its checkpoint, and a run that fails is tried again from its
checkpoint (`retries` times), not from scratch. When every run is done the leaderboards are
built from `OUT`.

Backends:
- `local`: a pool of `workers` processes on this machine (spawned, one torch thread each; a
  worker that dies costs the runs then running an attempt, and a new pool takes the runs left);
- `ray`: each run is a Ray task (`num_cpus=1`, retried by Ray on failure) on the cluster at
  `address` (`ray start --head` on one machine, `ray start --address HEAD:6379` on the others),
  or on a local Ray instance when no address is given (its workers at normal priority: Ray's
  default niceness of 15 let any other load starve them 15-fold here; start a cluster's nodes
  with `RAY_worker_niceness=0 ray start ...` for the same). The run directories must be on
  storage that every node sees (a shared file system), or the sweep runs on one node.
"""

from __future__ import annotations

import os
import traceback
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from hcp_bench.algorithms import Budget
from hcp_bench.runner.invocation import recorded_command, recording
from hcp_bench.runner.plan import PROTOCOLS, RunRequest, plan_run
from hcp_bench.runner.processes import exit_with_parent, stop_pool
from hcp_bench.runner.rundir import RunLog, info_of, request_of

BACKENDS = ("local", "ray")


def parse_seeds(text: str) -> list[int]:
    """`0-4` -> [0, 1, 2, 3, 4]; `0,2,5` -> [0, 2, 5]; a ValueError for anything else."""
    ranges: list[range] = []
    try:
        for part in text.split(","):
            low, dash, high = part.strip().partition("-")
            first, last = int(low), int(high) if dash else int(low)
            if first < 0 or last < first:
                raise ValueError
            ranges.append(range(first, last + 1))
    except ValueError:
        raise ValueError(f"--seeds {text!r}: expected a range like 0-4 or a list like 0,2,5 of seeds >= 0") from None
    count = sum(len(seeds) for seeds in ranges)  # counted before any list is made: 0-999999999 is a typo
    if count > MAX_SEEDS:
        raise ValueError(f"--seeds {text!r} names {count:,} seeds; a sweep takes at most {MAX_SEEDS:,}")
    seeds = [seed for seeds in ranges for seed in seeds]
    if len(set(seeds)) != len(seeds):
        raise ValueError(f"--seeds {text!r} names a seed twice")
    return seeds


MAX_SEEDS = 1000
"""Seeds one sweep takes: each is a run directory, and a typo (`0-99999`) should not make 100,000."""


def sweep_requests(
    algorithms: Sequence[str],
    splits: Sequence[str],
    seeds: Sequence[int],
    *,
    preset: str = "smoke",
    budget: Budget | None = None,
    out: Path = Path("runs"),
    task: str | None = None,
    zero_shot: Sequence[str] = (),
    test_policy: str | None = None,
    overrides: Sequence[str] = (),
    test_workers: int = 1,
) -> list[RunRequest]:
    """Every combination, checked (unknown algorithm, split, task or preset, a test pool a
    split lacks, a `--set` field an algorithm lacks: a ValueError). `zero_shot` pools are
    scored as each run trains (`held-out`: each split's own held-out pool); `test_policy`
    (None: the preset's) is what each run's final test tests; `overrides` are every run's `--set`;
    each run tests its final test's pools in `test_workers` processes (`pool_workers`)."""
    for kind, names in (("algorithm", algorithms), ("split", splits)):
        repeated = sorted({name for name in names if list(names).count(name) > 1})
        if repeated:  # two workers would share one run directory
            raise ValueError(f"{kind} {', '.join(repeated)} named twice: name each once")
    out = Path(out).absolute()  # a Ray worker's working directory is not the driver's
    protocol = None  # an unknown preset: plan_run names it
    if preset in PROTOCOLS:
        protocol = PROTOCOLS[preset].with_changes(zero_shot_pools=tuple(zero_shot) or None, test_policy=test_policy)
    requests = []
    for algorithm in algorithms:
        for split in splits:
            for seed in seeds:
                request = RunRequest(
                    algorithm=algorithm,
                    split=split,
                    preset=preset,
                    seed=seed,
                    out=out,
                    task=task,
                    protocol=protocol,
                    overrides=tuple(overrides),
                    test_workers=test_workers,
                    **({"budget": budget} if budget is not None else {}),
                )
                planned = plan_run(request).request  # fails here, before anything runs, on a bad name
                check_existing_run(planned)
                requests.append(planned)
    return requests


def check_existing_run(request: RunRequest) -> None:
    """A ValueError where `request`'s directory holds a run asked for differently (another
    preset, budget, `--set` or protocol): a sweep resumes or skips a run as it is, so it must be
    the run asked for."""
    import dataclasses

    if not (request.directory / "run.json").is_file():
        return
    held = request_of(info_of(request.directory), request.directory)  # as a resume reads it
    differ = [f"preset {held.preset} there, {request.preset} asked"] if held.preset != request.preset else []
    if held.overrides != request.overrides:
        differ.append(f"overrides {list(held.overrides)} there, {list(request.overrides)} asked")
    for field, there, here in (("budget", held.budget, request.budget), ("protocol", held.sizes, request.sizes)):
        there, here = dataclasses.asdict(there), dataclasses.asdict(here)  # name the entries that differ
        differ += [f"{field} {key} {there[key]} there, {here[key]} asked" for key in here if there[key] != here[key]]
    if differ:
        shown = "; ".join(differ)
        raise ValueError(f"{request.directory} holds a run made otherwise ({shown}): choose another --out, or move it")


def run_or_resume(request: RunRequest, retries: int = 1) -> dict[str, Any]:
    """Runs, resumes or skips `request`'s run; retried from its checkpoint on failure."""
    from hcp_bench.runner.plan import CannotRun
    from hcp_bench.runner.rundir import RunBusy
    from hcp_bench.runner.train import resume, run_training  # looked up here: a test replaces them

    directory = request.directory
    log = RunLog(directory / "sweep.log")
    for attempt in range(retries + 1):
        try:
            if (directory / "evaluation.json").exists():
                return {"directory": str(directory), "status": "done before"}
            if (directory / "run.json").exists():
                resume(directory, report=log, test_workers=request.test_workers)
            else:
                run_training(request, report=log)
            return {"directory": str(directory), "status": "finished", "attempts": attempt + 1}
        except (CannotRun, RunBusy) as error:  # the algorithm refuses the task, or another process runs it
            log(f"cannot run: {error}")
            return {**failed_outcome(request, f"{type(error).__name__}: {error}"), "retry": False}
        except Exception as error:  # noqa: BLE001 - any failure is retried from the checkpoint, then reported
            log(f"attempt {attempt + 1} failed: {type(error).__name__}: {error}\n{traceback.format_exc()}")
            if attempt == retries:
                return failed_outcome(request, f"{type(error).__name__}: {error}")
    raise AssertionError("unreachable")


def failed_outcome(request: RunRequest, error: str) -> dict[str, Any]:
    """The outcome of a run that failed after its retries, on any backend (with `retry: False`
    where no try could succeed: the algorithm refuses the task)."""
    return {"directory": str(request.directory), "status": "failed", "error": error}


def sweep(
    requests: Sequence[RunRequest],
    *,
    backend: str = "local",
    workers: int = 2,
    address: str | None = None,
    retries: int = 1,
    boards: Path | None = Path("leaderboards"),
    report: Callable[[str], None] = print,
) -> list[dict[str, Any]]:
    """Runs every request on `backend`; each run's outcome, in the requests' order (a run that
    failed after its retries has the status `failed` and its error). The boards are built
    again as each run finishes, so a sweep stopped halfway keeps the rows of its finished runs."""
    from hcp_bench.files import BrokenFile
    from hcp_bench.leaderboard import build
    from hcp_bench.leaderboard.build import DuplicateSeed

    check_sweep_options(
        backend, workers, retries, address=address, out=Path(requests[0].out) if requests else None, boards=boards
    )

    def gathered(outcome: dict[str, Any]) -> None:
        if boards is not None and outcome["status"] == "finished":
            try:
                build(Path(requests[0].out), Path(boards), report, check_floor=False)  # checked at the end
            except (BrokenFile, DuplicateSeed) as error:  # another run's doing: the runs go on, the last build raises
                report(f"leaderboards not built: {error}")

    run = _run_on_ray if backend == "ray" else _run_locally
    outcomes = run(list(requests), workers=workers, address=address, retries=retries, report=report, done=gathered)
    if boards is not None and requests:
        for task, path in sorted(build(Path(requests[0].out), Path(boards), report).items()):
            report(f"leaderboard {task}: {path}")
    return outcomes


def check_sweep_options(
    backend: str,
    workers: int,
    retries: int = 1,
    *,
    address: str | None = None,
    out: Path | None = None,
    boards: Path | None = None,
) -> None:
    """The ValueError `sweep` raises for these arguments, before anything runs: an unknown
    backend, fewer than one worker, negative retries, Ray not installed, `address` without
    `ray` or with nothing answering there, and `out` or `boards` that cannot be folders (a
    sweep would find that out only when its first run finished)."""
    if backend not in BACKENDS:
        raise ValueError(f"backend: expected one of {list(BACKENDS)}, got {backend!r}")
    if workers < 1:
        raise ValueError(f"workers: expected at least 1, got {workers}")
    if retries < 0:
        raise ValueError(f"retries: expected 0 or more, got {retries}")
    for option, folder in (("out", out), ("boards", boards)):
        existing = next((path for path in (folder, *folder.parents) if path.exists()), None) if folder else None
        if existing is not None and not existing.is_dir():  # the folder itself, or one it would be made in
            raise ValueError(f"{option} {folder}: {existing} is a file, not a folder")
    if address and backend != "ray":
        raise ValueError(f"address {address!r} is a Ray cluster's: it needs --backend ray")
    if backend == "ray":
        try:
            import ray  # noqa: F401
        except ImportError:
            raise ValueError("--backend ray needs Ray: pip install 'hcp-bench[ray]'") from None
        if address:
            check_ray_address(address)


RAY_CLIENT_PORT = 10001
"""The port of a `ray://HOST` address without one (Ray Client's default)."""


def check_ray_address(address: str, timeout: float = 10.0) -> None:
    """A ValueError where nothing answers at a Ray cluster's `address` (`HOST:PORT`, as
    `ray start --head --port PORT` printed it, or `ray://HOST[:PORT]`) within `timeout`
    seconds: `ray.init` retries an unreachable head for minutes, printing its own warnings.
    `auto` and `local` are left to Ray."""
    import socket

    if address in ("auto", "local"):
        return
    client = address.startswith("ray://")
    host, colon, port = address.removeprefix("ray://").rpartition(":")
    if not colon and client:
        host, port = port, str(RAY_CLIENT_PORT)
    if not host or not port.isdigit():
        raise ValueError(f"address {address!r}: expected HOST:PORT, ray://HOST[:PORT] or auto")
    try:
        with socket.create_connection((host.strip("[]"), int(port)), timeout=timeout):
            pass
    except OSError as error:
        reason = error.strerror or str(error) or type(error).__name__
        raise ValueError(
            f"address {address}: nothing answers at {host}:{port} ({reason}); is `ray start --head` running there?"
        ) from None


def _run_locally(requests, *, workers, address, retries, report, done) -> list[dict[str, Any]]:
    """Each request in a pool of spawned processes. A worker that dies (killed, out of memory)
    breaks the pool: a new one takes the runs left, and each run that was running on the broken
    pool counts it as a failed attempt (resumed from its checkpoint; `retries` in all). Python
    stops every worker of a broken pool, so with several workers the runs beside the one whose
    worker died count it too."""
    outcomes: list[dict[str, Any]] = [{} for _ in requests]
    breaks = [0] * len(requests)
    left = list(range(len(requests)))
    while left:
        left = _local_pool(requests, left, outcomes, breaks, workers, retries, report, done)
    return outcomes


def _local_pool(requests, indices, outcomes, breaks, workers, retries, report, done) -> list[int]:
    """Runs `indices` on one process pool; those to run again on a new one, if it broke."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed
    from concurrent.futures.process import BrokenProcessPool

    context = multiprocessing.get_context("spawn")
    started = context.SimpleQueue()  # the workers say which runs they begin
    begun: set[int] = set()
    broken: list[int] = []
    pool = ProcessPoolExecutor(
        max_workers=workers, mp_context=context, initializer=_start_worker, initargs=(os.getpid(), started)
    )
    command = recorded_command()
    try:
        futures = {
            pool.submit(_worker_run, index, requests[index], retries - breaks[index], command): index
            for index in indices
        }
        for future in as_completed(futures):  # as each finishes
            while not started.empty():  # read as they come: a full pipe would block the workers
                begun.add(started.get())
            index = futures[future]
            try:
                outcome = future.result()
            except BrokenProcessPool:
                broken.append(index)
                continue
            outcomes[index] = outcome
            done(outcome)
            report(f"{requests[index].directory}: {outcome['status']}")
    except BaseException:  # Ctrl-C or an error here: stop the runs now (they resume from their checkpoints)
        stop_pool(pool)
        raise
    pool.shutdown(wait=True)
    started.close()
    if not broken:
        return []
    if begun.isdisjoint(broken):  # the pool broke before any run began (a worker that could not start)
        charged = broken
    else:  # the runs that were running, but one whose result was on its way back
        charged = [i for i in broken if i in begun and not (requests[i].directory / "evaluation.json").exists()]
    again = [i for i in broken if i not in charged]
    for index in charged:
        breaks[index] += 1
        RunLog(requests[index].directory / "sweep.log")(
            f"attempt failed: the worker process died (the process pool broke, {breaks[index]} time(s))"
        )
        if breaks[index] <= retries:
            again.append(index)
            continue
        outcomes[index] = failed_outcome(requests[index], "its worker died")
        done(outcomes[index])
        report(f"{requests[index].directory}: failed")
    if again:
        report(f"a worker process died: {len(again)} run(s) go on in a new process pool")
    return sorted(again)


_started_runs = None
"""In a worker of the local pool: the queue it reports each run it begins to."""


def _start_worker(parent: int, started) -> None:
    global _started_runs
    _started_runs = started
    exit_with_parent(parent)


def _worker_run(index: int, request: RunRequest, retries: int, command: str) -> dict[str, Any]:
    _started_runs.put(index)
    with recording(command):  # the sweep's line: a spawned worker's own is the parent's `sys.argv`
        return run_or_resume(request, retries)


RAY_WAIT_SECONDS = 1.0
"""How long the driver waits in one `ray.wait`: a KeyboardInterrupt (Ctrl-C, or
`_thread.interrupt_main`) reaches Python only when the call returns, so an unbounded wait on
runs of hours would hold it, and the runs, until one finished."""


def _run_on_ray(requests, *, workers, address, retries, report, done) -> list[dict[str, Any]]:
    import ray

    started_here = not ray.is_initialized()
    if started_here:
        if address:
            ray.init(address=address, log_to_driver=False)
        else:  # Ray starts its workers at niceness 15: behind any other load, they would crawl
            os.environ.setdefault("RAY_worker_niceness", "0")
            ray.init(num_cpus=workers, include_dashboard=False, log_to_driver=False)
    pending: dict[Any, int] = {}
    try:
        task = ray.remote(num_cpus=1, max_retries=retries, retry_exceptions=True)(_ray_run)
        command = recorded_command()  # each run records the sweep's command, not a Ray worker's
        for index, request in enumerate(requests):  # each held as submitted: a Ctrl-C here cancels it too
            pending[task.remote(request, command)] = index
        outcomes: list[dict[str, Any]] = [{} for _ in requests]
        while pending:  # as each finishes
            ready, _ = ray.wait(list(pending), num_returns=1, timeout=RAY_WAIT_SECONDS)
            if not ready:  # back here now and then: a Ctrl-C is seen only between Ray's calls
                continue
            (reference,) = ready
            index = pending.pop(reference)
            try:
                outcome = ray.get(reference)
            except ray.exceptions.RayError as error:  # failed after its retries; the other runs go on
                cause = getattr(error, "cause", None) or error
                outcome = failed_outcome(requests[index], f"{type(cause).__name__}: {cause}")
            outcomes[index] = outcome
            done(outcome)
            report(f"{requests[index].directory}: {outcome['status']}")
        return outcomes
    except BaseException:  # Ctrl-C or an error here: a cluster would run the tasks on to their ends
        for reference in pending:  # they resume from their checkpoints
            try:
                ray.cancel(reference, force=True)
            except Exception:  # noqa: BLE001 - the cluster may be gone: the error that brought us here is raised
                pass
        raise
    finally:
        if started_here:
            ray.shutdown()


def _ray_run(request: RunRequest, command: str) -> dict[str, Any]:
    """A Ray task: one run (resumed from its checkpoint when Ray retries it), recording the
    sweep's `command` line as the one that made it."""
    with recording(command):
        outcome = run_or_resume(request, retries=0)
    if outcome["status"] == "failed" and outcome.get("retry", True):
        raise RuntimeError(outcome["error"])  # Ray retries the task, which resumes the run
    return outcome
