"""The reproduction plan (`leaderboards/plan.toml`): findings, cells and the paper's figures.

A cell is one unit of work that ends in committed rows: a training cell (`kind = "train"`)
trains an algorithm on a split for a budget with one seed and tests it on the split's test
pools; an evaluation cell (`"eval"`) tests another cell's record on other pools; an adaptation
cell (`"adapt"`) scores a learned-embedding record after `adapt`; a fine-tuning cell
(`"finetune"`) fine-tunes a record on a held-out pool against training from scratch. The file
writes cells as groups (`algorithms` x `seeds`), expanded here seed by seed, in file order.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

if sys.version_info >= (3, 11):
    import tomllib
else:  # Python 3.10: the same parser, from PyPI
    import tomli as tomllib

PLAN_PATH = Path("leaderboards") / "plan.toml"
KINDS = ("train", "eval", "adapt", "finetune")
GROUP_FIELDS = {
    "finding",
    "kind",
    "split",
    "task",
    "algorithms",
    "seeds",
    "preset",
    "episodes",
    "steps",
    "test",
    "zero_shot",
    "record_of",
    "pool",
    "adapt_modes",
    "adapt_episodes",
    "adapt_trials",
    "adapt_robots",
}


@dataclass(frozen=True)
class Finding:
    id: str
    title: str
    claim: str
    paper: str
    """The key of its figure under `[paper]`."""


@dataclass(frozen=True)
class Cell:
    """One unit of the campaign (see the module's docstring)."""

    finding: str
    kind: str
    algorithm: str
    seed: int
    split: str | None = None
    task: str | None = None
    """The split's task (None: the split's only one)."""
    preset: str = "cpu"
    episodes: int | None = None
    steps: int | None = None
    """The training budget (neither: the preset's)."""
    test: tuple[str, ...] = ()
    """The final test's pools (empty: every test pool of the split)."""
    zero_shot: tuple[str, ...] = ()
    record_of: dict[str, Any] = field(default_factory=dict, compare=False, hash=False)
    """For the cells that use another's record: the finding(s) and algorithm whose record (of
    the same seed) they take."""
    pool: str | None = None
    adapt_modes: tuple[str, ...] = ()
    adapt_episodes: int | None = None
    """An adapt cell: the modes (`embedding`, `all`), the episodes per new robot, and how many
    robots it adapts to and tests, as trials x robots of the split's held-out pool."""
    adapt_trials: int = 1
    adapt_robots: int = 100

    @property
    def id(self) -> str:
        """Unique within a plan: the record's and the run folder's name."""
        task = f"-{self.task}" if self.task else ""
        where = f"-{self.split}{task}" if self.split else ""
        prefix = "" if self.kind == "train" else f"{self.kind}-"
        return f"{prefix}{self.algorithm}{where}-seed{self.seed}"


@dataclass(frozen=True)
class Plan:
    findings: tuple[Finding, ...]
    cells: tuple[Cell, ...]
    cost: dict[str, dict[str, float]]
    paper: dict[str, dict[str, Any]]
    path: Path
    stage_every_episodes: int = 1000
    """Episodes between two stage records of a training cell (`stage_every_episodes`)."""
    stage_every_steps: int = 200_000
    """Env steps between two, for a budget in steps (the hopper)."""

    def finding(self, finding_id: str) -> Finding:
        return next(f for f in self.findings if f.id == finding_id)

    def cell(self, cell_id: str) -> Cell:
        """The cell of that id; a ValueError listing the ids otherwise."""
        for cell in self.cells:
            if cell.id == cell_id:
                return cell
        raise ValueError(f"{self.path}: no cell {cell_id!r}; cells: {[c.id for c in self.cells]}")


def load_plan(path: str | Path = PLAN_PATH) -> Plan:
    """The plan at `path`, its groups expanded; a ValueError naming the group that is wrong."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no plan at {path}")
    try:
        data = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as error:
        raise ValueError(f"{path} is not TOML: {error}") from error
    findings = tuple(Finding(**entry) for entry in data.get("finding", ()))
    known = {finding.id for finding in findings}
    cells: list[Cell] = []
    for number, group in enumerate(data.get("cells", ()), start=1):
        cells += _expand(group, f"{path}, cell group {number}", known)
    ids = [cell.id for cell in cells]
    twice = sorted({cell_id for cell_id in ids if ids.count(cell_id) > 1})
    if twice:
        raise ValueError(f"{path}: cells listed twice: {twice}")
    stages = {key: int(data[key]) for key in ("stage_every_episodes", "stage_every_steps") if key in data}
    return Plan(findings, tuple(cells), data.get("cost", {}), data.get("paper", {}), path, **stages)


def _expand(group: dict[str, Any], where: str, findings: set[str]) -> list[Cell]:
    unknown = sorted(set(group) - GROUP_FIELDS)
    if unknown:
        raise ValueError(f"{where}: unknown fields {unknown}; fields: {sorted(GROUP_FIELDS)}")
    if group.get("finding") not in findings:
        raise ValueError(f"{where}: finding {group.get('finding')!r} is not one of {sorted(findings)}")
    kind = group.get("kind", "train")
    if kind not in KINDS:
        raise ValueError(f"{where}: kind {kind!r} is not one of {list(KINDS)}")
    if kind == "train" and not group.get("split"):
        raise ValueError(f"{where}: a training cell needs a split")
    if kind != "train" and not group.get("record_of"):
        raise ValueError(f"{where}: a {kind} cell needs record_of (whose record it uses)")
    common = {
        "finding": group["finding"],
        "kind": kind,
        "split": group.get("split"),
        "task": group.get("task"),
        "preset": group.get("preset", "cpu"),
        "episodes": group.get("episodes"),
        "steps": group.get("steps"),
        "test": tuple(group.get("test", ())),
        "zero_shot": tuple(group.get("zero_shot", ())),
        "record_of": dict(group.get("record_of", {})),
        "pool": group.get("pool"),
        "adapt_modes": tuple(group.get("adapt_modes", ())),
        "adapt_episodes": group.get("adapt_episodes"),
        "adapt_trials": int(group.get("adapt_trials", 1)),
        "adapt_robots": int(group.get("adapt_robots", 100)),
    }
    return [
        Cell(algorithm=algorithm, seed=int(seed), **common)
        for seed in group.get("seeds", (0,))
        for algorithm in group.get("algorithms", ())
    ]
