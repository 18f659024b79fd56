"""`hcp-bench sweep`: every combination as a resumable run, skipped when done, retried from its
checkpoint when it fails, on a local process pool or a local Ray instance, gathered into the
leaderboards."""

import csv
import json
import multiprocessing
import os
import socket
import sys
from pathlib import Path

import pytest

from hcp_bench.algorithms import Budget
from hcp_bench.cli import main
from hcp_bench.runner import sweep as sweep_module
from hcp_bench.runner.invocation import recording
from hcp_bench.runner.sweep import check_ray_address, parse_seeds, run_or_resume, sweep_requests


def _rows(path):
    with path.open() as stream:
        return list(csv.DictReader(stream))


@pytest.mark.parametrize("text, seeds", [("0-2", [0, 1, 2]), ("0,2,5", [0, 2, 5]), ("3", [3]), ("0-1,4", [0, 1, 4])])
def test_seed_ranges(text, seeds):
    assert parse_seeds(text) == seeds


@pytest.mark.parametrize("text", ["2-1", "a", "-1", "0,0", "0-", "0-99999"])
def test_a_bad_seed_range_is_one_line(text, capsys, tmp_path):
    argv = ["sweep", "--algos", "random", "--splits", "hopper", "--seeds", text, "--out", str(tmp_path)]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "--seeds" in err and err.count("\n") == 1 and not list(tmp_path.iterdir())


def test_the_ray_backend_without_ray_installed_is_one_line(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)  # `import ray` raises ImportError, as where it is not installed
    argv = ["sweep", "--algos", "random", "--splits", "hopper", "--backend", "ray", "--out", str(tmp_path / "runs")]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err == "hcp-bench: error: --backend ray needs Ray: pip install 'hcp-bench[ray]'\n"
    assert not list(tmp_path.iterdir())


def test_negative_retries_are_one_line(tmp_path, capsys):
    argv = ["sweep", "--algos", "random", "--splits", "hopper", "--retries", "-1", "--out", str(tmp_path)]
    assert main(argv) == 2
    assert "retries: expected 0 or more" in capsys.readouterr().err and not list(tmp_path.iterdir())


def test_boards_or_out_that_cannot_be_folders_fail_before_anything_runs(tmp_path, capsys):
    file = tmp_path / "file"
    file.write_text("")
    runs = tmp_path / "runs"
    argv = ["sweep", "--algos", "random", "--splits", "hopper", "--out", str(runs), "--boards", str(file / "boards")]
    assert main(argv) == 2
    assert f"boards {file / 'boards'}: {file} is a file, not a folder" in capsys.readouterr().err
    assert not runs.exists()
    assert main(["sweep", "--algos", "random", "--splits", "hopper", "--out", str(file)]) == 2
    assert f"out {file}: {file} is a file, not a folder" in capsys.readouterr().err


def _closed_port():
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def test_a_ray_address_where_nothing_answers_fails_at_once(tmp_path, capsys):
    address = f"127.0.0.1:{_closed_port()}"
    argv = ["sweep", "--algos", "random", "--splits", "hopper", "--backend", "ray", "--address", address]
    assert main([*argv, "--out", str(tmp_path)]) == 2  # ray.init would retry it for minutes
    assert f"address {address}: nothing answers at {address}" in capsys.readouterr().err
    assert not list(tmp_path.iterdir())
    assert main([*argv[:-4], "--address", address, "--out", str(tmp_path)]) == 2  # the local backend
    assert "it needs --backend ray" in capsys.readouterr().err
    with pytest.raises(ValueError, match="expected HOST:PORT"):
        check_ray_address("head-without-port")
    with socket.socket() as head:  # something listening: the check passes
        head.bind(("127.0.0.1", 0))
        head.listen()
        check_ray_address(f"127.0.0.1:{head.getsockname()[1]}")
        check_ray_address(f"ray://127.0.0.1:{head.getsockname()[1]}")


def test_a_name_given_twice_fails_before_anything_runs(tmp_path, capsys):
    argv = ["sweep", "--algos", "random,zero-action,random", "--splits", "hopper", "--out", str(tmp_path)]
    assert main(argv) == 2
    assert "algorithm random named twice" in capsys.readouterr().err and not list(tmp_path.iterdir())


