"""`hcp-bench plot`: learning curves, zero-shot success per robot type, damping-stress violins.

- `learning_curves(runs, split, pool="val")`: the validation score of `progress.csv` (or, for
  a test pool, its zero-shot column from `run --zero-shot`) against episodes (or steps), one
  line per algorithm (per task, preset, budget, version, robots and config where one algorithm
  has several, as a leaderboard keeps its rows apart): the mean over its seeds, with a band
  from the lowest to the highest seed where there are several (seeds matched validation by
  validation: `curve_lines`). Episodes on the x axis where every run's budget counts them,
  else env steps.
- `zero_shot(runs, split)`: the final test of `evaluation.json`, one group of bars per test
  pool (the held-out type first), one bar per algorithm: the mean over its seeds' trials, with
  the trials' standard deviation as the error bar.
- `damping_violins(runs)`: the `damping-stress` split's test pools (SEED C.2, Table 6 and
  Fig. 11): per damping range, the success rate (mean +- std over trials) and violins of the
  episodes' final distances and lengths (each trial's means for results recorded before
  trials kept their episodes, 2026-12-18; the legend says "trial means").

- `finetune_curves(directory)`: a fine-tuning directory of `hcp-bench finetune`
  (`RUN/finetune/POOL/`): the score of the pretrained arm and of the from-scratch arm against
  the episodes (or steps) each has trained on the pool.

Each reads the run directories under `runs` (`hcp-bench run` writes them), or the fine-tuning
directory, and writes a PNG: the zero-shot bars and the violins the finished runs'
`evaluation.json`, the learning curves every run's `progress.csv`, finished or not (a seed
still training shortens its line to the validations it has reached). A success rate is drawn
in percent on a fixed 0-100 % axis, the same in every figure; the hopper's return keeps an
automatic axis.
"""

from __future__ import annotations

import csv
from collections import defaultdict
from pathlib import Path
from typing import NamedTuple

import numpy as np

from hcp_bench.files import read_json


class NoRuns(ValueError):
    """No run under the folder matches what the plot needs."""


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _runs(runs: Path, split: str | None = None):
    """(directory, run.json, its line's label) of the runs under `runs` (of `split`); a
    DuplicateSeed where two would draw as the same seed of one line.

    A line (or a bar) is one algorithm on one task at one preset, budget, version, config and
    robots (split and bank hashes), as a leaderboard row is: seed 0 at `smoke` and seed 0 at
    `cpu` are two lines, not one seed claimed twice. The label is the algorithm's name, with
    what tells its lines apart where it has several."""
    from hcp_bench.leaderboard.build import claim_seed

    found = [(path.parent, read_json(path, PLOT_NEEDS)) for path in sorted(Path(runs).glob("**/run.json"))]
    found = [(directory, info) for directory, info in found if split is None or info.get("split") == split]
    labels = _labels([_arm(info) for _, info in found])
    claimed: dict[tuple, Path] = {}
    for directory, info in found:
        label = labels[_arm(info)]
        key = (label, info.get("split"), info.get("task"), info.get("seed"))
        claim_seed(claimed, key, directory, key[3], f"{label} on {key[1]}")
        yield directory, info, label


PLOT_NEEDS = frozenset({"algorithm", "split", "task", "preset", "seed", "budget"})
"""What the plots read from each `run.json` (a file without one is broken: one line)."""


Arm = tuple[tuple[str, object], ...]
"""What one line (or bar) stands for, hashable: the (column, value) pairs a leaderboard row is
keyed by, but the pool and its protocol (`run_key_fields`)."""


def _arm(info: dict) -> Arm:
    from hcp_bench.leaderboard.build import run_key_fields

    return tuple(run_key_fields(info).items())


