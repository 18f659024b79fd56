"""`hcp-bench leaderboard report`: the results page (docs/results.md) and the README's results
table, generated from the boards, the records and the plan; no number is typed by hand.

For each finding of the plan: the paper's figure, ours (mean +- std over seeds and trials,
IQM with its bootstrap interval over seeds), the oracle's ceiling on the same robots, the
controls beside `hcp-e`, and a verdict by the rule written at the top of the page.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from hcp_bench.leaderboard.build import iqm_interval, read_rows

VERDICT_RULE = (
    "A finding is **reproduced** where the method it is about reaches the paper's figure within "
    "10 points (mean over the pools the paper reports, or above it) and its claim holds (below); "
    "**partly** where the claim holds but the figure is missed by more; **not reproduced** where the "
    "claim fails; **not yet run** where a cell it needs has no committed row. A zero-shot claim "
    "holds where `hcp-e` beats `ddpg-her` on the held-out pool by more than 20 points; the "
    "dynamics-only claim where every method is within 10 points of 100 %; the damping claim where "
    "`ddpg-her` keeps 90 % up to damping 30; the hopper's where `hcp-i-ppo`'s return on the held-out "
    "hoppers lies above `ppo`'s (their IQM intervals apart, with several seeds); the fine-tuning "
    "claim where the fine-tuned policy reaches 80 % in fewer episodes than training from scratch; "
    "the new robots' as the zero-shot figures, on the paper's figure."
)
MARGIN = 0.10
"""How far below the paper's figure still reproduces it (a fraction of success)."""
CLAIM_GAP = 0.20
"""How far `hcp-e` must lead `ddpg-her` on the held-out pool for a zero-shot claim."""
README_START, README_END = "<!-- results:start -->", "<!-- results:end -->"


@dataclass(frozen=True)
class Figure:
    """One method on one pool: ours or the paper's (fractions of success, or the hopper's return)."""

    mean: float
    std: float
    seeds: int = 1
    iqm: float | None = None
    low: float | None = None
    high: float | None = None
    metric: str = "success"

    def text(self) -> str:
        scale = 100 if self.metric == "success" else 1  # success in %, a return as it is
        if self.seeds > 1 and self.low is not None:
            interval = f"[{scale * self.low:.1f}, {scale * self.high:.1f}]"
            iqm = f"IQM {scale * self.iqm:.1f} {interval}"
            return f"{scale * self.mean:.1f} +- {scale * self.std:.1f} ({iqm}, {self.seeds} seeds)"
        return f"{scale * self.mean:.1f} +- {scale * self.std:.1f} (1 seed: no interval)"


def _board_rows(boards: Path) -> list[dict[str, str]]:
    return [row for path in sorted(Path(boards).glob("*.csv")) for row in read_rows(path)]


def _cell_rows(rows, cells, task: str) -> dict[tuple[str, str], dict[str, str]]:
    """(algorithm, pool) -> the board row of the plan's cells on `task` (its records named),
    the row with the most seeds where several (a split's cells of one algorithm share a row)."""
    wanted = {(c.algorithm, c.split, c.episodes, c.steps) for c in cells if c.kind == "train"}
    found: dict[tuple[str, str], dict[str, str]] = {}
    for row in rows:
        if not row.get("record") or row["task"] != task:
            continue
        budget = (int(row["budget_episodes"]) if row["budget_episodes"] else None, None)
        steps = int(row["budget_steps"]) if row["budget_steps"] else None
        key = (row["algorithm"], row["split"], budget[0], steps)
        if key in wanted or (row["algorithm"], row["split"], None, None) in wanted:
            current = found.get((row["algorithm"], row["pool"]))
            if current is None or int(row["seeds"]) > int(current["seeds"]):
                found[(row["algorithm"], row["pool"])] = row
    return found


def _figure(row: dict[str, str]) -> Figure:
    return Figure(
        float(row["mean"]),
        float(row["std"]),
        int(row["seeds"]),
        float(row["iqm"]),
        float(row["iqm_low"]),
        float(row["iqm_high"]),
        row.get("metric") or "success",
    )


def _oracle(rows, split: str, task: str | None) -> dict[str, float]:
    return {
        row["pool"]: float(row["mean"])
        for row in rows
        if row["algorithm"] == "oracle" and row["split"] == split and (task is None or row["task"] == task)
    }


