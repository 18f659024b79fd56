"""`hcp-bench run`: a registered algorithm trained on a split's training pool, saved with its provenance."""

import json
import re

import pytest

from hcp_bench.algorithms import get_algorithm
from hcp_bench.algorithms.protocol import Algorithm
from hcp_bench.cli import main
from hcp_bench.robots.splits import load_split, split_sha256
from hcp_bench.runner.plan import split_task, training_env_factory
from tests.test_files import killed_mid_write


def test_run_trains_and_saves_with_provenance(tmp_path, capsys):
    argv = ["run", "--algo", "zero-action", "--split", "reacher-E", "--episodes", "1", "--out", str(tmp_path)]
    assert main(argv) == 0
    directory = tmp_path / "zero-action-reacher-E-seed0"
    run = json.loads((directory / "run.json").read_text())
    assert run["algorithm"] == "zero-action" and run["distribution"] == "hcp-bench"
    assert run["split_sha256"] == split_sha256("reacher-E")
    assert run["bank_sha256"] == load_split("reacher-E").bank_sha256
    assert run["task"] == "reacher" and run["pool"] == "train" and run["budget"] == {"episodes": 1, "steps": None}
    assert {"pybullet", "pin", "gymnasium", "numpy", "torch"} <= set(run["packages"])
    assert run["device"] in ("cpu", "cuda") and "cores" in run["machine"] and run["protocol"]["test_trials"] == 1
    assert re.fullmatch(r"[0-9a-f]{40}(\+dirty)?", run["git_commit"])  # the tests run in the checkout
    assert run["seed"] == 0 and run["preset"] == "smoke"
    # the line `main` was given, not this process's (pytest's): the line that makes the run again
    assert run["command"] == f"hcp-bench run --algo zero-action --split reacher-E --episodes 1 --out {tmp_path}"
    zero = get_algorithm("zero-action")
    zero.load(directory / "checkpoint.pt", training_env_factory(zero, "reacher-E", "reacher"))
    assert "finished" in capsys.readouterr().out


def test_a_run_begun_where_a_kill_cut_off_its_first_write_starts_clean(tmp_path):
    directory = tmp_path / "zero-action-reacher-E-seed0"
    left = killed_mid_write(directory / "run.json")  # killed before run.json existed: no run to resume
    assert left and not (directory / "run.json").exists()
    argv = ["run", "--algo", "zero-action", "--split", "reacher-E", "--episodes", "1", "--out", str(tmp_path)]
    assert main(argv) == 0
    assert (directory / "evaluation.json").exists() and not any(path.exists() for path in left)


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
        (["--algo", "ppo", "--split", "reacher-E", "--episodes", "0"], "--episodes 0: ppo learns"),  # ranked untrained
        (["--algo", "hcp-e", "--split", "reacher-E", "--steps", "0"], "--steps 0: hcp-e learns"),
        (["--algo", "hcp-e", "--split", "reacher-E", "--preset", "paper"], "give --episodes or --steps"),
        (["--algo", "oracle", "--split", "hopper"], "oracle acts on manipulator tasks"),
    ],
)
def test_run_reports_bad_input_in_one_line(argv, message, tmp_path, capsys):
    assert main(["run", *argv, "--out", str(tmp_path)]) == 2
    assert message in capsys.readouterr().err


@pytest.mark.parametrize(
    "algorithm, split, preset, budget",
    [
        ("hcp-e", "reacher-E", "smoke", {"episodes": 10}),
        ("hcp-e", "reacher-E", "cpu", {"episodes": 4_000}),
        ("ddpg-her", "peg-random-I", "cpu", {"episodes": 4_000}),
        ("ppo", "hopper", "cpu", {"steps": 1_000_000}),
        ("oracle", "reacher-E", "cpu", {"episodes": 10}),  # nothing to train: REFERENCE_BUDGET
        ("hcp-e", "reacher-E", "paper", None),  # the paper states none
    ],
)
def test_each_preset_trains_for_its_own_budget_unless_one_is_given(algorithm, split, preset, budget):
    from hcp_bench.algorithms import Budget
    from hcp_bench.runner import RunRequest, plan_run

    request = RunRequest(algorithm=algorithm, split=split, preset=preset)
    if budget is None:
        with pytest.raises(ValueError, match="no training budget"):
            plan_run(request)
    else:
        assert plan_run(request).request.budget == Budget(**budget)
    given = RunRequest(algorithm=algorithm, split=split, preset=preset, budget=Budget(steps=7))
    assert plan_run(given).request.budget == Budget(steps=7)


def test_a_library_error_while_a_run_resumes_keeps_its_traceback(tmp_path, monkeypatch):
    """Only the run directory's own faults are the user's: a ValueError raised by the training
    after the directory was read is a bug, and is not turned into one line."""
    from hcp_bench.runner import train

    assert main(["run", "--algo", "ddpg-her", "--split", "reacher-E", "--episodes", "5", "--out", str(tmp_path)]) == 0
    directory = tmp_path / "ddpg-her-reacher-E-seed0"
    (directory / "evaluation.json").unlink()

    def broken(*args, **kwargs):
        raise ValueError("a bug in the library")

    monkeypatch.setattr(train, "_continue", broken)
    with pytest.raises(ValueError, match="a bug in the library"):
        main(["run", "--resume", str(directory)])


