"""`hcp-bench eval --run` and `hcp-bench run` as a user meets them: an evaluation sized as the
run's own test, said before it starts, timed as it goes and kept in the run directory; Ctrl-C
during a run; an `--out` that cannot hold run directories."""

import json
import shutil
import signal
import subprocess
import sys
import time

import pytest

from hcp_bench.cli import main
from hcp_bench.runner.evaluations import EVALUATIONS, EvaluationClock


@pytest.fixture(scope="module")
def smoke_run(tmp_path_factory):
    """A finished smoke run of DDPG+HER (5 episodes, one row; its test 1 trial x 2 robots)."""
    out = tmp_path_factory.mktemp("runs")
    assert main(["run", "--algo", "ddpg-her", "--split", "reacher-E", "--episodes", "5", "--out", str(out)]) == 0
    return out / "ddpg-her-reacher-E-seed0"


@pytest.fixture
def run(smoke_run, tmp_path):
    """A copy of the smoke run for one test (its evaluations are its own)."""
    directory = tmp_path / "ddpg-her-reacher-E-seed0"
    shutil.copytree(smoke_run, directory)
    return directory


def _kept(directory):
    return [json.loads(path.read_text()) for path in sorted((directory / EVALUATIONS).glob("*.json"))]


def test_eval_of_a_run_tests_as_its_own_test_says_so_first_and_keeps_the_results(run, capsys):
    assert main(["eval", "--run", str(run), "--pool", "test:E,test:A"]) == 0  # smoke: 1 trial x 2 robots, not 10 x 100
    captured = capsys.readouterr()
    plan = captured.err.splitlines()[0]
    assert plan.startswith(f"testing {run / 'checkpoint.pt'} (episode 5, step 1000) on 2 pools of reacher-E")
    assert "(test:E, test:A): 1 trial x 2 robots each, 4 episodes; about " in plan
    assert plan.endswith(" s an episode: its training's pace)")
    assert "test:E: success" in captured.out and "(1 trials x 2 robots)" in captured.out
    (path,) = sorted((run / EVALUATIONS).iterdir())
    assert path.name.endswith("Z-test-E+test-A.json") and f"kept in {path}" in captured.err
    (kept,) = _kept(run)
    assert kept["arguments"] == {
        "split": "reacher-E",
        "task": "reacher",
        "pools": ["test:E", "test:A"],
        "trials": 1,
        "robots": 2,
        "seed": 0,
        "hopper_steps": 2048,
        "device": "auto",
        "workers": 1,
    }
    assert kept["tested"] == {"checkpoint": "checkpoint.pt", "episodes": 5, "steps": 1000}
    assert kept["command"] == f"hcp-bench eval --run {run} --pool test:E,test:A" and kept["algorithm"] == "ddpg-her"
    assert [result["pool"] for result in kept["results"]] == ["test:E", "test:A"]
    assert kept["finished_at"] and kept["episodes"] == 4 and kept["seconds"] > 0

    # what is given wins; the pace is now the last evaluation's
    assert main(["eval", "--run", str(run), "--pool", "test:E", "--trials", "2", "--robots", "1", "--json"]) == 0
    captured = capsys.readouterr()
    assert [len(trial["robots"]) for trial in json.loads(captured.out)["results"][0]["trials"]] == [1, 1]
    assert "--json" in _kept(run)[-1]["command"] and _kept(run)[-1]["arguments"]["trials"] == 2
    assert main(["eval", "--run", str(run), "--quiet"]) == 0  # every test pool of its split
    assert sorted((run / EVALUATIONS).iterdir())[-1].name.endswith("-test-pools.json")
    assert len(_kept(run)[-1]["results"]) == 9 and capsys.readouterr().err == ""  # --quiet: nothing on stderr
    assert main(["eval", "--run", str(run), "--pool", "test:E"]) == 0
    assert "its last evaluation's pace, " in capsys.readouterr().err.splitlines()[0]


