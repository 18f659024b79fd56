"""`hcp-bench finetune`: a trained policy trained further on a test pool, beside a from-scratch run."""

import json

import pytest

from hcp_bench.algorithms import get_algorithm
from hcp_bench.cli import main
from hcp_bench.runner import evaluate_pool, load_run, training_env_factory
from hcp_bench.runner.finetune import SCORE_SEED, FinetuneRequest, finetune
from hcp_bench.runner.rundir import read_progress
from tests.runner.test_train import recorded_before_the_field


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    out = tmp_path_factory.mktemp("runs")
    assert main(["run", "--algo", "hcp-e", "--split", "reacher-E", "--episodes", "5", "--out", str(out)]) == 0
    return out / "hcp-e-reacher-E-seed0"


def test_both_arms_are_scored_before_and_while_they_train(trained, capsys):
    argv = ["finetune", "--run", str(trained), "--pool", "test:E", "--episodes", "4", "--eval-every", "2"]
    assert main([*argv, "--robots", "2"]) == 0
    directory = trained / "finetune" / "test-E"
    assert capsys.readouterr().out.strip().endswith(str(directory))
    plan = json.loads((directory / "finetune.json").read_text())
    assert plan["start"]["episodes"] == 5 and plan["schedule"]["budget"] == 4 and plan["pool"] == "test:E"
    assert plan["command"] == " ".join(["hcp-bench", *argv, "--robots", "2"])
    for arm in ("pretrained", "scratch"):
        rows = read_progress(directory / arm)
        assert [int(row["episodes"]) for row in rows] == [0, 2, 4]
        assert [int(row["steps"]) for row in rows] == [0, 400, 800]  # 200-step episodes, counted from the arm's start
        assert all(row["metric"] == "success" for row in rows)
    # the pretrained arm's first row is the trained policy's zero-shot score on the pool's first robots
    algorithm, _ = load_run(trained)
    before = evaluate_pool(algorithm, "reacher-E", "test:E", "reacher", trials=1, robots=2, seed=SCORE_SEED)
    assert float(read_progress(directory / "pretrained")[0]["score"]) == pytest.approx(before.mean)
    # the arms trained: the fine-tuned checkpoint holds 5 + 4 episodes, the scratch one 4
    factory = training_env_factory(algorithm_class := get_algorithm("hcp-e"), "reacher-E", "reacher", "test:E")
    counts = [
        algorithm_class.load(directory / arm / "checkpoint.pt", factory).episodes for arm in ("pretrained", "scratch")
    ]
    assert counts == [9, 4]
    assert load_run(trained)[0].episodes == 5  # the run itself is left as it was
    assert main(argv + ["--robots", "2"]) == 0  # again: both arms are finished, nothing runs
    assert capsys.readouterr().out.count("finished") == 2


def test_an_interrupted_arm_continues_from_its_checkpoint(trained, monkeypatch):
    import hcp_bench.runner.finetune as module

    request = FinetuneRequest(run=trained, pool="test:A", budget=4, every=2, robots=1, scratch=False)
    real, calls = module.evaluate_pool, []

    def interrupted(*args, **kwargs):
        calls.append(1)
        if len(calls) == 3:
            raise KeyboardInterrupt  # killed while scoring the third row
        return real(*args, **kwargs)

    monkeypatch.setattr(module, "evaluate_pool", interrupted)
    with pytest.raises(KeyboardInterrupt):
        finetune(request, report=lambda line: None)
    arm = request.directory / "pretrained"
    before = read_progress(arm)
    assert [row["episodes"] for row in before] == ["0", "2"]
    monkeypatch.setattr(module, "evaluate_pool", real)
    finetune(request, report=lambda line: None)
    rows = read_progress(arm)
    assert [row["episodes"] for row in rows] == ["0", "2", "4"] and rows[:2] == before
    assert not (request.directory / "scratch").exists()
    with pytest.raises(ValueError, match="was started with"):
        finetune(FinetuneRequest(run=trained, pool="test:A", budget=6, every=2, robots=1), report=lambda line: None)


def test_a_run_that_went_on_before_its_arm_began_is_refused(trained, monkeypatch):
    import hcp_bench.runner.finetune as module

    def stopped(*args, **kwargs):
        raise KeyboardInterrupt  # killed while scoring the first row, before the arm's checkpoint

    request = FinetuneRequest(run=trained, pool="test:C", budget=2, every=2, robots=1, scratch=False)
    monkeypatch.setattr(module, "evaluate_pool", stopped)
    with pytest.raises(KeyboardInterrupt):
        finetune(request, report=lambda line: None)
    monkeypatch.undo()
    checkpoint = trained / "checkpoint.pt"
    saved = checkpoint.read_bytes()
    try:
        checkpoint.write_bytes(saved + b"as if resumed")  # finetune.json's start no longer holds
        with pytest.raises(ValueError, match="checkpoint has changed since"):
            finetune(request, report=lambda line: None)
    finally:
        checkpoint.write_bytes(saved)
    finetune(request, report=lambda line: None)  # as it was: it goes on
    assert [row["episodes"] for row in read_progress(request.directory / "pretrained")] == ["0", "2"]