def test_only_an_env_the_algorithm_refuses_is_one_line_a_bug_in_its_constructor_is_not(tmp_path):
    """`UnsupportedEnv` from the constructor becomes CannotRun (exit 2, one line); any other
    ValueError there is a bug and reaches the user as AlgorithmError, with its traceback as the
    cause. Neither writes a run."""
    import dataclasses

    from hcp_bench.algorithms import AlgorithmError, UnsupportedEnv
    from hcp_bench.runner import RunRequest, plan_run, run_training
    from hcp_bench.runner.plan import CannotRun

    def refusing(error):
        class Refusing(Algorithm):
            name = "refusing"
            conditions_on = "test"
            learns = False

            def __init__(self, *args, **kwargs):
                raise error

            def train(self, budget, callback=None): ...

            def act(self, observation): ...

        return Refusing

    plan = plan_run(RunRequest(algorithm="zero-action", split="reacher-E", out=tmp_path))
    refused = dataclasses.replace(plan, algorithm_class=refusing(UnsupportedEnv("needs a goal env")))
    with pytest.raises(CannotRun, match="zero-action cannot train on reacher: needs a goal env"):
        run_training(refused)
    buggy = dataclasses.replace(plan, algorithm_class=refusing(ValueError("a bug in the constructor")))
    with pytest.raises(AlgorithmError, match="a bug in the constructor") as raised:
        run_training(buggy)
    assert isinstance(raised.value.__cause__, ValueError)
    assert not any(tmp_path.rglob("run.json"))


def test_a_bug_in_a_constructor_keeps_its_traceback_where_the_command_line_checks_input(tmp_path, monkeypatch):
    """`eval` builds a reference row, and `--resume` or `eval --run` rebuild a run, inside the
    command line's input checks (a missing run directory is the user's): a ValueError from the
    algorithm's constructor there is a bug, and comes out as AlgorithmError with its cause."""
    from hcp_bench.algorithms import AlgorithmError, get_algorithm

    zero_action = get_algorithm("zero-action")
    assert main(["run", "--algo", "zero-action", "--split", "reacher-E", "--out", str(tmp_path)]) == 0
    directory = tmp_path / "zero-action-reacher-E-seed0"
    (directory / "evaluation.json").unlink()

    def broken(self, *args, **kwargs):
        raise ValueError("a bug in the constructor")

    monkeypatch.setattr(zero_action, "__init__", broken)
    for command in (
        ["eval", "--algo", "zero-action", "--split", "reacher-E", "--trials", "1", "--robots", "1"],
        ["eval", "--run", str(directory), "--trials", "1", "--robots", "1"],
        ["run", "--resume", str(directory)],
    ):
        with pytest.raises(AlgorithmError, match="zero-action: building it failed") as raised:
            main(command)
        assert str(raised.value.__cause__) == "a bug in the constructor"


def test_eval_every_counts_in_the_unit_of_the_presets_budget(tmp_path, monkeypatch):
    """On the hopper `cpu` trains for steps, so --eval-every counts steps there."""
    planned = []

    def planning_only(request):
        planned.append(request)
        raise ValueError("planned")  # stops the command before it trains

    monkeypatch.setattr("hcp_bench.runner.plan_run", planning_only)
    argv = ["run", "--algo", "ppo", "--split", "hopper", "--preset", "cpu", "--eval-every", "4096"]
    assert main([*argv, "--out", str(tmp_path)]) == 2
    (request,) = planned
    assert request.budget.steps == 1_000_000 and request.sizes.every_steps == 4096


def test_the_tasks_of_a_split_with_several_have_directories_of_their_own(tmp_path):
    from hcp_bench.runner import RunRequest

    def directory(split, task):
        return RunRequest(algorithm="oracle", split=split, task=task, out=tmp_path).directory.name

    assert directory("novel", "reacher") == "oracle-novel-reacher-seed0"
    assert directory("novel", "peg-fixed") == "oracle-novel-peg-fixed-seed0"  # not the reacher's, done before
    assert directory("reacher-E", "reacher") == directory("reacher-E", None) == "oracle-reacher-E-seed0"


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


def _progress(directory):
    import csv

    with (directory / "progress.csv").open() as stream:
        return list(csv.DictReader(stream))


def test_a_run_validates_as_it_goes_and_tests_every_pool_at_the_end(tmp_path, capsys):
    argv = ["run", "--algo", "ddpg-her", "--split", "hopper", "--episodes", "1", "--out", str(tmp_path)]
    assert main(argv) == 2  # DDPG+HER needs a goal env: the hopper is not one
    capsys.readouterr()
    argv = ["run", "--algo", "ppo", "--split", "hopper", "--steps", "4096", "--out", str(tmp_path)]
    assert main(argv) == 0
    directory = tmp_path / "ppo-hopper-seed0"
    rows = _progress(directory)
    assert [int(row["steps"]) for row in rows] == [2048, 4096]  # every 2048 steps under `smoke`
    assert all(row["val_metric"] == "return" and float(row["val_score"]) > 0 for row in rows)
    evaluation = json.loads((directory / "evaluation.json").read_text())
    assert [result["pool"] for result in evaluation["results"]] == ["test:hopper"]
    assert json.loads((directory / "run.json").read_text())["protocol"]["test_trials"] == 1
    assert "test:hopper: return" in capsys.readouterr().out


def test_a_killed_run_resumes_and_no_row_is_lost(tmp_path):
    """Kills `hcp-bench run` at a random point after its first row, then resumes it.

    The point is drawn in two steps, a row (the third is the last: the kill then falls in the
    final test) and a moment after it, so that the kill lands inside the run on a fast machine
    as on a slow one.
    """
    import random
    import signal
    import subprocess
    import sys
    import time

    out = tmp_path / "runs"
    command = [sys.executable, "-m", "hcp_bench", "run", "--algo", "ddpg-her", "--split", "reacher-E"]
    process = subprocess.Popen([*command, "--episodes", "15", "--out", str(out)], stdout=subprocess.DEVNULL)
    directory = out / "ddpg-her-reacher-E-seed0"
    after_row = random.randint(1, 3)
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline and process.poll() is None:
        if (directory / "progress.csv").exists() and len(_progress(directory)) >= after_row:
            break
        time.sleep(0.05)
    time.sleep(random.uniform(0.0, 1.0))
    assert process.poll() is None, "the run ended before the kill"
    process.send_signal(signal.SIGKILL)
    process.wait()
    before = _progress(directory)
    left = killed_mid_write(directory / "checkpoint.pt")  # a kill mid-save, which the random one rarely hits
    assert main(["run", "--resume", str(directory)]) == 0
    assert not any(path.exists() for path in left)  # hundreds of MB for a real checkpoint
    rows = _progress(directory)
    assert [int(row["episodes"]) for row in rows] == [5, 10, 15]
    (resume,) = json.loads((directory / "run.json").read_text())["resumes"]  # its commit, for the row's provenance
    assert set(resume) >= {"episodes", "git_commit", "at"} and resume["episodes"] in (0, 5, 10, 15)
    assert resume["command"] == f"hcp-bench run --resume {directory}"
    started = json.loads((directory / "run.json").read_text())["command"]  # from `python -m hcp_bench`'s argv
    assert started == " ".join(["hcp-bench", *command[3:], "--episodes", "15", "--out", str(out)])
    # the rows written before the kill are kept as they were; a row whose checkpoint the kill
    # cut off (each row is written first) is measured again by the policy that reaches it
    kept = [row for row in before if int(row["episodes"]) <= resume["episodes"]]
    assert rows[: len(kept)] == kept and len(before) - len(kept) <= 1
    assert (directory / "evaluation.json").exists()
    assert main(["run", "--resume", str(directory)]) == 2  # finished: nothing to resume


