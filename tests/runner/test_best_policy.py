"""`--test-policy best-val`: the final test tests the checkpoint of the best validation row, as
the authors test their `model_best.pth`, and a kill anywhere leaves that checkpoint right."""

import csv
import json
import os

import pytest

from hcp_bench.cli import TEST_POLICY_CHOICES, main
from hcp_bench.leaderboard.build import KEY_DEFAULTS
from hcp_bench.runner import evaluation, plan, train
from hcp_bench.runner.checkpoints import best_row
from hcp_bench.runner.plan import DEFAULT_TEST_POLICY, TEST_POLICIES
from hcp_bench.runner.rundir import load_run

RUN = ["run", "--algo", "ddpg-her", "--split", "reacher-E", "--episodes", "15", "--test-policy", "best-val"]
"""Three rows (every 5 episodes under `smoke`)."""


def _row(score, distance="", metric="success"):
    return {"val_score": str(score), "val_distance": str(distance), "val_metric": metric}


def test_the_best_row_has_the_highest_score_then_on_a_manipulator_the_nearest_then_the_earliest():
    assert best_row([]) is None
    assert best_row([_row(0.1, 0.3), _row(0.4, 0.9), _row(0.2, 0.1)]) == 1
    assert best_row([_row(0.0, 0.5), _row(0.0, 0.2), _row(0.0, 0.4)]) == 1  # ties: the authors' distance
    assert best_row([_row(0.3, 0.2), _row(0.3, 0.2)]) == 0
    assert best_row([_row(0.3), _row(0.3, 0.4)]) == 1  # blank (a row from before the column): farthest
    assert best_row([_row("nan", 0.1), _row(0.0, 0.9)]) == 1
    hopper = [_row(900, 3.0, "return"), _row(900, 1.0, "return")]  # distance travelled: no tie-break
    assert best_row(hopper) == 0


@pytest.fixture
def scripted_validation(monkeypatch):
    """Validation scores by episodes trained (the final test runs as it is): which row is best
    is then the test's to say, not the seed's."""
    real, scores = evaluation.evaluate_pool, {}

    def evaluate(algorithm, split, pool, task, **kwargs):
        result = real(algorithm, split, pool, task, **kwargs)
        if pool != "val":
            return result
        trial = evaluation.TrialResult(result.trials[0].robots, scores[algorithm.episodes], 0.5, 200.0)
        return evaluation.PoolResult(result.split, pool, task, result.metric, result.seed, (trial,))

    monkeypatch.setattr(evaluation, "evaluate_pool", evaluate)
    return scores


def _progress(directory):
    with (directory / "progress.csv").open() as stream:
        return list(csv.DictReader(stream))


def test_the_final_test_tests_the_best_validations_checkpoint(tmp_path, scripted_validation, capsys):
    scripted_validation.update({5: 0.2, 10: 0.6, 15: 0.4})
    assert main([*RUN, "--quiet", "--out", str(tmp_path)]) == 0
    lines = [line for line in capsys.readouterr().out.splitlines() if " val success " in line]  # a row's line
    assert ["best so far" in line for line in lines] == [True, True, False]  # the rows of 0.2, 0.6 and 0.4
    directory = tmp_path / "ddpg-her-reacher-E-seed0"
    assert json.loads((directory / "best.json").read_text())["row"] == 2
    finished = json.loads((directory / "evaluation.json").read_text())
    assert finished["test_policy"] == "best-val" and finished["episodes"] == 15
    assert finished["tested_counts"] == {"episodes": 10, "steps": 2000}  # row 2's policy, not the last
    kept = sorted((directory / "tested").glob("*.json"))
    assert len(kept) == 9 and all(json.loads(k.read_text())["policy"]["counts"]["episodes"] == 10 for k in kept)
    assert load_run(directory, tested=True)[0].episodes == 10  # what `eval --run` tests
    capsys.readouterr()
    assert main(["eval", "--run", str(directory), "--pool", "test:E", "--trials", "1", "--robots", "2", "--json"]) == 0
    tested = json.loads(capsys.readouterr().out)["tested"]
    assert tested["checkpoint"] == str(directory / "best.pt") and tested["episodes"] == 10
    assert load_run(directory)[0].episodes == 15  # what a resume goes on from
    assert json.loads((directory / "run.json").read_text())["protocol"]["test_policy"] == "best-val"


def test_the_best_checkpoint_is_a_link_while_it_is_the_last_and_a_copy_for_a_save_of_its_own(
    tmp_path, scripted_validation, monkeypatch
):
    from hcp_baselines.ddpg_her.algorithm import DdpgHer

    scripted_validation.update({5: 0.2, 10: 0.4, 15: 0.6})
    assert main([*RUN, "--out", str(tmp_path / "linked")]) == 0
    directory = tmp_path / "linked" / "ddpg-her-reacher-E-seed0"
    assert os.path.samefile(directory / "best.pt", directory / "checkpoint.pt")  # no copy of hundreds of MB
    real = DdpgHer.save
    monkeypatch.setattr(DdpgHer, "save", lambda self, path: real(self, path))  # a plug-in's own save
    assert main([*RUN, "--out", str(tmp_path / "copied")]) == 0
    directory = tmp_path / "copied" / "ddpg-her-reacher-E-seed0"
    assert not os.path.samefile(directory / "best.pt", directory / "checkpoint.pt")
    assert (directory / "best.pt").read_bytes() == (directory / "checkpoint.pt").read_bytes()


