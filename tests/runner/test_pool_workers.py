"""`hcp-bench run --test-workers N`: the final test's pools side by side in worker processes."""

import json
import shutil

from hcp_bench.cli import main
from hcp_bench.runner import evaluation


def test_the_final_test_in_two_worker_processes_equals_the_one_in_the_run_itself(tmp_path, capsys, monkeypatch):
    argv = ["run", "--algo", "ddpg-her", "--split", "reacher-E", "--episodes", "3", "--out", str(tmp_path)]
    assert main(argv) == 0
    directory = tmp_path / "ddpg-her-reacher-E-seed0"
    in_the_run = json.loads((directory / "evaluation.json").read_text())["results"]
    (directory / "evaluation.json").unlink()
    shutil.rmtree(directory / "tested")
    capsys.readouterr()

    def not_here(algorithm, split, pool, *args, **kwargs):
        raise AssertionError(f"{pool} was tested in the run's own process")

    monkeypatch.setattr(evaluation, "evaluate_pool", not_here)  # the spawned workers import their own
    assert main(["run", "--resume", str(directory), "--test-workers", "2"]) == 0
    pools = list(evaluation.pools_to_test("reacher-E"))
    assert json.loads((directory / "evaluation.json").read_text())["results"] == in_the_run
    assert sorted(path.name for path in (directory / "tested").iterdir()) == sorted(
        f"{pool.replace(':', '-')}.json" for pool in pools
    )
    out = capsys.readouterr().out
    assert f"testing {len(pools)} pools in 2 processes" in out and f"({len(pools)}/{len(pools)} pools)" in out


def test_test_workers_below_one_is_one_line(tmp_path, capsys):
    argv = ["run", "--algo", "zero-action", "--split", "reacher-E", "--episodes", "1", "--out", str(tmp_path)]
    assert main([*argv, "--test-workers", "0"]) == 2
    assert "--test-workers 0: expected 1 or more processes" in capsys.readouterr().err
    assert not (tmp_path / "zero-action-reacher-E-seed0").exists()
