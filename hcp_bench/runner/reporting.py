"""How a run says where it is: plain lines at most once a `PLAIN_PROGRESS_SECONDS` where no
progress bar is shown (the training loop between validations, the final test within a pool),
and the words its lines put scores and counts in."""

from __future__ import annotations

import time
from collections.abc import Callable

PLAIN_PROGRESS_SECONDS = 60.0
"""Without a progress bar (`--quiet`, or stdout not a terminal), a plain line this often."""


def every(seconds: float) -> Callable[[], bool]:
    """A clock that says True at most once per `seconds`, counted from now."""
    last = [time.perf_counter()]

    def due() -> bool:
        now = time.perf_counter()
        if now - last[0] < seconds:
            return False
        last[0] = now
        return True

    return due


def plain_line_due() -> Callable[[], bool]:
    """The clock of plain progress lines: `every(PLAIN_PROGRESS_SECONDS)`, read as it is now."""
    return every(PLAIN_PROGRESS_SECONDS)


def score_text(result) -> str:
    """A PoolResult's mean as a line shows it: a percentage of successes, or a return."""
    return f"{100 * result.mean:.1f} %" if result.metric == "success" else f"{result.mean:.1f}"


def counts_text(counts: dict[str, int]) -> str:
    """`{"episodes": 500, "steps": 100000}` as `episode 500, step 100000`."""
    return ", ".join(f"{unit[:-1]} {value}" for unit, value in counts.items()) or "a policy without counts"
