"""The paper's test protocol: trials of robots forced by id, scored as the env scores them,
and `hcp-bench eval` on trained runs and on the rows that need no training."""

import json

import numpy as np
import pytest

from hcp_bench.algorithms import get_algorithm
from hcp_bench.cli import main
from hcp_bench.envs.hopper import zero_action_return
from hcp_bench.robots.splits import load_split
from hcp_bench.runner import evaluate_pool, pools_to_test, trial_robots
from hcp_bench.runner.evaluation import HOPPER_TEST_STEPS, PoolResult, evaluation_env


def test_trials_are_consecutive_blocks_of_the_pool_and_wrap_round_a_small_one():
    ids = [spec.robot_id for spec in load_split("reacher-E").robots("test:E")]
    blocks = trial_robots("reacher-E", "test:E", trials=10, robots=100)
    assert [list(block) for block in blocks] == [ids[k * 100 : (k + 1) * 100] for k in range(10)]
    assert len({robot for block in blocks for robot in block}) == 1000  # disjoint: the 1000 test robots
    wrapped = trial_robots("reacher-E", "test:E", trials=3, robots=len(ids) // 2 + 1)
    assert wrapped[2][0] == ids[(2 * (len(ids) // 2 + 1)) % len(ids)]
    with pytest.raises(ValueError, match="at least 1"):
        trial_robots("reacher-E", "test:E", trials=0, robots=10)
    damping = trial_robots("damping-stress", "test:damping-30-40", trials=10, robots=100)
    assert len(set(damping)) == 1 and len(set(damping[0])) == 100  # its 100 robots, ten times
    with pytest.raises(ValueError, match="holds 100 robots: a trial of 101 would repeat some"):
        trial_robots("damping-stress", "test:damping-30-40", trials=1, robots=101)


class _Recording:
    """Zero action, noting which robot the env holds at every step."""

    def __init__(self, algorithm):
        self.algorithm, self.seen = algorithm, []

    def agent(self, env):
        inner = self.algorithm.agent(env)
        seen = self.seen

        class Agent:
            def act(self, observation):
                seen.append(env.unwrapped.robot_spec.robot_id)
                return inner.act(observation)

        return Agent()

    hardware = None


def test_a_hopper_trial_scores_the_mean_return_of_its_named_robots():
    zero = get_algorithm("zero-action")
    algorithm = zero(zero.preset("paper"), lambda i=0: evaluation_env(zero, "hopper", "test:hopper", "hopper"))
    recording = _Recording(algorithm)
    result = evaluate_pool(recording, "hopper", "test:hopper", "hopper", trials=2, robots=2, seed=5)
    blocks = trial_robots("hopper", "test:hopper", trials=2, robots=2)
    assert [trial.robots for trial in result.trials] == blocks
    assert set(recording.seen) == {robot for block in blocks for robot in block}
    for k, trial in enumerate(result.trials):  # an independent computation of the same episodes
        expected = [
            zero_action_return(robot, steps=HOPPER_TEST_STEPS, seed=5 + 2 * k + j)
            for j, robot in enumerate(trial.robots)
        ]
        assert trial.score == pytest.approx(np.mean([e.episode_return for e in expected]))
        assert trial.length == pytest.approx(np.mean([e.steps for e in expected]))
        assert trial.lengths == tuple(e.steps for e in expected)  # each episode's, in the robots' order
        assert len(trial.distances) == 2 and trial.distance == pytest.approx(np.mean(trial.distances))
    assert result.metric == "return" and result.mean == pytest.approx(np.mean([t.score for t in result.trials]))


def test_the_oracle_solves_a_reacher_trial_and_the_result_names_pool_and_seed():
    oracle = get_algorithm("oracle")
    algorithm = oracle(oracle.preset("paper"), lambda i=0: evaluation_env(oracle, "reacher-E", "test:E", "reacher"))
    result = evaluate_pool(algorithm, "reacher-E", "test:E", "reacher", trials=2, robots=3)
    assert result.metric == "success" and result.mean == 1.0 and result.std == 0.0
    assert all(trial.distance < 0.02 and trial.length < 200 for trial in result.trials)  # ends at success
    for trial in result.trials:  # every episode's final distance and length, as the trial's means average them
        assert len(trial.distances) == len(trial.lengths) == 3 and max(trial.distances) < 0.02
        assert trial.distance == pytest.approx(np.mean(trial.distances))
        assert trial.length == pytest.approx(np.mean(trial.lengths)) and max(trial.lengths) < 200
    data = result.to_dict()
    assert PoolResult.from_dict(json.loads(json.dumps(data))) == result  # as evaluation.json holds it
    means_only = [{k: v for k, v in trial.items() if k not in ("distances", "lengths")} for trial in data["trials"]]
    assert PoolResult.from_dict({**data, "trials": means_only}).trials[0].lengths == ()  # as recorded before 2026-12-18
    assert data["pool"] == "test:E" and data["seed"] == 0 and len(data["trials"][1]["robots"]) == 3
    assert "success 100.0 +- 0.0 %" in result.summary()
    assert pools_to_test("reacher-E")[0] == "test:E" and "train" not in pools_to_test("reacher-E")


def test_eval_tests_a_trained_run_and_prints_json(tmp_path, capsys):
    train = ["run", "--algo", "hcp-e", "--split", "reacher-E", "--episodes", "1", "--out", str(tmp_path)]
    assert main(train) == 0
    capsys.readouterr()
    run = tmp_path / "hcp-e-reacher-E-seed0"
    argv = ["eval", "--run", str(run), "--pool", "test:e,VAL,held-out", "--trials", "2", "--robots", "1", "--json"]
    assert main(argv) == 0  # any case; test:E named twice (held-out) is tested once
    output = json.loads(capsys.readouterr().out)
    assert output["algorithm"] == "hcp-e" and [r["pool"] for r in output["results"]] == ["test:E", "val"]
    assert all(0.0 <= r["mean"] <= 1.0 and len(r["trials"]) == 2 for r in output["results"])


@pytest.mark.parametrize(
    "argv, message",
    [
        (["eval", "--algo", "hcp-e", "--split", "reacher-E"], "learns: give the run directory"),
        (["eval", "--run", "no/such/run"], "is not a run directory"),
        (["eval", "--algo", "oracle", "--split", "reacher-E", "--pool", "test:Z"], "no pool 'test:Z'"),
        (["eval", "--algo", "orakle", "--split", "reacher-E"], "oracle"),
        (["eval", "--algo", "oracle"], "give --run DIR, or --algo and --split"),
        (["eval", "--algo", "oracle", "--split", "hopper"], "oracle acts on manipulator tasks; hopper is"),
        (["eval", "--algo", "zero-action", "--split", "reacher-E", "--pool", "test:E,test:Q"], "no pool 'test:Q'"),
        (["eval", "--algo", "oracle", "--split", "reacher-E", "--pool", "tset:e"], "did you mean test:E"),
        (["eval", "--algo", "zero-action", "--split", "hopper", "--hopper-steps", "0"], "hopper steps must be"),
        (
            ["eval", "--algo", "zero-action", "--split", "damping-stress", "--trials", "1", "--robots", "101"],
            "holds 100 robots: a trial of 101 would repeat some",
        ),
    ],
)
def test_eval_reports_bad_input_in_one_line(argv, message, capsys):
    assert main(argv) == 2
    error = capsys.readouterr().err
    assert message in error and "Traceback" not in error


def test_eval_reproduces_a_random_rows_run_of_another_seed(tmp_path, capsys):
    argv = ["run", "--algo", "random", "--split", "hopper", "--seed", "3", "--steps", "1", "--out", str(tmp_path)]
    assert main(argv) == 0  # smoke: one trial of two robots per pool, reset seeds from 0
    (row,) = json.loads((tmp_path / "random-hopper-seed3" / "evaluation.json").read_text())["results"]
    capsys.readouterr()
    argv = ["eval", "--algo", "random", "--split", "hopper", "--pool", "held-out", "--trials", "1", "--robots", "2"]
    assert main([*argv, "--algo-seed", "3", "--json"]) == 0
    (again,) = json.loads(capsys.readouterr().out)["results"]
    assert again["pool"] == row["pool"] == "test:hopper"
    assert again["trials"] == row["trials"]  # the same robots, starts and actions: the same returns
    assert main([*argv, "--algo-seed", "4", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["results"][0]["trials"] != row["trials"]
    assert main(["eval", "--run", str(tmp_path / "random-hopper-seed3"), "--algo-seed", "3"]) == 2
    assert "--algo-seed is for a row built here" in capsys.readouterr().err


def test_eval_refuses_a_run_of_another_algorithm(tmp_path, capsys):
    assert main(["run", "--algo", "zero-action", "--split", "hopper", "--steps", "1", "--out", str(tmp_path)]) == 0
    assert main(["eval", "--run", str(tmp_path / "zero-action-hopper-seed0"), "--algo", "random"]) == 2
    assert "holds a run of 'zero-action', not 'random'" in capsys.readouterr().err