@pytest.mark.parametrize("saved", [False, True], ids=["before-the-checkpoint", "after-the-checkpoint"])
def test_a_run_stopped_beside_its_second_checkpoint_loses_no_row(tmp_path, monkeypatch, saved):
    """The window the random kill above rarely hits: the run stops just before (or just after)
    writing the checkpoint of its second row."""
    from hcp_baselines.ddpg_her.algorithm import DdpgHer

    real, saves = DdpgHer.save, []

    def stopping_at_the_second_save(self, path):
        saves.append(path)
        if len(saves) == 2 and saved:
            real(self, path)
        if len(saves) == 2:
            raise RuntimeError("stopped")
        real(self, path)

    monkeypatch.setattr(DdpgHer, "save", stopping_at_the_second_save)
    argv = ["run", "--algo", "ddpg-her", "--split", "reacher-E", "--episodes", "15", "--out", str(tmp_path)]
    with pytest.raises(RuntimeError, match="stopped"):
        main(argv)
    directory = tmp_path / "ddpg-her-reacher-E-seed0"
    assert main(["run", "--resume", str(directory)]) == 0
    assert [int(row["episodes"]) for row in _progress(directory)] == [5, 10, 15]
    assert json.loads((directory / "evaluation.json").read_text())["episodes"] == 15


def test_a_run_saves_one_checkpoint_per_row(tmp_path, monkeypatch):
    """The last row's checkpoint is the one tested: it is not written again after the loop."""
    from hcp_baselines.ddpg_her.algorithm import DdpgHer

    real, saves = DdpgHer.save, []

    def counted_save(self, path):
        saves.append(self.episodes)
        real(self, path)

    monkeypatch.setattr(DdpgHer, "save", counted_save)
    argv = ["run", "--algo", "ddpg-her", "--split", "reacher-E", "--episodes", "10", "--out", str(tmp_path)]
    assert main(argv) == 0
    assert saves == [5, 10]


def test_a_run_stopped_in_its_final_test_resumes_with_the_pools_left(tmp_path, monkeypatch, capsys):
    """Pools tested before the stop are kept in DIR/tested/ and not tested again, unless they
    tested another policy."""
    from hcp_bench.runner import evaluation

    real, tested_pools = evaluation.evaluate_pool, []

    def stopping_at_the_third_test_pool(algorithm, split, pool, *args, **kwargs):
        if pool.startswith("test:"):
            tested_pools.append(pool)
            if len(tested_pools) == 3 and stop:
                raise RuntimeError("stopped")
        return real(algorithm, split, pool, *args, **kwargs)

    monkeypatch.setattr(evaluation, "evaluate_pool", stopping_at_the_third_test_pool)
    stop = True
    with pytest.raises(RuntimeError, match="stopped"):
        main(["run", "--algo", "ddpg-her", "--split", "reacher-E", "--episodes", "5", "--out", str(tmp_path)])
    directory = tmp_path / "ddpg-her-reacher-E-seed0"
    pools = list(evaluation.pools_to_test("reacher-E"))
    assert tested_pools == pools[:3] and not (directory / "evaluation.json").exists()
    kept = {path.name for path in (directory / "tested").iterdir()}
    assert kept == {"test-E.json", "test-A.json"}
    other_policy = json.loads((directory / "tested" / "test-A.json").read_text())
    other_policy["policy"]["counts"]["episodes"] = 4
    (directory / "tested" / "test-A.json").write_text(json.dumps(other_policy))
    first = json.loads((directory / "tested" / "test-E.json").read_text())["result"]

    stop, tested_pools[:] = False, []
    assert main(["run", "--resume", str(directory)]) == 0
    assert tested_pools == pools[1:]  # test:E kept; test:A tested another policy: again
    evaluation_json = json.loads((directory / "evaluation.json").read_text())
    assert [result["pool"] for result in evaluation_json["results"]] == pools
    assert evaluation_json["results"][0] == first
    assert "test:E: tested before the interruption" in capsys.readouterr().out


def test_rows_written_after_the_last_checkpoint_are_dropped_on_resume(tmp_path, capsys):
    from hcp_bench.runner.plan import PROTOCOLS
    from hcp_bench.runner.rundir import read_progress, write_progress

    assert main(["run", "--algo", "ddpg-her", "--split", "reacher-E", "--episodes", "5", "--out", str(tmp_path)]) == 0
    directory = tmp_path / "ddpg-her-reacher-E-seed0"
    (directory / "evaluation.json").unlink()  # as if killed before the test
    rows = read_progress(directory)
    extra = {**rows[-1], "episodes": "10", "steps": "2000"}  # a row without its checkpoint
    write_progress(directory, [*rows, extra], PROTOCOLS["smoke"].progress_fields())
    assert main(["run", "--resume", str(directory)]) == 0
    assert [row["episodes"] for row in read_progress(directory)] == ["5"]
    assert f"resuming {directory} at episode 5, step 1000" in capsys.readouterr().out