def test_run_directories_are_absolute_so_ray_workers_write_where_the_boards_are_built(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (request,) = sweep_requests(["zero-action"], ["hopper"], [0], out=Path("runs"))
    assert request.directory == tmp_path / "runs" / "zero-action-hopper-seed0"


def test_an_unknown_name_fails_before_anything_runs(tmp_path, capsys):
    argv = ["sweep", "--algos", "random,ppoo", "--splits", "hopper", "--out", str(tmp_path)]
    assert main(argv) == 2
    assert "ppo" in capsys.readouterr().err and not list(tmp_path.iterdir())


def test_held_out_names_each_splits_own_pool_and_set_reaches_every_run(tmp_path, capsys):
    requests = sweep_requests(
        ["hcp-e", "ddpg-her"],
        ["reacher-E", "reacher-H"],
        [0],
        zero_shot=["held-out", "test:A"],
        overrides=["overlap=true"],
    )
    assert {(r.split, r.sizes.zero_shot_pools) for r in requests} == {
        ("reacher-E", ("test:E", "test:A")),
        ("reacher-H", ("test:H", "test:A")),
    }
    assert all(r.overrides == ("overlap=true",) for r in requests)
    argv = ["sweep", "--algos", "hcp-e,ppo", "--splits", "reacher-E", "--set", "overlap=true", "--out", str(tmp_path)]
    assert main(argv) == 2  # ppo has no field overlap: refused before anything runs
    assert "no field 'overlap'" in capsys.readouterr().err and not list(tmp_path.iterdir())
    argv = [
        "sweep",
        "--algos",
        "hcp-e",
        "--splits",
        "reacher-E,hopper",
        "--zero-shot",
        "test:E",
        "--out",
        str(tmp_path),
    ]
    assert main(argv) == 2
    assert "split 'hopper' has no test pool 'test:E'" in capsys.readouterr().err


def test_a_local_sweep_runs_every_combination_then_skips_them_and_builds_the_board(tmp_path, capsys):
    runs, boards = tmp_path / "runs", tmp_path / "boards"
    argv = ["sweep", "--algos", "zero-action,random", "--splits", "hopper", "--seeds", "0-1", "--steps", "1"]
    argv += ["--out", str(runs), "--boards", str(boards), "--workers", "2"]
    assert main(argv) == 0
    assert sorted(path.parent.name for path in runs.glob("*/run.json")) == [
        "random-hopper-seed0",
        "random-hopper-seed1",
        "zero-action-hopper-seed0",
        "zero-action-hopper-seed1",
    ]
    for path in runs.glob("*/run.json"):  # the sweep's line, not the spawned worker's (pytest's)
        assert json.loads(path.read_text())["command"] == "hcp-bench " + " ".join(argv)
    assert sorted((row["algorithm"], row["seeds"]) for row in _rows(boards / "hopper.csv")) == [
        ("random", "2"),
        ("zero-action", "2"),
    ]
    capsys.readouterr()
    assert main(argv) == 0
    assert capsys.readouterr().out.count("done before") == 4
    other_budget = [*argv[: argv.index("--steps")], "--steps", "2", *argv[argv.index("--steps") + 2 :]]
    assert main(other_budget) == 2  # a finished run of another budget is not "done before"
    assert "holds a run made otherwise (budget steps 1 there, 2 asked)" in capsys.readouterr().err


def test_a_sweep_tests_each_runs_pools_in_test_workers_with_the_same_results(tmp_path):
    """`--test-workers 2`: each run's nine pools in two processes (the run's log says so), with
    the results of one process."""
    argv = ["sweep", "--algos", "zero-action", "--splits", "reacher-E", "--workers", "1"]
    for name, extra in (("one", []), ("two", ["--test-workers", "2"])):
        assert main([*argv, *extra, "--out", str(tmp_path / name), "--boards", str(tmp_path / f"{name}-boards")]) == 0
    one, two = (tmp_path / name / "zero-action-reacher-E-seed0" for name in ("one", "two"))
    results = [json.loads((run / "evaluation.json").read_text())["results"] for run in (one, two)]
    assert results[0] == results[1] and len(results[0]) == 9
    log = (two / "sweep.log").read_text()
    assert "testing 9 pools in 2 processes" in log and "(9/9 pools)" in log
    assert "in 2 processes" not in (one / "sweep.log").read_text()


def test_a_hopper_sweep_without_the_floor_says_so_once_at_its_end(tmp_path, capsys):
    argv = ["sweep", "--algos", "random", "--splits", "hopper", "--seeds", "0-1", "--steps", "1", "--workers", "1"]
    assert main([*argv, "--out", str(tmp_path / "runs"), "--boards", str(tmp_path / "boards")]) == 0
    lines = capsys.readouterr().out.splitlines()
    (warning,) = [line for line in lines if "no zero-action row on hopper test:hopper" in line]
    assert lines.index(warning) > max(index for index, line in enumerate(lines) if line.endswith(": finished"))


def test_a_sweep_stopped_after_its_first_run_keeps_that_runs_row(tmp_path):
    runs, boards = tmp_path / "runs", tmp_path / "boards"
    requests = sweep_requests(["zero-action"], ["hopper"], [0, 1], budget=Budget(steps=1), out=runs)

    def stopping(line):
        if line.endswith(": finished"):
            raise KeyboardInterrupt  # Ctrl-C as the first run's outcome comes in

    with pytest.raises(KeyboardInterrupt):
        sweep_module.sweep(requests, backend="local", workers=1, boards=boards, report=stopping)
    (row,) = _rows(boards / "hopper.csv")
    assert row["seed_list"] == "0"
    assert not (requests[1].directory / "evaluation.json").exists()  # stopped, not run to its end


def _fails_once_after_five_episodes(monkeypatch):
    """Makes the next run train and checkpoint five episodes, then fail; the attempts after it
    run as they would. Returns the episodes each attempt started from."""
    from hcp_bench.runner import train

    real = train._continue
    calls = []

    def fails_after_five_episodes(algorithm, plan, directory, rows, report, bar, events=train.NO_EVENTS):
        calls.append(getattr(algorithm, "episodes", 0))
        if len(calls) == 1:  # train and checkpoint the first row, then fail
            short = plan.request.__class__(**{**plan.request.__dict__, "budget": Budget(episodes=5)})
            real(
                algorithm,
                train.RunPlan(short, plan.algorithm_class, plan.config, plan.task),
                directory,
                rows,
                report,
                bar,
                events,
            )
            (directory / "evaluation.json").unlink()
            raise RuntimeError("the machine went away")
        return real(algorithm, plan, directory, rows, report, bar, events)

    monkeypatch.setattr(train, "_continue", fails_after_five_episodes)
    return calls


def test_a_failed_run_is_tried_again_from_its_checkpoint(tmp_path, monkeypatch):
    (request,) = sweep_requests(["ddpg-her"], ["reacher-E"], [0], budget=Budget(episodes=10), out=tmp_path)
    calls = _fails_once_after_five_episodes(monkeypatch)
    outcome = run_or_resume(request, retries=1)
    assert outcome["status"] == "finished" and outcome["attempts"] == 2
    assert calls == [0, 5]  # the second attempt resumed at the checkpoint, not from scratch
    assert "the machine went away" in (request.directory / "sweep.log").read_text()
    assert [row["episodes"] for row in _rows(request.directory / "progress.csv")] == ["5", "10"]


def test_a_ray_task_that_fails_raises_so_that_rays_retry_resumes_it_from_its_checkpoint(tmp_path, monkeypatch):
    """On Ray a run is tried once per task; a failure raises, Ray runs the task again
    (`max_retries`, `retry_exceptions`), and that call resumes from the checkpoint."""
    (request,) = sweep_requests(["ddpg-her"], ["reacher-E"], [0], budget=Budget(episodes=10), out=tmp_path)
    calls = _fails_once_after_five_episodes(monkeypatch)
    with pytest.raises(RuntimeError, match="the machine went away"):
        sweep_module._ray_run(request, "hcp-bench sweep ...")
    outcome = sweep_module._ray_run(request, "hcp-bench sweep ...")  # as Ray's retry calls it
    assert outcome["status"] == "finished" and calls == [0, 5]
    assert [row["episodes"] for row in _rows(request.directory / "progress.csv")] == ["5", "10"]


def test_a_run_that_crashes_logs_its_traceback_and_the_sweep_exits_1_not_2(tmp_path, monkeypatch, capsys):
    """A bug in a run is not the user's mistake: before, the sweep said so with exit 2 and kept
    only the error's one line. A run that refuses its task (CannotRun) is the user's: exit 2."""
    from hcp_bench.runner import train

    def crashes(request, report):
        raise ValueError("a bug deep in training")

    monkeypatch.setattr(train, "run_training", crashes)
    (request,) = sweep_requests(["random"], ["hopper"], [0], budget=Budget(steps=1), out=tmp_path)
    assert run_or_resume(request, retries=0)["error"] == "ValueError: a bug deep in training"
    log = (request.directory / "sweep.log").read_text()
    assert "Traceback (most recent call last)" in log and "in crashes" in log

    outcomes = {
        "crashed": [{"directory": "runs/a", "status": "failed", "error": "ValueError: a bug"}],
        "refused": [{"directory": "runs/b", "status": "failed", "error": "CannotRun: no goal env", "retry": False}],
    }
    argv = ["sweep", "--algos", "random", "--splits", "hopper", "--steps", "1", "--out", str(tmp_path / "runs")]
    for kind, code in (("crashed", 1), ("refused", 2)):
        monkeypatch.setattr(sweep_module, "sweep", lambda requests, kind=kind, **options: outcomes[kind])
        assert main(argv) == code
        error = capsys.readouterr().err
        assert "1 of 1 runs failed" in error and ("sweep.log holds its traceback" in error) == (kind == "crashed")


def test_a_run_that_another_process_runs_is_not_tried_again_and_is_the_users_to_settle(tmp_path):
    """A second process on one run directory is refused (`holding_run`); retrying would too."""
    import fcntl

    (request,) = sweep_requests(["random"], ["hopper"], [0], budget=Budget(steps=1), out=tmp_path)
    request.directory.mkdir(parents=True)
    with (request.directory / ".run.lock").open("a") as held:
        fcntl.flock(held, fcntl.LOCK_EX)  # as a `--resume` of the same run holds it
        outcome = run_or_resume(request, retries=2)
    assert outcome["retry"] is False and "is being run by another process now" in outcome["error"]
    assert not (request.directory / "run.json").exists()


def test_a_huge_seed_range_is_refused_before_it_is_listed(capsys):
    import time

    started = time.perf_counter()
    with pytest.raises(ValueError, match="names 1,000,000,001 seeds; a sweep takes at most 1,000"):
        parse_seeds("0-1000000000")
    assert time.perf_counter() - started < 1.0  # before: a list of a billion seeds (minutes, gigabytes)


def test_a_local_worker_that_dies_breaks_no_sweep(tmp_path):
    """SIGKILL of a local worker mid-run (as the OOM killer would): its run goes on from its
    checkpoint in a new process pool, and the run that had not begun runs there too."""
    import signal
    import threading
    import time

    runs = tmp_path / "runs"
    requests = sweep_requests(["ddpg-her"], ["reacher-E"], [0, 1], budget=Budget(episodes=10), out=runs)
    outcomes, lines = [], []
    thread = threading.Thread(
        target=lambda: outcomes.extend(
            sweep_module.sweep(requests, backend="local", workers=1, boards=None, report=lines.append)
        ),
        daemon=True,  # a sweep that hangs fails the test below, not pytest
    )
    thread.start()
    deadline = time.monotonic() + 300
    while not (requests[0].directory / "checkpoint.pt").exists():  # the first row is written
        assert time.monotonic() < deadline and thread.is_alive()
        time.sleep(0.05)
    (worker,) = multiprocessing.active_children()
    os.kill(worker.pid, signal.SIGKILL)
    thread.join(600)
    assert [outcome["status"] for outcome in outcomes] == ["finished", "finished"]
    assert "a worker process died: 2 run(s) go on in a new process pool" in lines
    log = (requests[0].directory / "sweep.log").read_text()
    assert "the worker process died" in log and "resuming" in log  # from its checkpoint
    assert [row["episodes"] for row in _rows(requests[0].directory / "progress.csv")] == ["5", "10"]
    assert "died" not in (requests[1].directory / "sweep.log").read_text()


def test_a_two_trial_sweep_on_a_local_ray_instance(tmp_path):
    """Beside the two trials, a run that cannot work (DDPG+HER needs a goal env; the hopper is
    none) fails at once, without a retry that would fail the same way: it is reported as
    failed, and the others are gathered."""
    pytest.importorskip("ray")
    runs, boards = tmp_path / "runs", tmp_path / "boards"
    requests = sweep_requests(["zero-action"], ["hopper"], [0, 1], budget=Budget(steps=1), out=runs)
    requests += sweep_requests(["ddpg-her"], ["hopper"], [0], budget=Budget(steps=1), out=runs)
    with recording("hcp-bench sweep --backend ray ..."):  # as `main` holds the sweep's line
        outcomes = sweep_module.sweep(requests, backend="ray", workers=2, boards=boards, report=lambda line: None)
    assert [outcome["status"] for outcome in outcomes] == ["finished", "finished", "failed"]
    assert "cannot train on hopper" in outcomes[2]["error"]
    log = (requests[2].directory / "sweep.log").read_text()
    assert log.startswith("cannot run: ddpg-her cannot train on hopper") and log.count("\n") == 1  # one try
    assert not (requests[2].directory / "run.json").exists()
    (row,) = _rows(boards / "hopper.csv")
    assert row["algorithm"] == "zero-action" and row["seeds"] == "2"
    recorded = json.loads((requests[0].directory / "run.json").read_text())["command"]
    assert recorded == "hcp-bench sweep --backend ray ..."  # the driver's line, not the Ray worker's


@pytest.mark.timeout(300)
def test_ctrl_c_cancels_a_sweeps_tasks_on_a_ray_cluster_it_did_not_start(tmp_path):
    """On a cluster that outlives the sweep (here a local instance started before it), Ctrl-C
    cancels the running tasks: before, they ran on to their ends with nobody to gather them."""
    ray = pytest.importorskip("ray")
    import os
    import signal
    import threading
    import time

    def free_cpus():
        return ray.available_resources().get("CPU", 0)

    def wait_for(condition, seconds):
        deadline = time.monotonic() + seconds
        while not condition() and time.monotonic() < deadline:
            time.sleep(0.2)

    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        requests = sweep_requests(["ddpg-her"], ["reacher-E"], [0, 1], budget=Budget(episodes=100_000), out=tmp_path)

        both_ran = []

        def ctrl_c_once_both_run():  # no Ray call here: on a loaded machine one can wait on the cluster for minutes
            wait_for(lambda: all((r.directory / "run.json").is_file() for r in requests), 120)
            both_ran.append(all((r.directory / "run.json").is_file() for r in requests))
            os.kill(os.getpid(), signal.SIGINT)  # a real Ctrl-C, which also wakes a call blocked in Ray's C++

        threading.Thread(target=ctrl_c_once_both_run, daemon=True).start()
        with pytest.raises(KeyboardInterrupt):
            sweep_module.sweep(requests, backend="ray", workers=2, boards=tmp_path / "boards", report=lambda line: None)
        assert both_ran == [True]  # the interrupt came while both tasks ran
        assert ray.is_initialized()  # the sweep leaves a cluster it did not start running
        wait_for(lambda: free_cpus() == 2, 60)
        assert free_cpus() == 2  # no task runs on
    finally:
        ray.shutdown()


def test_local_workers_end_when_the_sweep_is_killed(tmp_path):
    """SIGKILL of the sweep process leaves no worker behind (its workers poll their parent)."""
    import os
    import signal
    import subprocess
    import sys
    import time

    script = tmp_path / "sweep_parent.py"
    script.write_text(
        "import multiprocessing, os, time\n"
        "from concurrent.futures import ProcessPoolExecutor\n"
        "from hcp_bench.runner.sweep import exit_with_parent\n"
        "if __name__ == '__main__':\n"
        "    context = multiprocessing.get_context('spawn')\n"
        "    pool = ProcessPoolExecutor(1, mp_context=context, initializer=exit_with_parent,\n"
        "                               initargs=(os.getpid(), 0.1))\n"
        "    print(pool.submit(os.getpid).result(), flush=True)\n"
        "    pool.submit(time.sleep, 120)\n"
        "    time.sleep(120)\n"
    )
    parent = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE, text=True)
    worker = int(parent.stdout.readline())
    os.kill(parent.pid, signal.SIGKILL)
    parent.wait()
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline:
        try:
            os.kill(worker, 0)
        except ProcessLookupError:
            break
        time.sleep(0.1)
    else:
        os.kill(worker, signal.SIGKILL)
        raise AssertionError("the worker outlived its sweep by 10 s")