def _paper(plan, finding, split: str) -> dict[str, dict[str, tuple[float, float]]]:
    """method -> pool -> (mean, std) in fractions, from the plan's `[paper]` figure."""
    figure = plan.paper.get(finding.paper, {})
    if "tables" in figure:
        figure = plan.paper.get(figure["tables"].get(split, ""), {})
    return {
        method: {pool: (value[0] / 100, value[1] / 100) for pool, value in pools.items()}
        for method, pools in figure.items()
        if isinstance(pools, dict)
    }


def _source(plan, finding, split: str) -> str:
    figure = plan.paper.get(finding.paper, {})
    if "tables" in figure:
        figure = plan.paper.get(figure["tables"].get(split, ""), figure)
    return figure.get("source", "")


def finding_sections(plan, boards: Path) -> list[dict[str, Any]]:
    """Per finding and split: its table rows and verdict, as data (`render` writes them)."""
    from hcp_bench.robots.splits import load_split
    from hcp_bench.runner.plan import split_task

    rows = _board_rows(boards)
    sections = []
    for finding in plan.findings:
        cells = [c for c in plan.cells if c.finding == finding.id]
        settings = list(dict.fromkeys((c.split, split_task(c.split, c.task)) for c in cells if c.kind == "train"))
        if not settings:
            sections.append(_result_section(plan, finding, cells, boards, rows))
            continue
        several = len({split for split, _ in settings}) < len(settings)  # a split's two tasks
        for split, task in settings:
            split_cells = [c for c in cells if c.split == split and split_task(split, c.task) == task]
            methods = list(dict.fromkeys(c.algorithm for c in split_cells))
            ours = _cell_rows(rows, split_cells, task)
            paper = _paper(plan, finding, split)
            pools = list(load_split(split).test)
            # a split's held-out pool is its first; a split of one test pool (the hopper's new hoppers) holds that out
            held_out = pools[0] if load_split(split).held_out or len(pools) == 1 else None
            oracle = _oracle(rows, split, task)
            table = []
            for pool in pools:
                entry = {"pool": pool, "held_out": pool == held_out, "oracle": oracle.get(pool)}
                entry["paper"] = {m: paper.get(m, {}).get(pool) for m in paper}
                entry["ours"] = {m: (_figure(ours[(m, pool)]) if (m, pool) in ours else None) for m in methods}
                table.append(entry)
            verdict, why = _verdict(finding.id, methods, table, paper)
            sections.append(
                {
                    "finding": finding,
                    "split": f"{split} ({task})" if several else split,
                    "methods": methods,
                    "table": table,
                    "verdict": verdict,
                    "why": why,
                    "source": _source(plan, finding, split),
                    "records": sorted({r for row in ours.values() for r in row["record"].split() if r != "-"}),
                    "zero_shot": set.intersection(*(set(c.zero_shot) for c in split_cells)),
                    "adapted": _adapted(cells, boards),
                }
            )
    return sections


def _adapted(cells, boards: Path) -> list[tuple[str, dict[str, Any] | None]]:
    """(cell id, its result or None) of the finding's adapt cells."""
    import json

    found = []
    for cell in (c for c in cells if c.kind == "adapt"):
        path = Path(boards) / "results" / f"{cell.id}.json"
        found.append((cell.id, json.loads(path.read_text()) if path.is_file() else None))
    return found


def _result_section(plan, finding, cells, boards: Path, rows) -> dict[str, Any]:
    """A finding whose cells read records (eval, finetune): its table from their result files."""
    import json

    results = {}
    for cell in cells:
        path = Path(boards) / "results" / f"{cell.id}.json"
        if path.is_file():
            results[cell.id] = json.loads(path.read_text())
    section = {"finding": finding, "split": None, "table": [], "methods": [], "results": results}
    if len(results) < len(cells):
        missing = len(cells) - len(results)
        return {**section, "verdict": "not yet run", "why": f"{missing} of its {len(cells)} cells have no result yet"}
    kinds = {cell.kind for cell in cells}
    if kinds == {"eval"}:
        return _eval_section(plan, finding, cells, results, rows, section)
    if kinds == {"finetune"}:
        arms = next(iter(results.values()))["arms"]
        tuned, scratch = (arms[arm]["episodes_to_target"] for arm in ("pretrained", "scratch"))
        claim = tuned is not None and (scratch is None or tuned < scratch)
        why = f"to 80 %: fine-tuned {tuned or 'not reached'}, from scratch {scratch or 'not reached'} episodes"
        return {**section, "verdict": "reproduced" if claim else "not reproduced", "why": why}
    return {**section, "verdict": "not yet run", "why": f"no report for cells of kind {sorted(kinds)}"}


