"""`hcp-bench leaderboard export`: the leaderboards as one CSV, or as a Markdown table."""

from __future__ import annotations

import csv
import re
from pathlib import Path

from hcp_bench.envs.tasks import TASKS
from hcp_bench.files import BrokenFile, atomic_path
from hcp_bench.leaderboard.build import COLUMNS, read_rows

MARKDOWN_COLUMNS = ("split", "pool", "algorithm", "preset", "budget", "tests", "seeds", "score", "iqm [95 % CI]")
MARKDOWN_COLUMNS += ("command",)
"""`tests`: the policy tested (`test_policy`, `last` or `best-val`)."""


def collected_rows(boards: Path, task: str | None = None) -> list[dict[str, str]]:
    """The rows of `boards/<task>.csv`, or of every board."""
    _, chosen = _chosen_boards(boards, task)
    return [row for path in chosen for row in read_rows(path)]


def _chosen_boards(boards: Path, task: str | None) -> tuple[list[Path], list[Path]]:
    """Every board, and `boards/<task>.csv` or every board; a FileNotFoundError where there is none."""
    boards = Path(boards)
    if not boards.is_dir():
        raise FileNotFoundError(f"no leaderboards folder at {boards}")
    found = board_paths(boards)
    if not found:
        raise FileNotFoundError(f"no leaderboards (TASK.csv) in {boards}: build them with hcp-bench leaderboard build")
    if task and boards / f"{task}.csv" not in found:
        known = sorted(path.stem for path in found)
        raise FileNotFoundError(f"no leaderboard for task {task!r} in {boards} (there are: {known})")
    return found, [boards / f"{task}.csv"] if task else found


def board_paths(boards: Path) -> list[Path]:
    """The boards in `boards`: each `TASK.csv` whose rows are all of TASK. Another CSV there (an
    export of several tasks, say) is not one: read as one, its rows would count twice."""
    found = []
    for path in sorted(Path(boards).glob("*.csv")):
        try:
            rows = read_rows(path)
        except BrokenFile:
            if path.stem in TASKS:  # a board that cannot be read: say so
                raise
            continue  # some other CSV
        if all(row["task"] == path.stem for row in rows) and (rows or path.stem in TASKS):
            found.append(path)
    return found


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
        cells = [_cell(row[name]) for name in ("split", "pool", "algorithm", "preset")]
        cells += [budget, _cell(row["test_policy"]), row["seeds"], _score(row), _iqm(row), _code(row["command"])]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def _cell(text: str) -> str:
    """`text` as one table cell: a `|` escaped (GitHub's tables read `\\|` as `|`, in code too),
    a line break written `\\n` (the CSV keeps the text as it is)."""
    return text.replace("|", "\\|").replace("\r", "\\r").replace("\n", "\\n")


def _code(text: str) -> str:
    """`text` as code in one table cell, fenced by more backticks than it holds in a row."""
    text = _cell(text)
    fence = "`" * (max((len(run) for run in re.findall("`+", text)), default=0) + 1)
    pad = " " if text.startswith("`") or text.endswith("`") else ""
    return f"{fence}{pad}{text}{pad}{fence}"


def export(boards: Path, path: Path, task: str | None = None, form: str = "csv") -> int:
    """Writes the rows (of `task`, or all) to `path` as CSV or Markdown; the number of rows."""
    if form not in ("csv", "md"):
        raise ValueError(f"format: expected csv or md, got {form!r}")
    if Path(path).is_dir() or not Path(path).name:
        raise ValueError(f"--csv {str(path)!r}: name a file to write, not a folder")
    found, chosen = _chosen_boards(boards, task)
    in_boards = Path(path).resolve().parent == Path(boards).resolve()
    board_name = in_boards and Path(path).suffix == ".csv" and Path(path).stem in TASKS  # `build` would take it
    if board_name or any(Path(path).resolve() == board.resolve() for board in found):
        raise ValueError(f"--csv {str(path)!r} is a leaderboard: name another file to write")
    rows = [row for board in chosen for row in read_rows(board)]
    with atomic_path(path) as temporary:
        if form == "md":
            temporary.write_text(markdown(rows))
        else:
            with temporary.open("w", newline="") as stream:
                writer = csv.DictWriter(stream, fieldnames=COLUMNS, extrasaction="ignore")
                writer.writeheader()
                writer.writerows(rows)
    return len(rows)