def test_a_broken_arm_checkpoint_is_one_line_and_left_as_it_was(trained, capsys):
    argv = ["finetune", "--run", str(trained), "--pool", "test:B", "--episodes", "2", "--robots", "1", "--no-scratch"]
    assert main(argv) == 0
    checkpoint = trained / "finetune" / "test-B" / "pretrained" / "checkpoint.pt"
    checkpoint.write_bytes(checkpoint.read_bytes()[:100])  # truncated
    rows = (checkpoint.parent / "progress.csv").read_text()
    capsys.readouterr()
    assert main(argv) == 2
    error = capsys.readouterr().err
    assert str(checkpoint) in error and "cannot be read" in error and "Traceback" not in error
    assert (checkpoint.parent / "progress.csv").read_text() == rows


@pytest.mark.parametrize(
    "broken, text, message",
    [
        ("pretrained/progress.csv", "episodes,steps,wall_seconds,score,metric\nten,,1,0,success\n", "line 2 is not a"),
        ("finetune.json", "", "is not readable JSON"),
        ("finetune.json", "{}", "lacks ['algorithm', 'pool', 'schedule', 'split', 'start']"),
    ],
    ids=["arm-progress", "plan-empty", "plan-without-keys"],
)
def test_a_broken_fine_tuning_file_is_one_line_and_left_as_it_was(trained, broken, text, message, capsys):
    """Before, an arm's progress.csv was read only once training went on (a traceback), and a
    finetune.json was read without naming itself."""
    argv = ["finetune", "--run", str(trained), "--pool", "test:D", "--episodes", "2", "--robots", "1", "--no-scratch"]
    assert main(argv) == 0
    path = trained / "finetune" / "test-D" / broken
    before = path.read_text()
    path.write_text(text)
    capsys.readouterr()
    assert main(argv) == 2
    error = capsys.readouterr().err
    assert str(path) in error and message in error and "Traceback" not in error
    assert path.read_text() == text
    path.write_text(before)


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--pool", "test:Q", "--episodes", "2"], "no test pool 'test:Q' (test pools: test:E,"),
        (["--pool", "val", "--episodes", "2"], "no test pool 'val'"),
        (["--pool", "test:E", "--episodes", "0"], "at least 1"),
        (["--pool", "test:E", "--episodes", "2", "--robots", "0"], "--robots must be at least 1"),
        (["--pool", "test:E", "--episodes", "2", "--eval-every", "0"], "--eval-every and --robots"),
        (["--pool", "test:E", "--episodes", "2", "--device", "gpu"], "expected auto, cpu, cuda or cuda:N"),
    ],
)
def test_bad_requests_are_one_line(trained, argv, message, capsys):
    assert main(["finetune", "--run", str(trained), *argv]) == 2
    assert message in capsys.readouterr().err


def test_more_robots_than_the_pool_holds_is_one_line_and_writes_nothing(trained, capsys):
    from hcp_bench.runner.finetune import finetune_directory

    argv = ["finetune", "--run", str(trained), "--pool", "test:G", "--episodes", "2"]
    assert main([*argv, "--robots", "2000"]) == 2
    assert "holds 1000 robots: a trial of 2000 would repeat some" in capsys.readouterr().err
    assert not finetune_directory(trained, "test:G").exists()  # the corrected command is not refused


def test_hcp_i_is_pointed_to_adapt(tmp_path, capsys):
    assert main(["run", "--algo", "hcp-i", "--split", "reacher-E", "--episodes", "5", "--out", str(tmp_path)]) == 0
    directory = tmp_path / "hcp-i-reacher-E-seed0"
    assert main(["finetune", "--run", str(directory), "--pool", "test:E", "--episodes", "2"]) == 2
    assert "adapt" in capsys.readouterr().err
    assert not (directory / "finetune").exists()  # refused before anything was written


def test_the_scratch_arm_of_a_run_from_before_a_config_field_is_built_as_the_run_was(tmp_path):
    """A DDPG+HER run recorded before `achieved_goal_input` had the achieved goal in its input;
    before, its pretrained arm kept it (from the checkpoint) and its scratch arm lost it."""
    import torch

    argv = ["run", "--algo", "hcp-e", "--split", "reacher-E", "--episodes", "2", "--out", str(tmp_path)]
    assert main([*argv, "--set", "achieved_goal_input=true"]) == 0
    run = tmp_path / "hcp-e-reacher-E-seed0"
    recorded_before_the_field(run, "achieved_goal_input")
    argv = ["finetune", "--run", str(run), "--pool", "test:E", "--episodes", "1", "--eval-every", "1"]
    assert main([*argv, "--robots", "1"]) == 0
    for arm in ("pretrained", "scratch"):
        checkpoint = torch.load(run / "finetune" / "test-E" / arm / "checkpoint.pt", weights_only=True)
        assert checkpoint["config"]["achieved_goal_input"] is True, arm