def _eval_section(plan, finding, cells, results, rows, section) -> dict[str, Any]:
    """Each pool: the paper's figure, ours over the seeds' records (mean +- std of every trial),
    and the oracle on the same robots."""
    import numpy as np

    split, task = cells[0].split, next(iter(results.values()))["task"]
    paper = _paper(plan, finding, split)
    oracle = _oracle(rows, split, task)
    by_pool: dict[str, list[float]] = {}
    for result in results.values():
        for pool in result["results"]:
            by_pool.setdefault(pool["pool"], []).append([trial["score"] for trial in pool["trials"]])
    method = cells[0].algorithm
    table = []
    for pool, seeds in by_pool.items():
        trials = [score for seed in seeds for score in seed]
        iqm, low, high = iqm_interval([float(np.mean(seed)) for seed in seeds])
        figure = Figure(float(np.mean(trials)), float(np.std(trials)), len(seeds), iqm, low, high)
        entry = {"pool": pool, "held_out": False, "oracle": oracle.get(pool), "ours": {method: figure}}
        entry["paper"] = {m: paper.get(m, {}).get(pool) for m in paper}
        table.append(entry)
    verdict, why = _verdict(finding.id, [method], table, paper)
    return {**section, "split": split, "methods": [method], "table": table, "verdict": verdict, "why": why}


MAIN_METHODS = ("hcp-e", "hcp-i-ppo")
"""The method a finding is about, where its cells hold one of these (else its first)."""


def _verdict(finding: str, methods, table, paper) -> tuple[str, str]:
    main = next((method for method in MAIN_METHODS if method in methods), methods[0])
    ours = {entry["pool"]: entry["ours"].get(main) for entry in table}
    if any(figure is None for figure in ours.values()):
        missing = sum(figure is None for figure in ours.values())
        return "not yet run", f"`{main}` has no committed row on {missing} pool{'s' * (missing > 1)}"
    claim, claim_text = True, ""
    held = next((entry for entry in table if entry["held_out"]), None)
    if held is not None and "ddpg-her" in methods and main == "hcp-e":
        baseline = held["ours"].get("ddpg-her")
        if baseline is None:
            return "not yet run", "`ddpg-her` has no committed row on the held-out pool"
        gap = ours[held["pool"]].mean - baseline.mean
        claim = gap > CLAIM_GAP
        claim_text = f"`hcp-e` leads `ddpg-her` on {held['pool']} by {100 * gap:.1f} points"
    if held is not None and "ppo" in methods and main == "hcp-i-ppo":  # the hopper: a return, no paper figure
        baseline, ours_held = held["ours"].get("ppo"), ours[held["pool"]]
        if baseline is None:
            return "not yet run", "`ppo` has no committed row on the held-out pool"
        if ours_held.seeds > 1 and baseline.seeds > 1:
            claim = ours_held.low > baseline.high
            claim_text = f"`hcp-i-ppo`'s IQM interval {'lies above' if claim else 'does not lie above'} `ppo`'s"
        else:
            claim = ours_held.mean > baseline.mean
            claim_text = f"`hcp-i-ppo` {ours_held.mean:.1f} against `ppo` {baseline.mean:.1f} (one seed: no interval)"
    if finding == "dynamics-only":
        lows = [entry["ours"][m].mean for entry in table for m in methods if entry["ours"].get(m) is not None]
        claim = bool(lows) and min(lows) >= 1 - MARGIN
        claim_text = f"the lowest method reaches {100 * min(lows):.1f} %"
    if finding == "damping-stress":
        upto = [entry["ours"][main].mean for entry in table if _damping_top(entry["pool"]) <= 30]
        claim = bool(upto) and min(upto) >= 0.9
        claim_text = f"`{main}` keeps {100 * min(upto):.1f} % up to damping 30"
    reported = paper.get(main, {})
    if not reported:
        return ("reproduced" if claim else "not reproduced"), claim_text + " (the paper gives no figure to compare)"
    pools = [pool for pool in reported if pool in ours]
    paper_mean = sum(reported[pool][0] for pool in pools) / len(pools)
    our_mean = sum(ours[pool].mean for pool in pools) / len(pools)
    figure_text = f"`{main}` {100 * our_mean:.1f} % against the paper's {100 * paper_mean:.1f} % on its pools"
    if not claim:
        return "not reproduced", f"{claim_text}; {figure_text}"
    if our_mean >= paper_mean - MARGIN:
        return "reproduced", f"{claim_text}; {figure_text}".lstrip("; ")
    return "partly", f"{claim_text}; {figure_text}".lstrip("; ")


