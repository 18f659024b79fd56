"""`hcp-bench run --test-workers N`: the final test's pools side by side in worker processes."""

import json
import shutil

import pytest

import hcp_bench.runner
from hcp_bench.cli import main
from hcp_bench.runner import evaluation, pool_workers, reporting
from hcp_bench.runner.checkpoints import counts_of


def not_here(algorithm, split, pool, *args, **kwargs):
    raise AssertionError(f"{pool} was tested in the command's own process, not in a worker")


def test_the_final_test_in_two_worker_processes_equals_the_one_in_the_run_itself(tmp_path, capsys, monkeypatch):
    argv = ["run", "--algo", "ddpg-her", "--split", "reacher-E", "--episodes", "3", "--out", str(tmp_path)]
    assert main(argv) == 0
    directory = tmp_path / "ddpg-her-reacher-E-seed0"
    in_the_run = json.loads((directory / "evaluation.json").read_text())["results"]
    (directory / "evaluation.json").unlink()
    shutil.rmtree(directory / "tested")
    capsys.readouterr()

    monkeypatch.setattr(evaluation, "evaluate_pool", not_here)  # the spawned workers import their own
    assert main(["run", "--resume", str(directory), "--test-workers", "2"]) == 0
    pools = list(evaluation.pools_to_test("reacher-E"))
    assert json.loads((directory / "evaluation.json").read_text())["results"] == in_the_run
    assert sorted(path.name for path in (directory / "tested").iterdir()) == sorted(
        f"{pool.replace(':', '-')}.json" for pool in pools
    )
    out = capsys.readouterr().out
    assert f"testing {len(pools)} pools in 2 processes" in out and f"({len(pools)}/{len(pools)} pools)" in out

    monkeypatch.undo()
    evaluate = ["eval", "--run", str(directory), "--pool", "test:E,test:A", "--trials", "1", "--robots", "2", "--json"]
    assert main(evaluate) == 0
    here = json.loads(capsys.readouterr().out)
    monkeypatch.setattr(hcp_bench.runner, "evaluate_pool", not_here)  # what eval calls in its own process
    assert main([*evaluate, "--workers", "2"]) == 0
    assert json.loads(capsys.readouterr().out) == here


def test_a_pool_its_worker_left_no_result_for_is_tested_by_the_run_itself(tmp_path, capsys, monkeypatch):
    def a_worker_that_wrote_only_the_last(directory, request, task, pools, workers, report):
        policy = pool_workers.tested_policy_of(directory)
        pool_workers._final_test_of(directory, request, task, report, policy, pools[-1])

    tested, evaluate_pool = [], evaluation.evaluate_pool

    def counted(algorithm, split, pool, *args, **kwargs):
        tested.append(pool)
        return evaluate_pool(algorithm, split, pool, *args, **kwargs)

    monkeypatch.setattr(pool_workers, "final_test_in_workers", a_worker_that_wrote_only_the_last)
    monkeypatch.setattr(evaluation, "evaluate_pool", counted)
    monkeypatch.setattr(reporting, "PLAIN_PROGRESS_SECONDS", 0.0)  # a worker's minute line at every episode
    argv = ["run", "--algo", "zero-action", "--split", "reacher-E", "--episodes", "1", "--out", str(tmp_path)]
    assert main([*argv, "--test-workers", "2"]) == 0
    pools = list(evaluation.pools_to_test("reacher-E"))
    assert tested == [pools[-1], *pools[:-1]]  # the worker's pool once, by the worker
    out = capsys.readouterr().out
    assert all(f"{pool}: no result of its worker names the policy tested here" in out for pool in pools[:-1])
    assert f"{pools[-1]}: no result" not in out
    assert f"testing {pools[-1]}: episode 1/" in out  # the worker's line (only the worker tests it)
    results = json.loads((tmp_path / "zero-action-reacher-E-seed0" / "evaluation.json").read_text())["results"]
    assert [result["pool"] for result in results] == pools


def test_eval_of_a_row_that_learns_nothing_in_worker_processes_equals_it_in_one(capsys, monkeypatch):
    evaluate = ["eval", "--algo", "random", "--split", "reacher-E", "--trials", "1", "--robots", "2", "--json"]
    assert main(evaluate) == 0
    here = json.loads(capsys.readouterr().out)
    monkeypatch.setattr(hcp_bench.runner, "evaluate_pool", not_here)  # what eval calls in its own process
    assert main([*evaluate, "--workers", "3"]) == 0
    assert json.loads(capsys.readouterr().out) == here
    assert [result["pool"] for result in here["results"]] == list(evaluation.pools_to_test("reacher-E"))


def test_workers_below_one_are_one_line(tmp_path, capsys):
    argv = ["run", "--algo", "zero-action", "--split", "reacher-E", "--episodes", "1", "--out", str(tmp_path)]
    evaluate = ["eval", "--algo", "random", "--split", "reacher-E"]
    for command, option in ((argv, "--test-workers"), (evaluate, "--workers")):
        with pytest.raises(SystemExit) as exit:  # argparse's usage error
            main([*command, option, "0"])
        assert exit.value.code == 2
        assert f"argument {option}: expected 1 or more processes, got '0'" in capsys.readouterr().err
    assert not (tmp_path / "zero-action-reacher-E-seed0").exists()