def test_a_run_resumes_on_the_device_it_was_started_with_and_records_it(tmp_path, monkeypatch):
    import torch

    argv = ["run", "--algo", "ddpg-her", "--split", "reacher-E", "--episodes", "5", "--device", "cpu"]
    assert main([*argv, "--out", str(tmp_path)]) == 0
    directory = tmp_path / "ddpg-her-reacher-E-seed0"
    (directory / "evaluation.json").unlink()  # as if killed in its final test
    monkeypatch.setattr(torch.cuda, "is_available", lambda: True)  # `auto` would now pick CUDA
    assert main(["run", "--resume", str(directory)]) == 0  # on the CPU it asked for
    (resume,) = json.loads((directory / "run.json").read_text())["resumes"]
    assert (resume["requested_device"], resume["device"]) == ("cpu", "cpu")
    assert resume["machine"] == json.loads((directory / "run.json").read_text())["machine"]


def test_without_its_own_counts_a_run_resumes_from_the_count_recorded_with_its_checkpoint(tmp_path, monkeypatch):
    """A plug-in that keeps no `episodes`/`steps` (as SB3's does not): `checkpoint-count.json`
    says which row the checkpoint belongs to."""
    from hcp_bench.runner import checkpoints
    from hcp_bench.runner.plan import PROTOCOLS
    from hcp_bench.runner.rundir import CHECKPOINT_COUNT, read_progress, write_progress

    monkeypatch.setattr(checkpoints, "counted", lambda algorithm, unit: None)
    assert main(["run", "--algo", "ddpg-her", "--split", "reacher-E", "--episodes", "5", "--out", str(tmp_path)]) == 0
    directory = tmp_path / "ddpg-her-reacher-E-seed0"
    assert json.loads((directory / CHECKPOINT_COUNT).read_text())["episodes"] == 5
    rows = read_progress(directory)
    extra = {**rows[-1], "episodes": "10", "steps": "2000"}

    def killed_after_the_row() -> None:
        (directory / "evaluation.json").unlink()
        write_progress(directory, [*rows, extra], PROTOCOLS["smoke"].progress_fields())

    killed_after_the_row()  # before the checkpoint of episode 10
    assert main(["run", "--resume", str(directory)]) == 0
    assert [row["episodes"] for row in read_progress(directory)] == ["5"]

    killed_after_the_row()  # after the checkpoint of episode 10, before its record
    record = json.loads((directory / CHECKPOINT_COUNT).read_text())
    (directory / CHECKPOINT_COUNT).write_text(json.dumps({**record, "checkpoint_sha256": "0" * 64}))
    assert main(["run", "--resume", str(directory)]) == 0
    assert [row["episodes"] for row in read_progress(directory)] == ["5", "10"]