def test_eval_of_a_row_that_learns_nothing_measures_its_pace_and_a_row_built_here_keeps_the_full_protocol(
    tmp_path, capsys, monkeypatch
):
    argv = ["run", "--algo", "zero-action", "--split", "reacher-E", "--episodes", "1", "--out", str(tmp_path)]
    assert main(argv) == 0
    capsys.readouterr()
    directory = tmp_path / "zero-action-reacher-E-seed0"
    assert main(["eval", "--run", str(directory), "--pool", "test:E"]) == 0  # no rows: no training's pace
    plan = capsys.readouterr().err.splitlines()[0]
    assert plan.endswith("2 episodes; the time left is measured on its first episode")

    import hcp_bench.runner

    asked = []

    def not_run(algorithm, split, pool, task, **evaluation):
        asked.append((evaluation["trials"], evaluation["robots"]))
        raise KeyboardInterrupt  # stops it before any episode

    monkeypatch.setattr(hcp_bench.runner, "evaluate_pool", not_run)
    assert main(["eval", "--algo", "oracle", "--split", "reacher-E"]) == 130
    assert asked == [(10, 100)]  # the paper's protocol: a row built here has no run to follow
    assert capsys.readouterr().err.strip() == "hcp-bench: interrupted"


def test_plain_lines_say_the_time_left_and_a_slow_evaluation_says_it_after_its_first_episode(monkeypatch):
    from hcp_bench.runner import evaluations

    now = [0.0]
    monkeypatch.setattr(evaluations.time, "perf_counter", lambda: now[0])
    lines = []
    clock = EvaluationClock(episodes=500, known=False, report=lines.append)
    first = clock.progress("test:E", 250, pools_after=1)
    for done in range(1, 251):
        now[0] += 1.0  # a second an episode
        first(done, 250)
    second = clock.progress("test:A", 250, pools_after=0)
    for done in range(1, 101):
        now[0] += 1.0
        second(done, 250)
    assert lines == [
        "  test:E: 1/250 episodes, about 8.3 min left (1 more pool after it)",  # 499 s at 1 s an episode
        "  test:E: 100/250 episodes, about 6.7 min left (1 more pool after it)",
        "  test:E: 200/250 episodes, about 5.0 min left (1 more pool after it)",
        "  test:E: 250/250 episodes",
        "  test:A: 100/250 episodes, about 2.5 min left",
    ]
    quick = []
    clock = EvaluationClock(episodes=4, known=False, report=quick.append)  # seconds in all: no first line
    progress = clock.progress("test:E", 4, pools_after=0)
    for done in range(1, 5):
        progress(done, 4)
    assert quick == ["  test:E: 4/4 episodes"]


def test_eval_without_a_bar_prints_the_time_left(run, capsys, monkeypatch):
    from hcp_bench.runner import evaluations

    monkeypatch.setattr(evaluations, "LINE_EVERY_EPISODES", 1)
    assert main(["eval", "--run", str(run), "--pool", "test:E,test:A"]) == 0  # capsys is no terminal
    err = capsys.readouterr().err.splitlines()
    assert err[1].startswith("  test:E: 1/2 episodes, about ") and err[1].endswith(" min left (1 more pool after it)")
    assert err[2] == "  test:E: 2/2 episodes" and err[3].startswith("  test:A: 1/2 episodes, about ")
    assert err[3].endswith(" min left") and err[4] == "  test:A: 2/2 episodes"