def test_a_kill_between_the_best_rows_checkpoint_and_its_link_is_mended_on_resume(
    tmp_path, scripted_validation, monkeypatch
):
    scripted_validation.update({5: 0.2, 10: 0.6, 15: 0.4})
    real, calls = train.keep_best, []

    def killed_at_the_second(algorithm, directory, rows):
        calls.append(len(rows))
        if len(calls) == 2:  # row 2, the best, is checkpointed; best.pt is still row 1's
            raise RuntimeError("killed")
        real(algorithm, directory, rows)

    monkeypatch.setattr(train, "keep_best", killed_at_the_second)
    with pytest.raises(RuntimeError, match="killed"):
        main([*RUN, "--out", str(tmp_path)])
    directory = tmp_path / "ddpg-her-reacher-E-seed0"
    assert json.loads((directory / "best.json").read_text())["row"] == 1
    assert main(["run", "--resume", str(directory)]) == 0
    assert [int(row["episodes"]) for row in _progress(directory)] == [5, 10, 15]
    assert json.loads((directory / "evaluation.json").read_text())["tested_counts"]["episodes"] == 10


def test_fine_tuning_goes_on_from_the_policy_the_run_tests(tmp_path, scripted_validation):
    scripted_validation.update({5: 0.6, 10: 0.2})
    assert main([*RUN[:5], "--episodes", "10", *RUN[7:], "--out", str(tmp_path)]) == 0
    run = tmp_path / "ddpg-her-reacher-E-seed0"
    argv = ["finetune", "--run", str(run), "--pool", "test:E", "--episodes", "1", "--robots", "1", "--no-scratch"]
    assert main(argv) == 0
    plan = json.loads((run / "finetune" / "test-E" / "finetune.json").read_text())
    assert plan["start"]["episodes"] == 5 and plan["checkpoint"] == "best.pt"  # row 1's policy, not the last


def test_a_best_checkpoint_that_is_not_the_best_rows_is_one_line_on_resume(tmp_path, scripted_validation, capsys):
    scripted_validation.update({5: 0.6, 10: 0.2, 15: 0.4})
    assert main([*RUN[:5], "--episodes", "10", *RUN[7:], "--out", str(tmp_path)]) == 0
    directory = tmp_path / "ddpg-her-reacher-E-seed0"
    (directory / "evaluation.json").unlink()  # as if stopped in its final test
    record = json.loads((directory / "best.json").read_text())
    assert record["row"] == 1
    for wrong, said in (
        ({**record, "row": 2, **_progress(directory)[1]}, "names row 2, and best.pt is the file it names"),
        (record, "names row 1, and best.pt is another file"),
    ):
        (directory / "best.json").write_text(json.dumps(wrong))
        if wrong is record:  # the row is right, the file is not
            (directory / "best.pt").unlink()
            (directory / "best.pt").write_bytes((directory / "checkpoint.pt").read_bytes())
        capsys.readouterr()
        assert main(["run", "--resume", str(directory)]) == 2
        error = capsys.readouterr().err.strip()
        assert "should be the checkpoint of row 1 of progress.csv" in error and said in error
        assert len(error.splitlines()) == 1


def test_an_algorithm_that_learns_nothing_has_one_policy_and_records_last(tmp_path):
    argv = ["run", "--algo", "zero-action", "--split", "reacher-E", "--episodes", "1", "--test-policy", "best-val"]
    assert main([*argv, "--out", str(tmp_path)]) == 0
    directory = tmp_path / "zero-action-reacher-E-seed0"
    assert json.loads((directory / "run.json").read_text())["protocol"]["test_policy"] == "last"  # one board row
    assert main(["eval", "--run", str(directory), "--pool", "test:E", "--trials", "1", "--robots", "2"]) == 0


def test_the_command_line_offers_the_runners_test_policies():
    assert TEST_POLICY_CHOICES == TEST_POLICIES


def test_a_board_reads_a_row_without_a_test_policy_as_the_runners_default():
    protocol_default = plan.Protocol.__dataclass_fields__["test_policy"].default
    assert KEY_DEFAULTS["test_policy"] == DEFAULT_TEST_POLICY == protocol_default


def test_a_sweep_asks_each_run_for_its_test_policy(tmp_path):
    from hcp_bench.runner.sweep import sweep_requests

    (request,) = sweep_requests(["ddpg-her"], ["reacher-E"], [0], out=tmp_path, test_policy="best-val")
    assert request.sizes.test_policy == "best-val"
    (request,) = sweep_requests(["ddpg-her"], ["reacher-E"], [0], out=tmp_path)
    assert request.sizes.test_policy == "last"


def test_a_run_json_with_an_unknown_test_policy_is_one_line(tmp_path, capsys):
    argv = ["run", "--algo", "zero-action", "--split", "reacher-E", "--episodes", "1", "--out", str(tmp_path)]
    assert main(argv) == 0
    directory = tmp_path / "zero-action-reacher-E-seed0"
    (directory / "evaluation.json").unlink()
    run = json.loads((directory / "run.json").read_text())
    run["protocol"]["test_policy"] = "best-test"
    (directory / "run.json").write_text(json.dumps(run))
    capsys.readouterr()
    assert main(["run", "--resume", str(directory)]) == 2
    assert "test_policy 'best-test' is not one of ['last', 'best-val']" in capsys.readouterr().err