def _labels(arms: list[Arm]) -> dict[Arm, str]:
    """Each arm's label: its algorithm, with what tells it from the algorithm's other arms
    (the task; the preset and budget; the version; the policy tested; the robots' hashes; the
    config's hash)."""
    labels = {}
    fields_of = {arm: dict(arm) for arm in set(arms)}
    for arm, fields in fields_of.items():
        siblings = [other for other in fields_of.values() if other["algorithm"] == fields["algorithm"]]

        def differ(*columns: str, siblings=siblings) -> bool:
            return len({tuple(other[column] for column in columns) for other in siblings}) > 1

        parts = []
        if differ("task"):
            parts.append(str(fields["task"]))
        if differ("preset", "budget_episodes", "budget_steps"):
            episodes, steps = fields["budget_episodes"], fields["budget_steps"]
            parts.append(
                f"{fields['preset']}, " + (f"{episodes} episodes" if episodes is not None else f"{steps} steps")
            )
        if differ("distribution_version"):
            parts.append(f"version {fields['distribution_version']}")
        if differ("test_policy"):
            parts.append(f"tests {fields['test_policy']}")
        if differ("split_sha256", "bank_sha256"):
            parts.append(f"robots {str(fields['split_sha256'])[:7]}/{str(fields['bank_sha256'])[:7]}")
        but_config = {
            tuple(value for column, value in other.items() if column != "config_sha256") for other in siblings
        }
        if len(but_config) < len(siblings):  # two alike but for the config
            parts.append(f"config {fields['config_sha256'][:7]}")
        labels[arm] = f"{fields['algorithm']} ({', '.join(parts)})" if parts else str(fields["algorithm"])
    return labels


def _percent(metric: str) -> tuple[float, str]:
    return (100.0, "success (%)") if metric == "success" else (1.0, "return")


def _score_axis(axes, metric: str) -> None:
    """A success rate on a fixed 0-100 % axis, so that figures compare at a glance (and a low
    curve is not blown up to fill its panel); a return (the hopper's) keeps the automatic one."""
    if metric == "success":
        axes.set_ylim(0.0, 100.0)


class Curve(NamedTuple):
    """One line of `learning_curves`: the seeds' mean count at each validation they all reached,
    and each seed's score there (seeds x points)."""

    x: np.ndarray
    scores: np.ndarray


def curve_lines(runs: Path, split: str, pool: str = "val") -> tuple[str, str, dict[str, Curve]]:
    """(unit, metric, label -> Curve) of `learning_curves`.

    The x axis counts episodes where every run's budget does, else env steps (which every row
    of ours records). Seeds are matched validation by validation: the k-th row of each, at the
    mean of their counts (a run's count passes its validation's mark by a few steps or a
    rollout, differently for each seed); a line ends where its shortest seed does."""
    found: dict[str, list[list[dict[str, str]]]] = defaultdict(list)
    metric, units = "success", set()
    column = "val_score" if pool == "val" else f"{pool}_score"
    for directory, info, label in _runs(runs, split):
        path = directory / "progress.csv"
        if not path.is_file():
            continue
        with path.open() as stream:
            rows = list(csv.DictReader(stream))
        if not rows or column not in rows[0]:
            continue
        units.add("steps" if info["budget"].get("steps") is not None else "episodes")
        metric = rows[0]["val_metric"]
        found[label].append(rows)
    if not found:
        scored = "a progress.csv" if pool == "val" else f"{pool} scored as it trained (run --zero-shot {pool})"
        raise NoRuns(f"no run of split {split!r} with {scored} under {runs}")
    unit = "episodes" if units == {"episodes"} else "steps"
    curves = {}
    for label, seeds in found.items():
        points = min(len(rows) for rows in seeds)
        try:
            counts = [np.array([int(row[unit]) for row in rows], dtype=float) for rows in seeds]
        except ValueError:  # a blank count: a plug-in that counts its budget's unit only
            raise NoRuns(f"{label} does not count {unit}: plot it apart from runs budgeted in {unit}") from None
        x = np.array([seed[:points] for seed in counts])
        gaps = [np.diff(seed).min() for seed in counts if len(seed) > 1]  # each seed's interval, all its rows
        spacing = min(gaps) if gaps else x.mean()  # one row each: their counts themselves
        if np.any(np.ptp(x, axis=0) > spacing / 2):
            raise NoRuns(f"the seeds of {label} were validated at different {unit} counts: plot them apart")
        scores = np.array([[float(row[column]) for row in rows[:points]] for rows in seeds])
        curves[label] = Curve(x.mean(axis=0), scores)
    return unit, metric, curves


