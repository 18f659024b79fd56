"""`hcp-bench leaderboard export`: the leaderboards as one CSV, or as a Markdown table of the
rows followed by the aggregates of their normalised scores (`normalised.pool_aggregates`)."""

from __future__ import annotations

import csv
import re
from pathlib import Path

from hcp_bench.envs.tasks import TASKS
from hcp_bench.files import BrokenFile, atomic_path
from hcp_bench.leaderboard.build import COLUMNS, is_dirty, is_small_test, paper_test, read_rows
from hcp_bench.leaderboard.normalised import pool_aggregates, with_normalised

MARKDOWN_COLUMNS = ("split", "pool", "algorithm", "preset", "budget", "trials x robots", "seeds", "tested policy")
MARKDOWN_COLUMNS += ("score", "iqm [95 % CI]", "normalised", "caveats", "command")
"""`tested policy`: `test_policy`, `last` or `best-val`; `iqm [95 % CI]`: n/a for the interval of
one seed; `normalised`: 0 at the pool's `random` row, 100 at its `oracle` row (n/a without
them); `caveats`: a test smaller than the paper's, a run with uncommitted changes."""
AGGREGATE_COLUMNS = ("task", "split", "algorithm", "preset", "budget", "trials x robots", "tested policy")
AGGREGATE_COLUMNS += ("held-out pools", "seen pools", "config")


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
    """The IQM with its interval; `n/a` for the interval of one seed, which has none."""
    scale, unit = (100, " %") if row["metric"] == "success" else (1, "")
    iqm, low, high = (scale * float(row[k]) for k in ("iqm", "iqm_low", "iqm_high"))
    interval = "n/a" if int(row["seeds"]) < 2 else f"{low:.1f}, {high:.1f}"
    return f"{iqm:.1f} [{interval}]{unit}"


def _budget(row: dict[str, str]) -> str:
    return f"{row['budget_episodes']} episodes" if row["budget_episodes"] else f"{row['budget_steps']} steps"


def _protocol(row: dict[str, str]) -> str:
    return f"{row['trials']} x {row['robots']}"


def caveats(row: dict[str, str]) -> list[str]:
    """What a reader should know before comparing `row` with the published ones: a test smaller
    than the paper's, a run made with uncommitted changes (`+dirty`)."""
    found = []
    if is_small_test(row["trials"], row["robots"]):
        found.append(SMALL)
    if any(is_dirty(commit) for commit in str(row.get("git_commit") or "").split()):
        found.append(DIRTY)
    return found


SMALL, DIRTY = "small test", "uncommitted changes"


def _legend(marked: set[str]) -> str:
    paper = "{} x {}".format(*paper_test())
    meanings = {
        SMALL: f"fewer trials or robots than the paper's {paper}",
        DIRTY: "made at a commit with local changes (its `git_commit` ends in `+dirty`)",
    }
    said = "; ".join(f"*{name}*: {meanings[name]}" for name in (SMALL, DIRTY) if name in marked)
    return f"\nCaveats: {said}. The repository's leaderboards/ take neither unless asked.\n"


def markdown(rows: list[dict[str, str]]) -> str:
    """The rows as a Markdown table, with what its caveats mean below it where a row has any."""
    lines = ["| " + " | ".join(MARKDOWN_COLUMNS) + " |", "|" + "---|" * len(MARKDOWN_COLUMNS)]
    marked: set[str] = set()
    for row in with_normalised(rows):
        cells = [_cell(row[name]) for name in ("split", "pool", "algorithm", "preset")]
        cells += [_budget(row), _protocol(row), row["seeds"], _cell(row["test_policy"]), _score(row), _iqm(row)]
        warnings = caveats(row)
        marked.update(warnings)
        normalised = "n/a" if row["normalised"] == "" else f"{float(row['normalised']):.1f}"
        cells += [normalised, ", ".join(warnings), _code(row["command"])]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n" + (_legend(marked) if marked else "")


def aggregate_markdown(rows: list[dict[str, str]]) -> str:
    """The mean normalised score of each method on its split's held-out pools against its seen
    types' pools (`pool_aggregates`), as a Markdown table."""
    aggregates = pool_aggregates(rows)
    title = (
        "Normalised score (0: the pool's `random` row, 100: its `oracle` row), the mean over a split's "
        "held-out types' test pools and over its seen types' test pools:"
    )
    if not aggregates:
        return f"{title} none, as no pool here has both a `random` and an `oracle` row.\n"
    lines = [title, "", "| " + " | ".join(AGGREGATE_COLUMNS) + " |", "|" + "---|" * len(AGGREGATE_COLUMNS)]
    for aggregate in aggregates:
        cells = [_cell(aggregate[name]) for name in ("task", "split", "algorithm", "preset")]
        cells += [_budget(aggregate), _protocol(aggregate), _cell(aggregate["test_policy"])]
        cells += [_mean_of(aggregate, "held_out"), _mean_of(aggregate, "seen")]
        cells.append(_code(aggregate["config_sha256"][:8]))
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def _mean_of(aggregate: dict, name: str) -> str:
    count = aggregate[f"{name}_pools"]
    return "n/a" if aggregate[name] is None else f"{aggregate[name]:.1f} ({count} pool{'s' * (count != 1)})"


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
    """Writes the rows (of `task`, or all) to `path` as CSV, or as Markdown (the rows' table, then
    their aggregates' table); the number of rows. Each row's `normalised` score is computed again
    among them (a board from before the column has none)."""
    if form not in ("csv", "md"):
        raise ValueError(f"format: expected csv or md, got {form!r}")
    if Path(path).is_dir() or not Path(path).name:
        raise ValueError(f"--out {str(path)!r}: name a file to write, not a folder")
    found, chosen = _chosen_boards(boards, task)
    in_boards = Path(path).resolve().parent == Path(boards).resolve()
    board_name = in_boards and Path(path).suffix == ".csv" and Path(path).stem in TASKS  # `build` would take it
    if board_name or any(Path(path).resolve() == board.resolve() for board in found):
        raise ValueError(f"--out {str(path)!r} is a leaderboard: name another file to write")
    rows = with_normalised([row for board in chosen for row in read_rows(board)])
    with atomic_path(path) as temporary:
        if form == "md":
            temporary.write_text(markdown(rows) + "\n" + aggregate_markdown(rows))
        else:
            with temporary.open("w", newline="") as stream:
                writer = csv.DictWriter(stream, fieldnames=COLUMNS, extrasaction="ignore")
                writer.writeheader()
                writer.writerows(rows)
    return len(rows)
