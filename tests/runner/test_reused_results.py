"""The reference rows' test results depend on the robots, seeds, task and code alone, so a
split that tests the same robots as another reuses them (reacher-E and reacher-H test the same
nine pools)."""

import json

import pytest

from hcp_bench.algorithms import Budget, get_algorithm
from hcp_bench.runner import evaluate_pool, training_env_factory
from hcp_bench.runner.plan import RunRequest
from hcp_bench.runner.rundir import REUSED_RESULTS
from hcp_bench.runner.train import run_training


@pytest.mark.parametrize("name", ["zero-action", "random", "oracle"])
def test_a_reference_rows_result_on_a_pool_is_the_same_from_either_split_and_after_other_pools(name):
    algorithm_class = get_algorithm(name)
    results = []
    for split, before in (("reacher-E", None), ("reacher-H", "test:B")):
        algorithm = algorithm_class(
            algorithm_class.preset("smoke"), training_env_factory(algorithm_class, split, "reacher")
        )
        if before:  # another pool first: the result must not depend on it
            evaluate_pool(algorithm, split, before, "reacher", trials=1, robots=2)
        results.append(evaluate_pool(algorithm, split, "test:A", "reacher", trials=2, robots=2))
    assert results[0].trials == results[1].trials


def _evaluation(out, name, split):
    return json.loads((out / f"{name}-{split}-seed0" / "evaluation.json").read_text())


def test_a_second_split_reuses_the_results_of_the_pools_it_shares(tmp_path, monkeypatch):
    monkeypatch.setattr("hcp_bench.runner.final_test.git_commit", lambda: "0123abc")
    lines = []
    for split in ("reacher-E", "reacher-H"):
        run_training(RunRequest(algorithm="zero-action", split=split, out=tmp_path), report=lines.append)
    first, second = _evaluation(tmp_path, "zero-action", "reacher-E"), _evaluation(tmp_path, "zero-action", "reacher-H")
    assert first["reused_pools"] == [] and sorted(second["reused_pools"]) == sorted(r["pool"] for r in first["results"])
    by_pool = {r["pool"]: r for r in first["results"]}
    for result in second["results"]:
        assert result["split"] == "reacher-H" and result["trials"] == by_pool[result["pool"]]["trials"]
    assert sum("reused" in line for line in lines) == 9


def test_nothing_is_reused_from_a_checkout_with_changes_or_for_a_learned_policy(tmp_path, monkeypatch):
    monkeypatch.setattr("hcp_bench.runner.final_test.git_commit", lambda: "0123abc+dirty")
    for split in ("reacher-E", "reacher-H"):
        run_training(RunRequest(algorithm="zero-action", split=split, out=tmp_path), report=lambda line: None)
    assert _evaluation(tmp_path, "zero-action", "reacher-H")["reused_pools"] == []
    assert not (tmp_path / REUSED_RESULTS).exists()
    monkeypatch.setattr("hcp_bench.runner.final_test.git_commit", lambda: "0123abc")  # clean, but a learned policy
    learned = tmp_path / "learned"
    for split in ("reacher-E", "reacher-H"):
        request = RunRequest(algorithm="hcp-e", split=split, budget=Budget(episodes=1), out=learned)
        run_training(request, report=lambda line: None)
    assert _evaluation(learned, "hcp-e", "reacher-H")["reused_pools"] == []
    assert not (learned / REUSED_RESULTS).exists()


def test_the_time_left_counts_only_the_pools_still_to_run(tmp_path, monkeypatch):
    """A sweep's second split tests its shared pools in no time: the final test's lines count
    the pools it will really run, not every pool after this one."""
    monkeypatch.setattr("hcp_bench.runner.final_test.git_commit", lambda: "0123abc")
    monkeypatch.setattr("hcp_bench.runner.reporting.PLAIN_PROGRESS_SECONDS", 0.0)  # a line after every episode
    run_training(RunRequest(algorithm="zero-action", split="reacher-E", out=tmp_path), report=lambda line: None)
    for stored in (tmp_path / REUSED_RESULTS).iterdir():  # two pools not yet tested from reacher-H's side
        if json.loads(stored.read_text())["pool"] in ("test:C", "test:G"):
            stored.unlink()
    lines = []
    run_training(RunRequest(algorithm="zero-action", split="reacher-H", out=tmp_path), report=lines.append)
    testing = [line for line in lines if line.startswith("testing ")]
    assert {line.split()[1] for line in testing} == {"test:C:", "test:G:"}
    assert testing[0].endswith(" min left, 1 more pool after it")
    assert testing[-1].startswith("testing test:G: ") and testing[-1].endswith(" min left")
    assert sum("reused" in line for line in lines) == 7


def test_a_pool_another_run_tested_meanwhile_is_reused_not_tested_again(tmp_path, monkeypatch):
    """Two reference runs of a sweep share pools: what one stores while the other tests an
    earlier pool is read when the other comes to it (a pool takes up to hours)."""
    from hcp_bench.runner import evaluation

    monkeypatch.setattr("hcp_bench.runner.final_test.git_commit", lambda: "0123abc")
    run_training(RunRequest(algorithm="zero-action", split="reacher-E", out=tmp_path), report=lambda line: None)
    kept = {}
    for stored in (tmp_path / REUSED_RESULTS).iterdir():
        pool = json.loads(stored.read_text())["pool"]
        if pool in ("test:C", "test:G"):
            kept[pool] = (stored, stored.read_text())
            stored.unlink()
    real, tested = evaluation.evaluate_pool, []

    def another_run_stores_test_g(algorithm, split, pool, *args, **kwargs):
        tested.append(pool)
        path, text = kept["test:G"]
        path.write_text(text)  # the other run finished test:G while this one tests test:C
        return real(algorithm, split, pool, *args, **kwargs)

    monkeypatch.setattr(evaluation, "evaluate_pool", another_run_stores_test_g)
    lines = []
    run_training(RunRequest(algorithm="zero-action", split="reacher-H", out=tmp_path), report=lines.append)
    assert tested == ["test:C"] and any(line.startswith("test:G: reused") for line in lines)


def test_a_resumed_reference_row_says_it_goes_on_with_its_final_test(tmp_path, capsys):
    from hcp_bench.cli import main

    argv = ["run", "--algo", "zero-action", "--split", "reacher-E", "--out", str(tmp_path)]
    assert main(argv) == 0
    directory = tmp_path / "zero-action-reacher-E-seed0"
    (directory / "evaluation.json").unlink()
    capsys.readouterr()
    assert main(["run", "--resume", str(directory)]) == 0
    out = capsys.readouterr().out
    assert f"resuming {directory} at its final test (it trains nothing)" in out and "?" not in out


def test_a_killed_writes_temporary_among_the_shared_results_is_removed_once_it_is_old(tmp_path, monkeypatch):
    """Other runs write there at any time, so only a temporary left an hour ago is a kill's."""
    import os
    import time

    from tests.test_files import killed_mid_write

    monkeypatch.setattr("hcp_bench.runner.final_test.git_commit", lambda: "0123abc")
    shared = tmp_path / REUSED_RESULTS
    (old,) = killed_mid_write(shared / "old.json")
    (recent,) = killed_mid_write(shared / "recent.json")  # as a live write of another run
    os.utime(old, (time.time() - 7200, time.time() - 7200))
    run_training(RunRequest(algorithm="zero-action", split="reacher-E", out=tmp_path), report=lambda line: None)
    assert not old.exists() and recent.exists()
