"""Algorithm renames (`hcp_bench.algorithms.renames`) applied to committed boards and to run
directories, and columns added to the boards since they were built (`add_benchmark_version`),
never by hand.

A rename changes what a name means, so it is applied once, to what was made before it: a
board folder lists the renames applied to it in `migrations.json` (and a board row made after
a rename, by its `date`, is never renamed), and a run directory is renamed by the hardware
vector its `run.json` records (the old name's input). Only the `algorithm` cell and the
`--algo` of the `command` cell change; rows whose input matches no method of today leave the
boards for `leaderboards/archive/`, with the reason.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

from hcp_bench.algorithms.renames import RENAMES, Rename, migrated_run_info, renamed_command
from hcp_bench.files import atomic_path, read_json


def migrate_row(row: dict[str, str], renames: tuple[Rename, ...] = RENAMES) -> tuple[dict[str, str], str | None]:
    """`row` under the names after `renames`, and the reason it leaves the boards (None if it
    stays)."""
    row = dict(row)
    for rename in renames:
        if row["date"][:10] >= rename.date or row["algorithm"] not in rename.names:
            continue
        for prefix, reason in rename.archive.items():
            if row["config_sha256"].startswith(prefix):
                return row, reason
        _, new = rename.names[row["algorithm"]]
        row["command"] = renamed_command(row["command"], row["algorithm"], new)
        row["algorithm"] = new
    return row, None


def migrate_rows(
    rows: list[dict[str, str]], renames: tuple[Rename, ...] = RENAMES
) -> tuple[list[dict[str, str]], list[dict[str, str]]]:
    """(rows that stay, under the names after `renames`; rows that leave, each with its `reason`)."""
    kept, archived = [], []
    for row in rows:
        migrated, reason = migrate_row(row, renames)
        if reason is None:
            kept.append(migrated)
        else:
            archived.append({**migrated, "reason": reason})
    return kept, archived


def migrate_run_directory(directory: Path) -> bool:
    """Rewrites `directory/run.json` under today's names; whether anything changed."""
    path = Path(directory) / "run.json"
    info = read_json(path)
    migrated = migrated_run_info(info)
    if migrated is info:
        return False
    with atomic_path(path) as temporary:
        temporary.write_text(json.dumps(migrated, indent=2) + "\n")
    return True


ARCHIVE = "archive"
"""The folder under the boards' that keeps the rows that left them, each with its reason."""


def migrate_boards(boards: Path) -> dict[str, tuple[int, int]]:
    """Applies the `RENAMES` that `boards/migrations.json` does not list to every board in
    `boards`: rows that stay are rewritten in place (in the order `build` writes), rows that leave are
    added to `boards/archive/<task>.csv` with a `reason` column; then lists them as applied.
    Board name -> (rows renamed, rows archived); applying it again changes nothing."""
    from hcp_bench.leaderboard.build import COLUMNS, _key, _sort_key, read_rows, write_rows

    boards = Path(boards)
    applied_path = boards / APPLIED
    applied = read_json(applied_path)["applied"] if applied_path.is_file() else []
    pending = tuple(rename for rename in RENAMES if rename.name not in applied)
    changes = {}
    for path in sorted(boards.glob("*.csv")) if pending else ():
        rows = read_rows(path)
        kept, archived = migrate_rows(rows, pending)
        staying = [row for row in rows if migrate_row(row, pending)[1] is None]
        renamed = sum(old["algorithm"] != new["algorithm"] for old, new in zip(staying, kept, strict=True))
        if not renamed and not archived:
            continue
        write_rows(path, sorted(kept, key=lambda row: _sort_key(_key(row))))  # as `build` orders them
        if archived:
            archive = boards / ARCHIVE / path.name
            archive.parent.mkdir(exist_ok=True)
            earlier = read_rows(archive) if archive.is_file() else []
            with atomic_path(archive) as temporary, temporary.open("w", newline="") as stream:
                writer = csv.DictWriter(stream, fieldnames=(*COLUMNS, "reason"), extrasaction="ignore")
                writer.writeheader()
                writer.writerows([*earlier, *archived])
        changes[path.name] = (renamed, len(archived))
    if pending:
        with atomic_path(applied_path) as temporary:
            temporary.write_text(json.dumps({"applied": [*applied, *(r.name for r in pending)]}, indent=2) + "\n")
    return changes


APPLIED = "migrations.json"
"""The file in a board folder that lists the renames applied to its boards."""


def add_benchmark_version(boards: Path) -> dict[str, int]:
    """Gives every row of the boards in `boards` the columns that came with the benchmark's
    version (2026-12-24): `benchmark_version`, 1.0 in each row that has none (every row was made
    before there were versions, under the definition that became 1.0; `KEY_DEFAULTS`), and
    `normalised`, computed among the board's rows. Every other cell, and the rows' order, stay
    as they are. Board name -> rows given a version; applying it again changes nothing."""
    from hcp_bench.leaderboard.build import COLUMNS, KEY_DEFAULTS, read_rows, write_rows
    from hcp_bench.leaderboard.export import board_paths
    from hcp_bench.leaderboard.normalised import with_normalised

    changes = {}
    for path in board_paths(Path(boards)):
        with path.open(newline="") as stream:
            had = csv.DictReader(stream)
            versioned = sum(bool(row.get("benchmark_version")) for row in had)
            header = tuple(had.fieldnames or ())
        first = KEY_DEFAULTS["benchmark_version"]
        rows = [{**row, "benchmark_version": row.get("benchmark_version") or first} for row in read_rows(path)]
        if header == COLUMNS and versioned == len(rows):
            continue
        write_rows(path, with_normalised(rows))
        changes[path.name] = len(rows) - versioned
    return changes
