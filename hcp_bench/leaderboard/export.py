"""`hcp-bench leaderboard export`: the leaderboards as one CSV, or as a Markdown table."""

from __future__ import annotations

import csv
from pathlib import Path

from hcp_bench.files import atomic_path
from hcp_bench.leaderboard.build import COLUMNS, read_rows

MARKDOWN_COLUMNS = ("split", "pool", "algorithm", "preset", "budget", "seeds", "score", "iqm [95 % CI]", "command")


def collected_rows(boards: Path, task: str | None = None) -> list[dict[str, str]]:
    """The rows of `boards/<task>.csv`, or of every board."""
    boards = Path(boards)
    if not boards.is_dir():
        raise FileNotFoundError(f"no leaderboards folder at {boards}")
    paths = [boards / f"{task}.csv"] if task else sorted(boards.glob("*.csv"))
    if not paths:
        raise FileNotFoundError(f"no leaderboards (TASK.csv) in {boards}: build them with hcp-bench leaderboard build")
    if task and not paths[0].is_file():
        known = sorted(path.stem for path in boards.glob("*.csv"))
        raise FileNotFoundError(f"no leaderboard for task {task!r} in {boards} (there are: {known})")
    return [row for path in paths for row in read_rows(path)]


def _score(row: dict[str, str]) -> str:
    mean, std = float(row["mean"]), float(row["std"])
    if row["metric"] == "success":
        return f"{100 * mean:.1f} +- {100 * std:.1f} %"
    return f"{mean:.1f} +- {std:.1f}"


def _iqm(row: dict[str, str]) -> str:
    scale, unit = (100, " %") if row["metric"] == "success" else (1, "")
    iqm, low, high = (scale * float(row[k]) for k in ("iqm", "iqm_low", "iqm_high"))
    return f"{iqm:.1f} [{low:.1f}, {high:.1f}]{unit}"


def markdown(rows: list[dict[str, str]]) -> str:
    lines = ["| " + " | ".join(MARKDOWN_COLUMNS) + " |", "|" + "---|" * len(MARKDOWN_COLUMNS)]
    for row in rows:
        budget = f"{row['budget_episodes']} episodes" if row["budget_episodes"] else f"{row['budget_steps']} steps"
        cells = [row["split"], row["pool"], row["algorithm"], row["preset"], budget, row["seeds"]]
        cells += [_score(row), _iqm(row), f"`{row['command']}`"]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def export(boards: Path, path: Path, task: str | None = None, form: str = "csv") -> int:
    """Writes the rows (of `task`, or all) to `path` as CSV or Markdown; the number of rows."""
    if form not in ("csv", "md"):
        raise ValueError(f"format: expected csv or md, got {form!r}")
    if Path(path).is_dir() or not Path(path).name:
        raise ValueError(f"--csv {str(path)!r}: name a file to write, not a folder")
    rows = collected_rows(boards, task)
    with atomic_path(path) as temporary:
        if form == "md":
            temporary.write_text(markdown(rows))
        else:
            with temporary.open("w", newline="") as stream:
                writer = csv.DictWriter(stream, fieldnames=COLUMNS, extrasaction="ignore")
                writer.writeheader()
                writer.writerows(rows)
    return len(rows)
