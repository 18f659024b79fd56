"""Normalised scores: 0 at a pool's `random` row, 100 at its `oracle` row (as D4RL between random
and expert), on the committed rows, and their means over a split's held-out and seen pools."""

from pathlib import Path

import pytest

from hcp_bench.cli import main
from hcp_bench.leaderboard.build import read_rows
from hcp_bench.leaderboard.normalised import pool_aggregates, with_normalised

BOARDS = Path(__file__).parents[2] / "leaderboards"
ROWS = [row for path in sorted(BOARDS.glob("*.csv")) for row in read_rows(path)]


def _row(algorithm, split="reacher-E", pool="test:E", task="reacher"):
    """The committed row; of a learned one, the 10,000-episode run's (the campaign's 4,000 beside it)."""
    found = [r for r in ROWS if (r["algorithm"], r["split"], r["pool"], r["task"]) == (algorithm, split, pool, task)]
    (row,) = [r for r in found if len(found) == 1 or r["budget_episodes"] == "10000"]
    return row


def test_the_committed_oracle_rows_are_100_and_random_rows_0():
    oracle = [row for row in ROWS if row["algorithm"] == "oracle"]
    random = [row for row in ROWS if row["algorithm"] == "random" and row["task"] != "hopper"]
    assert len(oracle) == len(random) > 90
    assert {float(row["normalised"]) for row in oracle} == {100.0}
    assert {float(row["normalised"]) for row in random} == {0.0}


def test_hcp_e_on_the_held_out_reacher_type_is_its_mean_between_random_and_oracle():
    hcp_e, random, oracle = (_row(name) for name in ("hcp-e", "random", "oracle"))
    assert float(hcp_e["mean"]) == 0.783
    expected = (0.783 - float(random["mean"])) / (float(oracle["mean"]) - float(random["mean"])) * 100
    assert float(hcp_e["normalised"]) == pytest.approx(expected, abs=1e-3) == pytest.approx(80.289, abs=1e-3)


def test_the_hopper_has_no_oracle_and_so_no_normalised_score():
    hopper = [row for row in ROWS if row["task"] == "hopper"]
    assert hopper and all(row["normalised"] == "" for row in hopper)
    assert not any(row["algorithm"] == "oracle" for row in hopper)


def test_the_stored_scores_are_those_the_rows_give_now():
    assert [row["normalised"] for row in with_normalised(ROWS)] == [
        "" if row["normalised"] == "" else pytest.approx(float(row["normalised"]), abs=1e-9) for row in ROWS
    ]


def test_a_pool_is_normalised_by_the_reference_rows_of_its_own_protocol_only():
    random, oracle, hcp_e = (dict(_row(name)) for name in ("random", "oracle", "hcp-e"))
    smoke = {**oracle, "trials": "1", "robots": "2", "mean": "0.5"}  # a smoke oracle is no ceiling for 10 x 100
    rows = with_normalised([random, oracle, hcp_e, smoke])
    assert rows[2]["normalised"] == pytest.approx(80.289, abs=1e-3)
    assert rows[3]["normalised"] == ""  # no smoke `random` beside it
    older = {**random, "benchmark_version": "0.9"}  # another benchmark's floor
    assert with_normalised([older, oracle, hcp_e])[2]["normalised"] == ""
    level = {**oracle, "mean": random["mean"]}  # an oracle no better than random: no scale
    assert with_normalised([random, level, hcp_e])[2]["normalised"] == ""


def test_of_several_reference_rows_on_a_pool_the_one_with_the_most_seeds_counts():
    random, oracle, hcp_e = (dict(_row(name)) for name in ("random", "oracle", "hcp-e"))
    five = {**random, "seeds": "5", "seed_list": "0 1 2 3 4", "mean": "0.105", "preset": "paper"}
    rows = with_normalised([random, five, oracle, hcp_e])
    assert rows[0]["normalised"] == pytest.approx(-100 / 0.869 * 0.1, abs=1e-3)
    assert rows[1]["normalised"] == 0.0
    assert rows[3]["normalised"] == pytest.approx((0.783 - 0.105) / (0.974 - 0.105) * 100, abs=1e-3)


def test_the_aggregate_is_the_mean_on_the_held_out_pool_against_the_mean_over_the_seen_types_pools():
    reacher = [row for row in ROWS if row["task"] == "reacher"]
    aggregates = {(a["algorithm"], a["split"]): a for a in pool_aggregates(reacher)}
    hcp_e = aggregates[("hcp-e", "reacher-E")]
    assert (hcp_e["held_out"], hcp_e["held_out_pools"]) == (pytest.approx(80.289, abs=1e-3), 1)
    seen = [float(_row("hcp-e", pool=pool)["normalised"]) for pool in ("test:A", "test:B", "test:C", "test:D")]
    seen += [float(_row("hcp-e", pool=pool)["normalised"]) for pool in ("test:F", "test:G", "test:H", "test:I")]
    assert (hcp_e["seen"], hcp_e["seen_pools"]) == (pytest.approx(sum(seen) / 8), 8)
    assert (aggregates[("oracle", "reacher-E")]["held_out"], aggregates[("oracle", "reacher-E")]["seen"]) == (100, 100)
    novel = aggregates[("oracle", "novel")]  # two held-out types, J and fetch_like
    assert (novel["held_out_pools"], novel["seen_pools"]) == (2, 8)
    dynamics = aggregates[("oracle", "dynamics-only")]  # nothing held out: only its seen type's pool
    assert (dynamics["held_out"], dynamics["held_out_pools"], dynamics["seen_pools"]) == (None, 0, 1)
    assert not any(a["task"] == "hopper" for a in pool_aggregates(ROWS))


def test_the_markdown_export_prints_the_aggregates_after_the_rows(tmp_path):
    out = tmp_path / "reacher.md"
    argv = ["leaderboard", "export", "--boards", str(BOARDS), "--task", "reacher", "--format", "md"]
    assert main([*argv, "--out", str(out)]) == 0
    text = out.read_text()
    rows, aggregates = text.split("\nNormalised score (0: the pool's `random` row, 100: its `oracle` row)")
    assert "| reacher-E | test:E | hcp-e | cpu | 10000 episodes | 10 x 100 | 1 | last | 78.3 +- 3.7 % |" in rows
    assert "| 78.3 [n/a] % | 80.3 |  | `hcp-bench run --algo hcp-e " in rows  # one seed; clean and full
    hcp_e = "| reacher | reacher-E | hcp-e | cpu | 10000 episodes | 10 x 100 | last | 80.3 (1 pool) | 77.5 (8 pools) |"
    assert hcp_e in aggregates
    hopper = tmp_path / "hopper.md"
    assert main([*argv[:-4], "--task", "hopper", "--format", "md", "--out", str(hopper)]) == 0
    assert "none, as no pool here has both a `random` and an `oracle` row" in hopper.read_text()