def test_without_a_bar_plain_lines_show_progress_between_validations(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr("hcp_bench.runner.reporting.PLAIN_PROGRESS_SECONDS", 0.0)  # a line after every episode
    argv = ["run", "--algo", "ddpg-her", "--split", "reacher-E", "--episodes", "3", "--quiet", "--out", str(tmp_path)]
    assert main(argv) == 0
    lines = capsys.readouterr().out.splitlines()
    progress = [line for line in lines if line.startswith("episodes ") and "recent success" in line]
    assert [line.split()[1] for line in progress] == ["1/3", "2/3", "3/3"]
    assert all("min left" in line for line in progress)
    testing = [line for line in lines if line.startswith("testing ")]  # the final test: 9 pools of 2 episodes
    assert testing[0].startswith("testing test:E: episode 1/2, about ") and testing[0].endswith(
        " min left, 8 more pools after it"
    )
    assert testing[-1].startswith("testing test:I: episode 2/2, about ") and testing[-1].endswith(" min left")
    assert len(testing) == 18


def test_a_bar_shows_training_with_recent_success_and_then_each_test_pool(tmp_path, capsys):
    from hcp_bench.algorithms import Budget
    from hcp_bench.runner import RunRequest, run_training

    request = RunRequest(algorithm="ddpg-her", split="reacher-E", budget=Budget(episodes=3), out=tmp_path)
    run_training(request, report=lambda line: None, bar=True)
    err = capsys.readouterr().err
    assert "3/3" in err and "recent success=" in err  # tqdm's bar on stderr, with the postfix
    assert re.search(r"3/3 \[\d\d:\d\d<\d\d:\d\d", err)  # time taken < time left
    for pool in load_split("reacher-E").test:
        assert f"testing {pool}: 100%" in err and "2/2" in err


def test_zero_shot_pools_are_scored_beside_validation_and_survive_resume(tmp_path, capsys):
    from hcp_bench.runner.rundir import read_progress

    argv = ["run", "--algo", "hcp-e", "--split", "reacher-E", "--episodes", "10", "--out", str(tmp_path)]
    assert main([*argv, "--zero-shot", "test:Q"]) == 2  # not a pool of the split: nothing is written
    assert "no test pool 'test:Q' (test pools: test:E," in capsys.readouterr().err
    assert not (tmp_path / "hcp-e-reacher-E-seed0").exists()
    # held-out: test:E here; test:a is test:A
    assert main([*argv, "--zero-shot", "held-out,test:a", "--eval-every", "5"]) == 0
    directory = tmp_path / "hcp-e-reacher-E-seed0"
    rows = read_progress(directory)
    assert [row["episodes"] for row in rows] == ["5", "10"]
    assert all(0.0 <= float(row["test:E_score"]) <= 1.0 and row["test:A_score"] != "" for row in rows)
    assert json.loads((directory / "run.json").read_text())["protocol"]["zero_shot_pools"] == ["test:E", "test:A"]
    assert "test:E " in capsys.readouterr().out  # the report line shows it
    (directory / "evaluation.json").unlink()
    assert main(["run", "--resume", str(directory)]) == 0
    assert read_progress(directory) == rows  # the columns are kept by a resumed run


def test_set_changes_the_presets_config_and_resume_keeps_it(tmp_path, capsys):
    from hcp_bench.runner.plan import plan_run
    from hcp_bench.runner.rundir import info_of, request_of

    argv = ["run", "--algo", "hcp-e", "--split", "reacher-E", "--episodes", "2", "--out", str(tmp_path)]
    assert main([*argv, "--set", "overlap=maybe"]) == 2
    assert "does not read as bool" in capsys.readouterr().err
    assert main([*argv, "--set", "ovrelap=true"]) == 2
    assert "did you mean overlap" in capsys.readouterr().err
    assert main([*argv, "--set", "overlap=true", "--set", "gradient_steps=3"]) == 0
    directory = tmp_path / "hcp-e-reacher-E-seed0"
    info = info_of(directory)
    assert info["overrides"] == ["overlap=true", "gradient_steps=3"]
    assert info["config"]["overlap"] is True and info["config"]["gradient_steps"] == 3
    assert plan_run(request_of(info, directory)).config.overlap is True  # what a resume before a checkpoint builds


@pytest.mark.parametrize(
    "setup, message",
    [
        (lambda d: None, "is not a run directory"),
        (lambda d: (d.mkdir(), (d / "run.json").write_text("{not json")), "is not readable JSON"),
        (lambda d: (d.mkdir(), (d / "run.json").write_text("{}")), "lacks"),
    ],
)
def test_resume_reports_a_missing_or_broken_run_directory_in_one_line(setup, message, tmp_path, capsys):
    directory = tmp_path / "run"
    setup(directory)
    assert main(["run", "--resume", str(directory)]) == 2
    assert message in capsys.readouterr().err


def test_a_corrupt_checkpoint_is_one_line_and_left_as_it_is(tmp_path, capsys):
    assert main(["run", "--algo", "ddpg-her", "--split", "reacher-E", "--episodes", "5", "--out", str(tmp_path)]) == 0
    directory = tmp_path / "ddpg-her-reacher-E-seed0"
    (directory / "evaluation.json").unlink()
    (directory / "checkpoint.pt").write_bytes(b"truncated")
    capsys.readouterr()
    assert main(["run", "--resume", str(directory)]) == 2
    error = capsys.readouterr().err
    assert "cannot be read" in error and len(error.strip().splitlines()) == 1
    assert "weights_only=False" not in error  # torch's advice, wrong for a broken file
    assert (directory / "checkpoint.pt").read_bytes() == b"truncated"


@pytest.fixture(scope="module")
def short_ddpg_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("runs")
    assert main(["run", "--algo", "ddpg-her", "--split", "reacher-E", "--episodes", "2", "--out", str(out)]) == 0
    return out / "ddpg-her-reacher-E-seed0"


def _narrower_first_layer(payload):
    import torch

    payload["state"]["actor"]["net.0.weight"] = torch.zeros(128, 5)


@pytest.mark.parametrize(
    "change, message",
    [
        (lambda p: p["config"].update(bogus=1), "its config does not fit ddpg-her's"),
        (lambda p: p["state"].pop("actor"), "its state does not fit ddpg-her (KeyError"),
        (lambda p: p.pop("state"), "is not an hcp-bench checkpoint: it lacks ['state']"),
        (_narrower_first_layer, "for Actor: size mismatch for net.0.weight"),  # torch's why, not its heading only
    ],
    ids=["config-of-another-version", "state-without-a-network", "no-state", "state-of-other-shapes"],
)
def test_a_checkpoint_that_reads_but_does_not_fit_is_one_line(short_ddpg_run, change, message, tmp_path, capsys):
    """Before, a traceback from deep in `Config(**...)` or `load_state_dict`."""
    import shutil

    import torch

    directory = tmp_path / "run"
    shutil.copytree(short_ddpg_run, directory)
    payload = torch.load(directory / "checkpoint.pt", weights_only=True)
    change(payload)
    torch.save(payload, directory / "checkpoint.pt")
    capsys.readouterr()
    assert main(["eval", "--run", str(directory), "--pool", "test:E", "--trials", "1", "--robots", "1"]) == 2
    error = capsys.readouterr().err
    assert f"{directory / 'checkpoint.pt'}" in error and message in error and len(error.strip().splitlines()) == 1


def recorded_before_the_field(directory, field):
    """Rewrites a run's checkpoint and `run.json` as a version without config `field` wrote
    them (the run made with `--set FIELD=...`, its only override)."""
    import torch

    payload = torch.load(directory / "checkpoint.pt", weights_only=True)
    del payload["config"][field]
    torch.save(payload, directory / "checkpoint.pt")
    info = json.loads((directory / "run.json").read_text())
    del info["config"][field]
    info["overrides"] = []
    (directory / "run.json").write_text(json.dumps(info))


def test_a_run_from_before_a_config_field_goes_on_as_it_ran(tmp_path, capsys):
    """A run made before `achieved_goal_input` existed had the achieved goal in its input: its
    checkpoint and `run.json` lack the field, and it is read back with the field on
    (`FIELDS_ADDED`). Before, the field's new default built narrower networks than the
    checkpoint's, and the run could be neither tested nor resumed."""

    from hcp_bench.runner.rundir import load_run

    argv = ["run", "--algo", "ddpg-her", "--split", "reacher-E", "--episodes", "5", "--out", str(tmp_path)]
    assert main([*argv, "--set", "achieved_goal_input=true"]) == 0
    directory = tmp_path / "ddpg-her-reacher-E-seed0"
    recorded_before_the_field(directory, "achieved_goal_input")
    algorithm, _ = load_run(directory)
    assert algorithm.config.achieved_goal_input is True and algorithm.actor.net[0].in_features == 14 + 6
    capsys.readouterr()
    assert main(["eval", "--run", str(directory), "--pool", "test:E", "--trials", "1", "--robots", "1"]) == 0


def test_a_run_from_before_the_warm_up_field_took_gradient_steps_during_the_warm_up(short_ddpg_run, tmp_path):
    """Until 2bc5022 DDPG+HER always learnt during its warm-up episodes: a config recorded then
    reads back so (a run resumed before its first checkpoint, finetune's scratch arm)."""
    import shutil

    from hcp_bench.runner.rundir import load_run

    directory = tmp_path / "ddpg-her-reacher-E-seed0"
    shutil.copytree(short_ddpg_run, directory)
    recorded_before_the_field(directory, "learn_during_warmup")
    algorithm, _ = load_run(directory)
    assert get_algorithm("ddpg-her").Config().learn_during_warmup is False  # today's default
    assert algorithm.config.learn_during_warmup is True


def test_a_run_that_another_process_runs_is_refused_before_anything_is_written(short_ddpg_run, tmp_path, capsys):
    """Two processes on one run directory (a `--resume` beside a sweep's worker, two sweeps on
    one `--out`) would each append rows and overwrite the other's checkpoints."""
    import fcntl
    import shutil

    directory = tmp_path / "runs" / "ddpg-her-reacher-E-seed0"
    shutil.copytree(short_ddpg_run, directory)
    (directory / "evaluation.json").unlink()
    before = {path.name: path.read_bytes() for path in directory.iterdir() if path.is_file()}
    fresh = tmp_path / "fresh" / "ddpg-her-reacher-E-seed0"
    fresh.mkdir(parents=True)
    with (directory / ".run.lock").open("a") as held, (fresh / ".run.lock").open("a") as held_fresh:
        fcntl.flock(held, fcntl.LOCK_EX)  # as the other process holds them
        fcntl.flock(held_fresh, fcntl.LOCK_EX)
        capsys.readouterr()
        assert main(["run", "--resume", str(directory)]) == 2
        assert f"{directory} is being run by another process now" in capsys.readouterr().err
        assert {path.name: path.read_bytes() for path in directory.iterdir() if path.is_file()} == before
        argv = ["run", "--algo", "ddpg-her", "--split", "reacher-E", "--episodes", "2", "--out", str(fresh.parent)]
        assert main(argv) == 2 and "is being run by another process now" in capsys.readouterr().err
        assert not (fresh / "run.json").exists()
    assert main(["run", "--resume", str(directory)]) == 0  # the lock goes with its holder
    assert (directory / "evaluation.json").exists()


def test_actor_processes_that_outlive_a_killed_run_do_not_hold_its_lock(tmp_path):
    """PPO's actors are forked while the run holds its lock. Killed, the run leaves them alive;
    before, their copy of the lock's file kept the run busy, and it could not be resumed."""
    import os
    import signal
    import subprocess
    import sys
    import time

    from hcp_bench.runner.rundir import holding_run

    out = tmp_path / "runs"
    command = [sys.executable, "-m", "hcp_bench", "run", "--algo", "ppo", "--split", "hopper", "--steps", "200000"]
    command += ["--set", "workers=2", "--out", str(out)]
    process = subprocess.Popen(command, stdout=subprocess.DEVNULL, start_new_session=True)
    directory = out / "ppo-hopper-seed0"
    try:
        deadline = time.monotonic() + 300
        while not (directory / "progress.csv").exists() and time.monotonic() < deadline and process.poll() is None:
            time.sleep(0.2)
        process.send_signal(signal.SIGKILL)  # the run only
        process.wait()
        os.killpg(process.pid, 0)  # its actor processes live on (else this test tests nothing)
        with holding_run(directory):
            pass
    finally:
        try:
            os.killpg(process.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass


def test_a_run_written_by_another_process_after_it_was_read_is_not_gone_on_with(short_ddpg_run, tmp_path):
    """Read, then locked: another process may have written a newer checkpoint between the two;
    going on from the older one would overwrite it."""
    import os
    import shutil

    from hcp_bench.runner.rundir import RunBusy
    from hcp_bench.runner.train import continue_run, reopen

    directory = tmp_path / "run"
    shutil.copytree(short_ddpg_run, directory)
    (directory / "evaluation.json").unlink()
    reopened = reopen(directory)
    progress = directory / "progress.csv"
    os.utime(progress, ns=(progress.stat().st_atime_ns, progress.stat().st_mtime_ns + 10**9))  # as a newer row
    with pytest.raises(RunBusy, match="written by another process since it was read"):
        continue_run(reopened)
    continue_run(reopen(directory))  # read again, it goes on
    assert (directory / "evaluation.json").exists()


def test_a_finished_run_is_said_to_be_finished_even_where_it_no_longer_fits_todays_presets(
    short_ddpg_run, tmp_path, capsys
):
    """Before, a field its `--set` named and this version lacks was reported instead."""
    import shutil

    directory = tmp_path / "run"
    shutil.copytree(short_ddpg_run, directory)
    info = json.loads((directory / "run.json").read_text())
    (directory / "run.json").write_text(json.dumps({**info, "overrides": ["gone_field=1"]}))
    capsys.readouterr()
    assert main(["run", "--resume", str(directory)]) == 2
    assert "has finished (its evaluation.json is written)" in capsys.readouterr().err


def test_a_run_resumed_before_its_first_checkpoint_keeps_the_config_it_was_made_with(
    short_ddpg_run, tmp_path, monkeypatch
):
    """Its preset may have changed since (a new version): the run goes on with the config its
    `run.json` records, the one its leaderboard row names; before, with today's preset."""
    import dataclasses
    import shutil

    from hcp_bench.runner.train import reopen

    directory = tmp_path / "run"
    shutil.copytree(short_ddpg_run, directory)
    for made in ("checkpoint.pt", "progress.csv", "evaluation.json"):
        (directory / made).unlink()
    shutil.rmtree(directory / "tested", ignore_errors=True)
    ddpg = get_algorithm("ddpg-her")
    recorded = json.loads((directory / "run.json").read_text())["config"]["gradient_steps"]
    monkeypatch.setitem(ddpg.presets, "smoke", dataclasses.replace(ddpg.preset("smoke"), gradient_steps=recorded + 2))
    assert reopen(directory).algorithm.config.gradient_steps == recorded


def test_a_resume_whose_checkpoint_is_gone_is_refused_unless_the_run_never_got_past_its_first(
    short_ddpg_run, tmp_path, capsys
):
    """Before, a run without `checkpoint.pt` started again from episode 0 over its rows. Only a
    run killed before its first checkpoint does (its first row is written before it)."""
    import shutil

    from hcp_bench.runner.plan import PROTOCOLS
    from hcp_bench.runner.rundir import read_progress, write_progress

    directory = tmp_path / "run"
    shutil.copytree(short_ddpg_run, directory)
    for made in ("checkpoint.pt", "evaluation.json"):
        (directory / made).unlink()
    shutil.rmtree(directory / "tested")
    (row,) = read_progress(directory)
    write_progress(directory, [row, {**row, "episodes": "4", "steps": "800"}], PROTOCOLS["smoke"].progress_fields())
    before = {path.name: path.read_bytes() for path in directory.iterdir() if path.is_file()}
    capsys.readouterr()
    assert main(["run", "--resume", str(directory)]) == 2
    error = capsys.readouterr().err
    assert error == (
        f"hcp-bench: error: {directory / 'checkpoint.pt'} is missing, though the run got past its first checkpoint "
        f"(progress.csv has 2 rows): it cannot go on from there; restore checkpoint.pt, or remove {directory} "
        "to start over\n"
    )
    assert {path.name: path.read_bytes() for path in directory.iterdir() if path.is_file()} == before
    (directory / "tested").mkdir()  # a kept pool of the final test says so too
    (directory / "tested" / "test-E.json").write_text((short_ddpg_run / "tested" / "test-E.json").read_text())
    write_progress(directory, [row], PROTOCOLS["smoke"].progress_fields())
    assert main(["run", "--resume", str(directory)]) == 2
    assert "(tested/ holds pools of its final test)" in capsys.readouterr().err

    shutil.rmtree(directory / "tested")  # one row and nothing else: killed before its first checkpoint
    assert main(["run", "--resume", str(directory)]) == 0
    assert [row["episodes"] for row in read_progress(directory)] == ["2"]
    (resume,) = json.loads((directory / "run.json").read_text())["resumes"]
    assert resume["episodes"] == 0  # from the beginning


@pytest.mark.parametrize(
    "change, message",
    [
        ({"budget": 5}, "is not a run hcp-bench wrote: budget 5 is not dict"),
        ({"seed": "x"}, "seed 'x' is not int"),
        ({"task": "hopper"}, "split 'reacher-E' has tasks ['reacher'], not 'hopper'"),
        ({"split": "reacher-Q"}, "reacher-Q"),
    ],
    ids=["budget", "seed", "task-of-another-split", "split-gone"],
)
def test_a_run_json_with_wrong_fields_is_one_line(short_ddpg_run, change, message, tmp_path, capsys):
    _check_refused_run_json(short_ddpg_run, lambda info: info.update(change), message, tmp_path, capsys)


@pytest.mark.parametrize(
    "edit, message",
    [
        (lambda info: info["protocol"].update(foo=1), "protocol has no field 'foo'"),
        (lambda info: info["protocol"].update(val_robots="2"), "protocol val_robots '2' is not int"),
        (lambda info: info["protocol"].pop("test_trials"), "protocol lacks 'test_trials'"),
        (lambda info: info["protocol"].update(zero_shot_pools="test:E"), "zero_shot_pools 'test:E' is not a list"),
        (lambda info: info.update(overrides=[1]), "overrides [1] are not FIELD=VALUE texts"),
    ],
    ids=["unknown-field", "count-as-text", "missing-field", "pools-as-text", "overrides-of-numbers"],
)
def test_a_run_json_with_a_wrong_protocol_or_overrides_is_one_line(short_ddpg_run, edit, message, tmp_path, capsys):
    """Before, a TypeError or AttributeError traceback, or (pools as one text) its characters
    read as pool names."""
    _check_refused_run_json(short_ddpg_run, edit, message, tmp_path, capsys)


def _check_refused_run_json(run, edit, message, tmp_path, capsys):
    import shutil

    directory = tmp_path / "run"
    shutil.copytree(run, directory)
    (directory / "evaluation.json").unlink()
    info = json.loads((directory / "run.json").read_text())
    edit(info)
    (directory / "run.json").write_text(json.dumps(info))
    capsys.readouterr()
    for argv in (["run", "--resume", str(directory)], ["eval", "--run", str(directory), "--robots", "1"]):
        assert main(argv) == 2
        error = capsys.readouterr().err
        assert f"{directory / 'run.json'}" in error and message in error and len(error.strip().splitlines()) == 1


def test_a_broken_file_of_an_interrupted_run_is_named_in_one_line_on_resume(tmp_path, capsys):
    argv = ["run", "--algo", "zero-action", "--split", "reacher-E", "--episodes", "1", "--out", str(tmp_path)]
    assert main(argv) == 0
    directory = tmp_path / "zero-action-reacher-E-seed0"
    (directory / "evaluation.json").unlink()  # as if killed in its final test
    (directory / "tested" / "test-A.json").write_text("{cut off")
    capsys.readouterr()
    assert main(["run", "--resume", str(directory)]) == 2
    assert "test-A.json is not readable JSON" in capsys.readouterr().err
    (directory / "tested" / "test-A.json").unlink()
    header = "episodes,steps,wall_seconds,val_score,val_metric"
    for progress, message in [
        (f"{header}\ngarbage,1,2,3,x\n", "progress.csv line 2 is not a row hcp-bench wrote"),
        (f"{header}\n1,200,2,0,success,7\n", "line 2 is not a row hcp-bench wrote (ValueError: 6 fields under a"),
        (f"{header},extra\n1,200,2,0,success,7\n", "has columns this run does not write: ['extra']"),
    ]:  # the last two: before, a traceback from the rewrite of progress.csv, after run.json had changed
        (directory / "progress.csv").write_text(progress)
        assert main(["run", "--resume", str(directory)]) == 2
        error = capsys.readouterr().err
        assert message in error and len(error.strip().splitlines()) == 1
    (directory / "progress.csv").write_text(f"{header}\n1,200,2,0,success\n")
    kept = json.loads((directory / "tested" / "test-B.json").read_text())
    del kept["result"]["trials"]
    (directory / "tested" / "test-B.json").write_text(json.dumps(kept))
    assert main(["run", "--resume", str(directory)]) == 2  # before, a KeyError once the final test reached it
    assert "test-B.json is not a pool result hcp-bench wrote (KeyError: 'trials')" in capsys.readouterr().err
    (directory / "tested" / "test-B.json").unlink()
    (directory / "checkpoint-count.json").write_text("[1]")
    assert main(["run", "--resume", str(directory)]) == 2  # before, an AttributeError
    assert "checkpoint-count.json is not a count hcp-bench wrote" in capsys.readouterr().err
    assert "resumes" not in json.loads((directory / "run.json").read_text())  # nothing written


@pytest.mark.parametrize(
    "options, message",
    [
        (["--set", "batch_size=-5"], "--set batch_size=-5: batch_size = -5: expected above 0"),
        (["--set", "hidden="], "hidden = (): expected one or more values above 0"),
        (["--set", "gamma=5"], "gamma = 5.0: expected in [0, 1]"),
        (["--device", "gpu"], "--device 'gpu': expected auto, cpu, cuda or cuda:N"),
    ],
)
def test_a_run_asked_for_wrongly_is_refused_before_anything_is_written(options, message, tmp_path, capsys):
    argv = ["run", "--algo", "hcp-e", "--split", "reacher-E", "--episodes", "1", "--out", str(tmp_path), *options]
    assert main(argv) == 2
    assert message in capsys.readouterr().err
    assert not list(tmp_path.iterdir())


def test_cuda_asked_for_where_torch_sees_none_is_one_line(tmp_path, capsys, monkeypatch):
    import torch

    monkeypatch.setattr(torch.cuda, "is_available", lambda: False)
    argv = ["run", "--algo", "hcp-e", "--split", "reacher-E", "--episodes", "1", "--out", str(tmp_path)]
    assert main([*argv, "--device", "cuda"]) == 2
    assert "torch sees no CUDA device here" in capsys.readouterr().err


def test_resume_refuses_options_it_would_ignore(tmp_path, capsys):
    assert main(["run", "--resume", str(tmp_path), "--episodes", "5", "--seed", "3"]) == 2
    assert "--episodes, --seed cannot change it" in capsys.readouterr().err


def test_a_checkout_is_dirty_with_changed_or_new_code_but_not_with_the_boards_a_sweep_writes(tmp_path):
    import subprocess

    from hcp_bench.runner.rundir import git_commit

    def git(*args):
        subprocess.run(["git", *args], cwd=tmp_path, check=True, capture_output=True)

    git("init", "-q")
    (tmp_path / "module.py").write_text("x = 1\n")
    (tmp_path / "leaderboards").mkdir()
    (tmp_path / "leaderboards" / "reacher.csv").write_text("task\n")
    git("add", ".")
    git("-c", "user.name=t", "-c", "user.email=t@t", "-c", "commit.gpgsign=false", "commit", "-qm", "start")
    clean = git_commit(tmp_path)
    assert re.fullmatch(r"[0-9a-f]{40}", clean)
    (tmp_path / "leaderboards" / "peg-fixed.csv").write_text("task\n")  # a sweep's --boards leaderboards
    (tmp_path / "leaderboards" / "reacher.csv").write_text("task\nreacher\n")
    assert git_commit(tmp_path) == clean
    (tmp_path / "plugin.py").write_text("y = 2\n")  # new code changes what runs
    assert git_commit(tmp_path) == clean + "+dirty"
    (tmp_path / "plugin.py").unlink()
    (tmp_path / "module.py").write_text("x = 2\n")
    assert git_commit(tmp_path) == clean + "+dirty"
    git("config", "status.showUntrackedFiles", "no")  # a user's setting does not hide new code
    (tmp_path / "module.py").write_text("x = 1\n")
    (tmp_path / "plugin.py").write_text("y = 2\n")
    assert git_commit(tmp_path) == clean + "+dirty"
    inside = tmp_path / "vendor"  # hcp-bench installed into another project's tree: not its commit
    inside.mkdir()
    assert git_commit(inside) is None


def test_a_run_made_on_other_robots_is_refused_by_resume_eval_and_finetune(tmp_path, capsys):
    """After `bank generate --force` a split's manifest hashes otherwise: going on with a run,
    or testing it, would use robots its run.json does not name."""
    assert main(["run", "--algo", "ddpg-her", "--split", "reacher-E", "--episodes", "2", "--out", str(tmp_path)]) == 0
    directory = tmp_path / "ddpg-her-reacher-E-seed0"
    (directory / "evaluation.json").unlink()
    info = json.loads((directory / "run.json").read_text())
    (directory / "run.json").write_text(json.dumps({**info, "split_sha256": "0" * 64}))
    commands = (
        ["run", "--resume", str(directory)],
        ["eval", "--run", str(directory), "--trials", "1", "--robots", "1"],
        ["finetune", "--run", str(directory), "--pool", "test:E", "--episodes", "1"],
    )
    for argv in commands:
        capsys.readouterr()
        assert main(argv) == 2, argv
        assert f"{directory} was made on other robots: its split_sha256 is 000000000000..." in capsys.readouterr().err
    assert not (directory / "evaluation.json").exists() and not (directory / "finetune").exists()