def test_a_run_request_with_no_test_workers_is_refused():
    from hcp_bench.runner import RunRequest, plan_run

    with pytest.raises(ValueError, match="--test-workers 0: expected 1 or more processes"):
        plan_run(RunRequest(algorithm="zero-action", split="reacher-E", test_workers=0))


def test_eval_refuses_pools_tested_with_a_checkpoint_replaced_meanwhile(tmp_path, capsys, monkeypatch):

    argv = ["run", "--algo", "ddpg-her", "--split", "reacher-E", "--episodes", "2", "--out", str(tmp_path)]
    assert main(argv) == 0
    directory = tmp_path / "ddpg-her-reacher-E-seed0"

    def a_later_checkpoint_for_test_a(build, split, pools, task, workers, report, lines, **evaluation_settings):
        policy = build()
        results = [evaluation.evaluate_pool(policy, split, pool, task, **evaluation_settings) for pool in pools]
        counts = counts_of(policy)
        return results, [{**counts, "episodes": 7} if pool == "test:A" else counts for pool in pools]

    monkeypatch.setattr(pool_workers, "evaluate_in_workers", a_later_checkpoint_for_test_a)
    capsys.readouterr()
    evaluate = ["eval", "--run", str(directory), "--pool", "test:E,test:A", "--trials", "1", "--robots", "2"]
    assert main([*evaluate, "--workers", "2"]) == 2
    captured = capsys.readouterr()
    assert "its checkpoint was replaced while test:A were tested" in captured.err
    assert captured.out == ""  # no result of either checkpoint printed


def test_eval_workers_print_each_pools_episode_lines_as_one_process_does(capfd, monkeypatch):
    evaluate = ["eval", "--algo", "zero-action", "--split", "reacher-E", "--trials", "1", "--robots", "2"]
    evaluate += ["--pool", "test:A,test:E"]
    assert main(evaluate) == 0  # capfd is no terminal: plain lines
    here = [line for line in capfd.readouterr().err.splitlines() if "episodes" in line]
    assert here == ["  test:A: 2/2 episodes", "  test:E: 2/2 episodes"]
    monkeypatch.setattr(hcp_bench.runner, "evaluate_pool", not_here)  # the lines come from the workers
    assert main([*evaluate, "--workers", "2"]) == 0
    assert sorted(line for line in capfd.readouterr().err.splitlines() if "episodes" in line) == here
    assert main([*evaluate, "--workers", "2", "--quiet"]) == 0
    assert "episodes" not in capfd.readouterr().err


def test_an_episode_line_every_100_episodes_and_at_the_end(capsys):
    for done in range(1, 251):
        pool_workers.episode_line("test:E", done, 250)
    assert capsys.readouterr().err.splitlines() == [f"  test:E: {n}/250 episodes" for n in (100, 200, 250)]


def _nothing():
    return None


def _pool_or_failure(policy, pool):
    if pool == "test:broken":
        raise RuntimeError(f"{pool} broke in its worker")
    return pool


def test_a_workers_error_reaches_the_caller_with_its_message():
    lines = []
    with pytest.raises(RuntimeError, match="test:broken broke in its worker"):
        list(pool_workers.in_workers(_nothing, _pool_or_failure, ["test:A", "test:broken"], 2, lines.append))
    assert lines[0] == "testing 2 pools in 2 processes, a line as each is done: test:A, test:broken"


def test_a_workers_lines_go_to_the_runs_report_where_it_can_travel_else_to_print(tmp_path):
    from hcp_bench.runner.sweep import RunLog

    log = RunLog(tmp_path / "sweep.log")
    assert pool_workers._worker_report(log) is log  # a sweep's run log: the workers append to it
    for report in (print, [].append, lambda line: None):  # these would act in the worker's copy
        printed = pool_workers._worker_report(report)
        assert printed.func is print and printed.keywords == {"flush": True}


def _policy_of_a_later_checkpoint_after_the_first(markers, directory):
    """The run's tested policy; in the second worker, as if its checkpoint had been replaced by
    one an episode later (what a run still training does). The first worker waits for the
    second to be ready, so that each takes one pool."""
    import time

    policy = pool_workers.tested_policy_of(directory)
    try:
        with open(markers / "first", "x"):
            pass
    except FileExistsError:  # the second worker
        policy.episodes += 1
        (markers / "second").touch()
        return policy
    deadline = time.monotonic() + 120
    while not (markers / "second").exists() and time.monotonic() < deadline:
        time.sleep(0.05)
    return policy


def test_eval_workers_return_the_counts_of_the_policy_each_pool_was_tested_with(tmp_path):
    import functools

    argv = ["run", "--algo", "ddpg-her", "--split", "reacher-E", "--episodes", "2", "--out", str(tmp_path)]
    assert main(argv) == 0
    directory = tmp_path / "ddpg-her-reacher-E-seed0"
    build = functools.partial(_policy_of_a_later_checkpoint_after_the_first, tmp_path, directory)
    pools = ["test:A", "test:E"]
    results, counts = pool_workers.evaluate_in_workers(
        build, "reacher-E", pools, "reacher", 2, report=lambda line: None, trials=1, robots=2
    )
    assert [result.pool for result in results] == pools
    assert sorted(count["episodes"] for count in counts) == [2, 3]  # each pool names its own worker's policy