def _damping_top(pool: str) -> float:
    return float(pool.rsplit("-", 1)[-1]) if pool.startswith("test:damping-") else 0.0


def _cell(value) -> str:
    if value is None:
        return "-"
    if isinstance(value, tuple):
        return f"{100 * value[0]:.1f} +- {100 * value[1]:.1f}"
    if isinstance(value, float):
        return f"{100 * value:.1f}"
    return value.text()


FIGURES = "results"
"""The folder beside the page that holds its figures (`docs/results/`)."""


def figure_names(section: dict[str, Any]) -> list[tuple[str, str]]:
    """(file name, caption) of the figures a section with records shows: the validation curves,
    the zero-shot curves on the held-out pool, and the final test's bars per robot type."""
    if not section.get("records"):
        return []
    stem = section["split"].replace(" (", "-").rstrip(")")
    held = next((entry["pool"] for entry in section["table"] if entry["held_out"]), None)
    names = [(f"{stem}-validation.png", "validation success as it trained, mean and band over seeds")]
    if held is not None and held in section.get("zero_shot", ()):  # scored as it trained
        names.append((f"{stem}-zero-shot.png", f"zero-shot success on {held} as it trained"))
    names.append((f"{stem}-pools.png", "the final test per pool (robot type), mean +- std over trials"))
    return names


def draw_figures(section: dict[str, Any], boards: Path, folder: Path) -> list[Path]:
    """Draws `figure_names(section)` into `folder` from the records (`hcp-bench plot`'s figures)."""
    from hcp_bench import plots

    if not figure_names(section):
        return []
    split = section["split"].split(" (")[0]
    records = Path(boards) / "records"
    drawn = []
    for name, _ in figure_names(section):
        folder.mkdir(parents=True, exist_ok=True)
        out = folder / name
        if name.endswith("-validation.png"):
            drawn.append(plots.learning_curves(records, split, out))
        elif name.endswith("-zero-shot.png"):
            held = next(entry["pool"] for entry in section["table"] if entry["held_out"])
            drawn.append(plots.learning_curves(records, split, out, pool=held))
        else:
            drawn.append(plots.zero_shot(records, split, out))
    return drawn


