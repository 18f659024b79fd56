"""Worker processes that runs and tests use (a sweep's pool, `pool_workers`): ended with the
process that started them, and stopped at once when it is interrupted."""

from __future__ import annotations

import os


def free_cores(most: int = 2) -> int:
    """How many processes a final test or an evaluation gets by default: the cores that the
    last minute's load leaves free, at least 1 and at most `most` (two pools side by side give
    the same results as one after the other, in about half the time)."""
    cores = os.cpu_count() or 1
    try:
        busy = round(os.getloadavg()[0])
    except OSError:  # no load average on this system
        busy = 0
    return max(1, min(most, cores - busy))


def stop_pool(pool) -> None:
    """Cancels the runs not yet begun and ends the workers running the others: the pool's own
    shutdown would hand a worker, which took Ctrl-C as its run's error, the next run."""
    processes = list((getattr(pool, "_processes", None) or {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for process in processes:
        process.terminate()
    for process in processes:
        process.join(timeout=10)


def exit_with_parent(parent: int, period: float = 1.0) -> None:
    """Ends this worker within `period` seconds of the sweep that started it ending.

    A sweep killed by a signal (not interrupted from the terminal, which reaches the whole
    process group) leaves its spawned workers running and writing to the run directories;
    a killed run resumes from its checkpoint instead.
    """
    import threading
    import time

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(period)
        os._exit(1)

    threading.Thread(target=watch, name="exit-with-parent", daemon=True).start()
