"""The leaderboard's statistics as the benchmark defines them: the IQM of the seeds' scores with
scipy's 95 % percentile bootstrap interval (2,000 resamples, seed 0), so that two builds of the
same runs write the same board, byte for byte."""

import numpy as np
import pytest
from scipy.stats import bootstrap, trim_mean

from hcp_bench.leaderboard import build, leaderboard_rows
from hcp_bench.leaderboard.build import iqm_interval
from tests.leaderboard.test_build import _fake_run

SCORES = [0.95, 0.02, 0.61, 0.37, 0.83, 0.43, 0.01, 0.52, 0.58, 0.31, 0.66, 0.74]
"""Twelve seeds' scores, skewed by 0.01 and 0.02: their mean (0.505) is not their IQM (0.528)."""


def _scipy_interval(scores, seed=0):
    """The interval as the definition states it, computed by scipy on its own."""
    result = bootstrap(
        (np.asarray(scores),),
        lambda sample, axis=-1: trim_mean(sample, 0.25, axis=axis),
        n_resamples=2000,
        confidence_level=0.95,
        method="percentile",
        rng=np.random.default_rng(seed),
    )
    return result.confidence_interval.low, result.confidence_interval.high


def test_the_point_is_the_interquartile_mean():
    middle = sorted(SCORES)[3:9]  # a quarter of twelve trimmed at each end
    point, _, _ = iqm_interval(SCORES)
    assert point == pytest.approx(np.mean(middle)) == pytest.approx(3.17 / 6)
    assert abs(point - np.mean(SCORES)) > 0.02


def test_the_interval_is_scipys_percentile_bootstrap_of_the_iqm_with_seed_0():
    point, low, high = iqm_interval(SCORES)
    assert (low, high) == pytest.approx(_scipy_interval(SCORES), rel=1e-12, abs=1e-12)
    assert low < point < high
    around_the_mean = bootstrap(
        (np.asarray(SCORES),), np.mean, n_resamples=2000, method="percentile", rng=np.random.default_rng(0)
    ).confidence_interval
    assert (low, high) != pytest.approx((around_the_mean.low, around_the_mean.high), abs=1e-3)


def test_the_interval_is_the_same_every_time():
    assert iqm_interval(SCORES) == iqm_interval(SCORES) == iqm_interval(list(SCORES))


def _runs(root):
    """One finished run per seed, two trials each, whose means are SCORES."""
    for seed, score in enumerate(SCORES):
        _fake_run(root, f"hcp-e-seed{seed}", seed, [score - 0.05, score + 0.05])
    return root


def test_a_row_holds_the_interval_of_its_seeds_scores(tmp_path):
    (row,) = leaderboard_rows(_runs(tmp_path / "runs"))
    low, high = _scipy_interval([np.mean([s - 0.05, s + 0.05]) for s in SCORES])
    assert row["iqm"] == pytest.approx(3.17 / 6, abs=1e-6)
    assert (row["iqm_low"], row["iqm_high"]) == (round(low, 6), round(high, 6))


def test_two_builds_of_the_same_runs_write_the_same_board(tmp_path):
    runs = _runs(tmp_path / "runs")
    boards = [build(runs, tmp_path / f"boards{k}", report=lambda line: None)["reacher"] for k in range(3)]
    contents = [board.read_bytes() for board in boards]
    assert contents[0] == contents[1] == contents[2]