def test_an_evaluation_interrupted_keeps_the_pools_it_finished(run, capsys, monkeypatch):
    import hcp_bench.runner
    from hcp_bench.runner.evaluation import evaluate_pool

    stop_at = ["test:E"]

    def interrupted_in_a_pool(algorithm, split, pool, *args, **kwargs):
        if pool in stop_at:
            raise KeyboardInterrupt
        return evaluate_pool(algorithm, split, pool, *args, **kwargs)

    monkeypatch.setattr(hcp_bench.runner, "evaluate_pool", interrupted_in_a_pool)
    assert main(["eval", "--run", str(run), "--pool", "test:E,test:A,test:B"]) == 130
    assert capsys.readouterr().err.strip().splitlines()[-1] == "hcp-bench: interrupted"
    assert not any((run / EVALUATIONS).iterdir())  # no pool finished: nothing kept
    stop_at[:] = ["test:A"]
    assert main(["eval", "--run", str(run), "--pool", "test:E,test:A,test:B"]) == 130
    (path,) = sorted((run / EVALUATIONS).iterdir())
    error = capsys.readouterr().err.strip().splitlines()[-1]
    assert error == f"hcp-bench: interrupted; the results of 1 of 3 pools are kept in {path}"
    (kept,) = _kept(run)
    assert [result["pool"] for result in kept["results"]] == ["test:E"] and kept["finished_at"] is None
    monkeypatch.undo()
    assert main(["eval", "--run", str(run), "--pool", "test:E"]) == 0  # an unfinished one gives no pace
    assert "its training's pace" in capsys.readouterr().err.splitlines()[0]


def test_ctrl_c_during_a_run_is_one_line_with_the_resume_command_and_the_resume_finishes(tmp_path):
    """SIGINT, as Ctrl-C sends it, once the run is training (its first row written: the imports
    of its first episodes are behind it), then the resume it names."""
    out = tmp_path / "runs"
    command = [sys.executable, "-m", "hcp_bench", "run", "--algo", "ddpg-her", "--split", "reacher-E"]
    command += ["--episodes", "30", "--out", str(out)]
    process = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    directory = out / "ddpg-her-reacher-E-seed0"
    deadline = time.monotonic() + 300
    while not (directory / "progress.csv").exists() and time.monotonic() < deadline and process.poll() is None:
        time.sleep(0.02)
    assert (directory / "run.json").exists() and process.poll() is None, "the run ended before Ctrl-C"
    process.send_signal(signal.SIGINT)
    _, error = process.communicate(timeout=120)
    assert (process.returncode, error.strip().splitlines()) == (
        130,
        [f"hcp-bench: interrupted; go on with: hcp-bench run --resume {directory}"],
    )
    assert not (directory / "evaluation.json").exists()
    assert main(["run", "--resume", str(directory)]) == 0
    assert json.loads((directory / "evaluation.json").read_text())["episodes"] == 30


def test_an_error_raised_while_ctrl_c_was_handled_is_the_interrupt(tmp_path, capsys, monkeypatch):
    """xacro, interrupted in its first import of yaml, raises an UnboundLocalError instead."""
    from hcp_bench.algorithms import get_algorithm

    def mishandled(self, budget, callback=None):
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt:
            raise UnboundLocalError("cannot access local variable 'ArgException'") from None

    monkeypatch.setattr(get_algorithm("ddpg-her"), "train", mishandled)
    argv = ["run", "--algo", "ddpg-her", "--split", "reacher-E", "--episodes", "5", "--out", str(tmp_path)]
    assert main(argv) == 130
    directory = tmp_path / "ddpg-her-reacher-E-seed0"
    assert capsys.readouterr().err == f"hcp-bench: interrupted; go on with: hcp-bench run --resume {directory}\n"


@pytest.mark.parametrize("where", ["a file", "a run directory"])
def test_an_out_that_is_a_file_or_a_run_directory_is_refused_in_one_line(where, smoke_run, tmp_path, capsys):
    if where == "a file":
        out = tmp_path / "runs.txt"
        out.write_text("")
        message = f"--out {out} is a file: name the folder the run directories are written in"
    else:
        out = smoke_run
        message = f"--out {out} is a run directory itself: name the folder that holds run directories"
    before = sorted(path.name for path in tmp_path.iterdir())
    argv = ["run", "--algo", "ddpg-her", "--split", "reacher-E", "--episodes", "5", "--out", str(out)]
    assert main(argv) == 2
    error = capsys.readouterr().err
    assert error.startswith(f"hcp-bench: error: {message}") and len(error.strip().splitlines()) == 1
    if where == "a run directory":
        assert error.strip().endswith(f"(such as {out.parent}), or go on with this run with --resume {out}")
        assert not (out / "ddpg-her-reacher-E-seed0").exists()
    assert sorted(path.name for path in tmp_path.iterdir()) == before