def render_page(plan, boards: Path) -> str:
    sections = finding_sections(plan, boards)
    lines = [
        "# Results",
        "",
        "Generated by `hcp-bench leaderboard report` from the boards in `leaderboards/`, their records",
        "and the plan (`leaderboards/plan.toml`); do not edit it by hand. Success in %, on 10 trials of",
        "100 unseen robots per pool: ours as mean +- std over seeds and trials, with the IQM over seeds",
        "and its 95 % bootstrap interval where there are several seeds; the paper's as its appendix",
        "gives them (the training types' unseen robots: its held-out figures are not in the appendix).",
        "`oracle` is the model-based controller on the same robots: the ceiling each pool allows.",
        "",
        f"**Verdicts.** {VERDICT_RULE}",
        "",
        "| finding | split | verdict | why |",
        "|---|---|---|---|",
    ]
    for s in sections:
        lines.append(f"| {s['finding'].title} | {s['split'] or '-'} | {s['verdict']} | {s['why']} |")
    for s in sections:
        lines += ["", f"## {s['finding'].title}" + (f": {s['split']}" if s["split"] else ""), ""]
        lines.append(f"Claim: {s['finding'].claim}. Verdict: **{s['verdict']}** ({s['why']}).")
        if not s["table"]:
            continue
        if s.get("source"):
            lines += ["", f"The paper's figures: {s['source']}."]
        methods = s["methods"]
        paper_methods = list(s["table"][0]["paper"])
        header = ["pool", *(f"paper {m}" for m in paper_methods), *methods, "oracle"]
        lines += ["", "| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
        for entry in s["table"]:
            pool = f"**{entry['pool']}** (held out)" if entry["held_out"] else entry["pool"]
            cells = [pool, *(_cell(entry["paper"][m]) for m in paper_methods)]
            cells += [_cell(entry["ours"][m]) for m in methods] + [_cell(entry["oracle"])]
            lines.append("| " + " | ".join(cells) + " |")
        for cell_id, result in s.get("adapted", ()):
            if result is None:
                lines += ["", f"`{cell_id}`: not yet run."]
                continue
            scores = {mode: r["trials"][0]["score"] for mode, r in result["results"].items()}
            robots = len(next(iter(result["results"].values()))["trials"][0]["robots"])
            text = ", ".join(f"{mode} {score:.1f}" for mode, score in scores.items())
            lines += ["", f"`{cell_id}` on {robots} robots of {result['pool']}, "
                      f"{result['adapt_episodes']} adapting episodes a robot: {text}."]  # fmt: skip
        if {"hcp-e", "ddpg-her-tool"} <= set(methods):
            lines += ["", _tool_pose_answer(s)]
        if s.get("records"):
            lines += ["", "Records: " + ", ".join(f"`leaderboards/{r}`" for r in s["records"]) + "."]
            for name, caption in figure_names(s):
                lines += ["", f"![{s['split']}: {caption}]({FIGURES}/{name})"]
    return "\n".join(lines) + "\n"


def _tool_pose_answer(section: dict[str, Any]) -> str:
    held = next((entry for entry in section["table"] if entry["held_out"]), None)
    ours, tool = (held["ours"].get("hcp-e"), held["ours"].get("ddpg-her-tool")) if held else (None, None)
    question = "Does HCP-E beat DDPG+HER given its tool pose?"
    if ours is None or tool is None:
        return f"{question} Not yet run."
    if ours.seeds > 1 and tool.seeds > 1:
        if ours.low > tool.high:
            answer = "yes: the intervals do not overlap"
        elif tool.low > ours.high:
            answer = "no: DDPG+HER given the tool pose is better, the intervals do not overlap"
        else:
            answer = "not told apart: the intervals overlap"
    else:
        answer = "one seed only, so no interval: " + ("higher" if ours.mean > tool.mean else "not higher")
    return f"{question} On {held['pool']}: `hcp-e` {_cell(ours)}, `ddpg-her-tool` {_cell(tool)}; {answer}."


def readme_table(plan, boards: Path) -> str:
    """The README's results section: the page's headline table."""
    lines = ["| finding | split | verdict |", "|---|---|---|"]
    for s in finding_sections(plan, boards):
        lines.append(f"| {s['finding'].title} | {s['split'] or '-'} | {s['verdict']} |")
    lines += ["", "Every figure, the paper's beside ours, in [docs/results.md](docs/results.md)."]
    return "\n".join(lines)


def with_readme_table(readme: str, table: str) -> str:
    """`readme` with the text between its results markers replaced by `table`."""
    if README_START not in readme or README_END not in readme:
        raise ValueError(f"the README has no {README_START} ... {README_END} section to fill")
    head, rest = readme.split(README_START, 1)
    _, tail = rest.split(README_END, 1)
    return f"{head}{README_START}\n{table}\n{README_END}{tail}"


def write_report(plan, boards: Path, page: Path, readme: Path | None) -> list[Path]:
    """Writes the page, its figures (beside it, in `results/`) and the README's table; the
    files written."""
    written = [Path(page)]
    Path(page).write_text(render_page(plan, boards))
    for section in finding_sections(plan, boards):
        written += draw_figures(section, boards, Path(page).parent / FIGURES)
    if readme is not None:
        Path(readme).write_text(with_readme_table(Path(readme).read_text(), readme_table(plan, boards)))
        written.append(Path(readme))
    return written