def learning_curves(runs: Path, split: str, out: Path, pool: str = "val") -> Path:
    unit, metric, curves = curve_lines(runs, split, pool)
    scale, label = _percent(metric)
    plt = _pyplot()
    figure, axes = plt.subplots(figsize=(7, 4.5))
    for name, curve in sorted(curves.items()):
        values = curve.scores * scale
        count = f"{len(values)} seed" + "s" * (len(values) != 1)
        line = axes.plot(curve.x, values.mean(axis=0), label=f"{name} ({count})")[0]
        if len(values) > 1:
            axes.fill_between(curve.x, values.min(axis=0), values.max(axis=0), color=line.get_color(), alpha=0.2)
    which = "validation" if pool == "val" else f"zero-shot {pool}"
    axes.set(xlabel=f"training {unit}", ylabel=f"{which} {label}", title=f"{split}: learning curves")
    _score_axis(axes, metric)
    axes.legend()
    axes.grid(alpha=0.3)
    return _save(figure, out)


class FinalResults(NamedTuple):
    """The final tests of a split's runs: (algorithm, pool) -> values pooled over its seeds."""

    scores: dict[tuple[str, str], list[float]]
    """Every trial's score."""
    distances: dict[tuple[str, str], list[float]]
    """Every episode's final distance (distance travelled on the hopper)."""
    lengths: dict[tuple[str, str], list[float]]
    """Every episode's length."""
    trial_means: set[str]
    """Algorithms with a result recorded before trials kept their episodes: their distances and
    lengths there are each trial's means."""
    pools: list[str]
    metric: str


def _final_results(runs: Path, split: str | None) -> FinalResults:
    scores, distances, lengths = defaultdict(list), defaultdict(list), defaultdict(list)
    trial_means, pools, metric = set(), [], "success"
    for directory, _, label in _runs(runs, split):
        path = directory / "evaluation.json"
        if not path.is_file():
            continue
        for result in read_json(path, {"results"})["results"]:
            key = (label, result["pool"])
            for trial in result["trials"]:
                scores[key].append(trial["score"])
                if trial.get("lengths"):
                    distances[key] += trial["distances"]
                    lengths[key] += trial["lengths"]
                else:  # recorded before trials kept their episodes
                    distances[key].append(trial["distance"])
                    lengths[key].append(trial["length"])
                    trial_means.add(label)
            metric = result["metric"]
            if result["pool"] not in pools:
                pools.append(result["pool"])
    return FinalResults(scores, distances, lengths, trial_means, pools, metric)


def zero_shot(runs: Path, split: str, out: Path) -> Path:
    results = _final_results(runs, split)
    scores, pools = results.scores, results.pools
    if not scores:
        raise NoRuns(f"no finished run of split {split!r} (with evaluation.json) under {runs}")
    algorithms = sorted({algorithm for algorithm, _ in scores})
    scale, label = _percent(results.metric)
    plt = _pyplot()
    figure, axes = plt.subplots(figsize=(min(14, max(6, 0.9 * len(pools) * len(algorithms))), 4.5))
    width = 0.8 / len(algorithms)
    for i, algorithm in enumerate(algorithms):
        means = [scale * np.mean(scores.get((algorithm, pool), [np.nan])) for pool in pools]
        errors = [scale * np.std(scores.get((algorithm, pool), [np.nan])) for pool in pools]
        positions = np.arange(len(pools)) + (i - (len(algorithms) - 1) / 2) * width
        axes.bar(positions, means, width, yerr=errors, capsize=3, label=algorithm)
    axes.set_xticks(np.arange(len(pools)), [pool.removeprefix("test:") for pool in pools])
    axes.set(xlabel="test pool (robot type)", ylabel=label, title=f"{split}: zero-shot, mean +- std over trials")
    _score_axis(axes, results.metric)
    axes.legend(loc="upper left", bbox_to_anchor=(1.0, 1.0))  # beside the bars, which reach the top
    axes.grid(axis="y", alpha=0.3)
    return _save(figure, out)


