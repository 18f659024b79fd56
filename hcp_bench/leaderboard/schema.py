"""What names a board row: its key columns, what a key column added since means in an older
board, and the order rows are written in. Read by the builder and by what computes across rows."""

from __future__ import annotations

KEY = (
    "split",
    "pool",
    "algorithm",
    "distribution_version",
    "preset",
    "budget_episodes",
    "budget_steps",
    "config_sha256",
    "trials",
    "robots",
    "test_policy",
    "split_sha256",
    "bank_sha256",
    "benchmark_version",
)
"""The columns that name a row (with its task, one board per task): runs that differ in any of
them are different rows."""


KEY_DEFAULTS = {"test_policy": "last", "benchmark_version": "1.0"}
"""What a key column added since means in a board written before it: every row then tested its
last policy (the runner's `DEFAULT_TEST_POLICY`, not imported: reading boards needs no torch;
a run recorded before the protocol named it did too) and was made under version 1.0, the
definition when the column came (2026-12-24; `migrations.add_benchmark_version`)."""


def sort_key(key: tuple) -> tuple:
    """Numbers in numeric order (a budget of 500 before 10,000), text in text order."""
    return tuple(sortable("" if value is None else str(value)) for value in key)


def sortable(text: str) -> tuple[int, int, str]:
    return (0, int(text), "") if text.isdigit() else (1, 0, text)
