"""`hcp-bench run`: a registered algorithm trained on a split's training pool, saved with its provenance."""

import json

import pytest

from hcp_bench.algorithms import get_algorithm
from hcp_bench.algorithms.protocol import Algorithm
from hcp_bench.cli import main
from hcp_bench.robots.splits import load_split, split_sha256
from hcp_bench.runner.train import split_task, training_env_factory


def test_run_trains_and_saves_with_provenance(tmp_path, capsys):
    argv = ["run", "--algo", "zero-action", "--split", "reacher-E", "--episodes", "1", "--out", str(tmp_path)]
    assert main(argv) == 0
    directory = tmp_path / "zero-action-reacher-E-seed0"
    run = json.loads((directory / "run.json").read_text())
    assert run["algorithm"] == "zero-action" and run["distribution"] == "hcp-bench"
    assert run["split_sha256"] == split_sha256("reacher-E")
    assert run["bank_sha256"] == load_split("reacher-E").bank_sha256
    assert run["task"] == "reacher" and run["pool"] == "train" and run["budget"] == {"episodes": 1, "steps": None}
    assert "pybullet" in run["packages"] and run["device"] in ("cpu", "cuda")
    zero = get_algorithm("zero-action")
    zero.load(directory / "checkpoint.pt", training_env_factory(zero, "reacher-E", "reacher"))
    assert "saved" in capsys.readouterr().out


def test_run_refuses_to_overwrite_a_run(tmp_path, capsys):
    argv = ["run", "--algo", "random", "--split", "hopper", "--steps", "1", "--out", str(tmp_path)]
    assert main(argv) == 0
    assert main(argv) == 2
    assert "already holds a run" in capsys.readouterr().err


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--algo", "randon", "--split", "reacher-E"], "did you mean random"),
        (["--algo", "random", "--split", "novel"], "choose one with --task"),
        (["--algo", "random", "--split", "reacher-E", "--task", "hopper"], "not 'hopper'"),
        (["--algo", "random", "--split", "reacher-Q"], "unknown split"),
        (["--algo", "random", "--split", "reacher-E", "--episodes", "-1"], "count >= 0"),
    ],
)
def test_run_reports_bad_input_in_one_line(argv, message, tmp_path, capsys):
    assert main(["run", *argv, "--out", str(tmp_path)]) == 2
    assert message in capsys.readouterr().err


def test_a_split_with_several_tasks_takes_the_one_named():
    assert split_task("novel", "peg-fixed") == "peg-fixed"
    assert split_task("hopper", None) == "hopper"


def test_the_env_factory_adds_the_hardware_the_algorithm_asks_for():
    class NeedsKinematics(Algorithm):
        name = "needs-kinematics"
        conditions_on = "test"
        hardware = "kinematic"

        def train(self, budget, callback=None): ...

        def act(self, observation): ...

    env = training_env_factory(NeedsKinematics, "reacher-E", "reacher")(0)
    observation, info = env.reset(seed=0)
    assert observation["hardware"].shape == (48,)
    assert not info["robot_id"].startswith("E-")  # the training pool holds no type E
    env.close()