def damping_violins(runs: Path, out: Path) -> Path:
    results = _final_results(runs, "damping-stress")
    if not results.scores:
        raise NoRuns(f"no finished run of split 'damping-stress' under {runs}")
    algorithms = sorted({algorithm for algorithm, _ in results.scores})
    pools = results.pools
    scale, label = _percent(results.metric)
    plt = _pyplot()
    figure, (success, distance, length) = plt.subplots(1, 3, figsize=(16, 4.5))
    names = [pool.removeprefix("test:damping-") for pool in pools]
    width = 0.8 / len(algorithms)
    for i, algorithm in enumerate(algorithms):
        positions = np.arange(len(pools)) + (i - (len(algorithms) - 1) / 2) * width
        scores = [scale * np.asarray(results.scores.get((algorithm, pool), [np.nan])) for pool in pools]
        success.errorbar(
            positions, [s.mean() for s in scores], yerr=[s.std() for s in scores], fmt="o", capsize=3, label=algorithm
        )
        name = algorithm + " (trial means)" * (algorithm in results.trial_means)
        for axes, values in ((distance, results.distances), (length, results.lengths)):
            data = [np.asarray(values.get((algorithm, pool), [np.nan]), dtype=float) for pool in pools]
            parts = axes.violinplot(data, positions=positions, widths=width, showmedians=True)
            parts["bodies"][0].set_label(name)
    success.set(xlabel="damping range", ylabel=label, title="damping stress: success, mean +- std over trials")
    _score_axis(success, results.metric)
    distance.set(xlabel="damping range", ylabel="final distance (m)", title="damping stress: final distance")
    length.set(xlabel="damping range", ylabel="episode length (steps)", title="damping stress: episode length")
    for axes in (success, distance, length):
        axes.set_xticks(np.arange(len(pools)), names)
        axes.legend()
        axes.grid(alpha=0.3)
    return _save(figure, out)


def finetune_curves(directory: Path, out: Path) -> Path:
    plan_path = Path(directory) / "finetune.json"
    if not plan_path.is_file():
        raise NoRuns(f"{directory} is not a fine-tuning directory (it has no finetune.json)")
    from hcp_bench.runner.finetune import PLAN_NEEDS

    plan = read_json(plan_path, PLAN_NEEDS)
    unit = plan["schedule"]["unit"]
    plt = _pyplot()
    figure, axes = plt.subplots(figsize=(7, 4.5))
    metric = "success"
    for arm, label in (
        ("pretrained", f"{plan['algorithm']} fine-tuned"),
        ("scratch", f"{plan['algorithm']} from scratch"),
    ):
        path = Path(directory) / arm / "progress.csv"
        if not path.is_file():
            continue
        with path.open() as stream:
            rows = list(csv.DictReader(stream))
        if rows:
            metric = rows[0]["metric"]
            scale, _ = _percent(metric)
            axes.plot(
                [int(row[unit]) for row in rows], [scale * float(row["score"]) for row in rows], "o-", label=label
            )
    _, ylabel = _percent(metric)
    axes.set(xlabel=f"{unit} on {plan['pool']}", ylabel=ylabel, title=f"{plan['split']}: fine-tuning on {plan['pool']}")
    _score_axis(axes, metric)
    axes.legend()
    axes.grid(alpha=0.3)
    return _save(figure, out)


def _save(figure, out: Path) -> Path:
    from hcp_bench.files import atomic_path

    out = Path(out)
    with atomic_path(out) as temporary:
        figure.tight_layout()
        figure.savefig(temporary, format="png", dpi=120)
    _pyplot().close(figure)
    return out
