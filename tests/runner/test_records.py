"""Records: a finished run published with its policy, checked by hash, loaded without training;
stage records that let a run whose folder is gone go on."""

import json
import shutil

import numpy as np
import pytest

from hcp_bench.algorithms import Budget
from hcp_bench.algorithms.checkpoint import read_checkpoint
from hcp_bench.runner import RunRequest, load_run, run_training
from hcp_bench.runner.records import (
    MANIFEST,
    POLICY,
    RecordMismatch,
    load_record,
    publish_record,
    restore_stage,
    stage_counts,
    verify_record,
    write_stage,
)
from hcp_bench.runner.rundir import info_of, read_progress
from hcp_bench.runner.train import resume


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    out = tmp_path_factory.mktemp("runs")
    request = RunRequest(algorithm="hcp-e", split="reacher-E", preset="smoke", budget=Budget(episodes=5), out=out)
    return run_training(request, report=lambda line: None)


def test_a_record_holds_the_run_and_its_policy_without_replay_and_acts_as_the_tested_policy(finished, tmp_path):
    record = publish_record(finished, tmp_path)
    assert record == tmp_path / "records" / "reacher" / "hcp-e-reacher-E-seed0-e5"
    manifest = verify_record(record)
    assert manifest["id"] == "reacher/hcp-e-reacher-E-seed0-e5" and manifest["policy"]["episodes"] == 5
    files = ["run.json", "progress.csv", "evaluation.json", POLICY, MANIFEST]
    assert sorted(p.name for p in record.iterdir()) == sorted(files)
    state = read_checkpoint(record / POLICY, "hcp-e")["state"]  # weights_only=True
    assert {"actor", "critic"} <= set(state) and not {"buffer", "actor_optimiser", "critic_optimiser"} & set(state)
    assert (record / POLICY).stat().st_size < 3e6  # the paper's four networks at float32
    published, info = load_record(record)
    trained, _ = load_run(finished, device="cpu", tested=True)
    env = trained.env
    for seed in range(3):
        observation, _ = env.reset(seed=seed)
        np.testing.assert_array_equal(published.act(observation), trained.act(observation))
    assert info["algorithm"] == "hcp-e" and published.episodes == 5


def test_a_record_whose_files_or_manifest_differ_is_refused_in_one_line(finished, tmp_path):
    record = publish_record(finished, tmp_path)
    manifest_sha = __import__("hashlib").sha256((record / MANIFEST).read_bytes()).hexdigest()
    verify_record(record, manifest_sha)
    with pytest.raises(RecordMismatch, match="not the one its board row names"):
        verify_record(record, "0" * 64)
    progress = record / "progress.csv"
    progress.write_text(progress.read_text() + "\n")
    with pytest.raises(RecordMismatch, match=r"progress.csv does not match its record") as caught:
        load_record(record)
    assert "\n" not in str(caught.value)
    record = publish_record(finished, tmp_path)  # replaced whole
    (record / POLICY).unlink()
    with pytest.raises(RecordMismatch, match="policy.pt is missing"):
        verify_record(record)


def test_a_run_whose_folder_is_gone_goes_on_from_its_stage_record_with_an_empty_replay(tmp_path):
    out = tmp_path / "runs"
    request = RunRequest(algorithm="hcp-e", split="reacher-E", preset="smoke", budget=Budget(episodes=10), out=out)
    directory = request.directory
    partial = RunRequest(algorithm="hcp-e", split="reacher-E", preset="smoke", budget=Budget(episodes=5), out=out)
    run_training(partial, report=lambda line: None)  # a run that got to episode 5 of its budget ...
    info = json.loads((directory / "run.json").read_text())
    info["budget"]["episodes"] = 10
    (directory / "run.json").write_text(json.dumps(info))
    (directory / "evaluation.json").unlink()  # ... and had not finished
    shutil.rmtree(directory / "tested", ignore_errors=True)
    stage = write_stage(directory, tmp_path / "boards", "hcp-e-reacher-E-seed0-e10")
    assert stage_counts(stage) == {"episodes": 5, "steps": 1000}
    shutil.rmtree(directory)  # the machine is gone; git kept the stage
    restore_stage(stage, directory)
    assert info_of(directory)["stage_restarts"] == [
        {"episodes": 5, "steps": 1000, "replay": "empty", "stage": "hcp-e-reacher-E-seed0-e10"}
    ]
    restored, _ = load_run(directory, device="cpu")
    assert restored.episodes == 5 and restored.buffer.size == 0
    resume(directory, report=lambda line: None)
    assert [int(row["episodes"]) for row in read_progress(directory)] == [5, 10]
    assert (directory / "evaluation.json").is_file()
    with pytest.raises(FileExistsError):
        restore_stage(stage, directory)


def test_eval_record_tests_the_published_policy_on_pools_and_on_robots_a_user_brings(finished, tmp_path, capsys):
    from hcp_bench.cli import main
    from hcp_bench.leaderboard.build import build, read_rows

    boards = tmp_path / "boards"
    record = publish_record(finished, boards)
    build(boards / "records", boards, report=lambda line: None)
    (row,) = [r for r in read_rows(boards / "reacher.csv") if r["pool"] == "test:E"]
    assert row["record"] == "records/reacher/hcp-e-reacher-E-seed0-e5" and len(row["record_sha256"]) == 64
    assert main(["eval", "--record", str(record), "--pool", "test:A", "--trials", "1", "--robots", "2", "--json"]) == 0
    (result,) = json.loads(capsys.readouterr().out)["results"]
    assert result["pool"] == "test:A" and len(result["trials"][0]["robots"]) == 2
    robots = tmp_path / "mine"
    assert main(["robots", "sample", "--type", "J", "--count", "2", "--seed", "0", "--out", str(robots)]) == 0
    capsys.readouterr()
    assert main(["eval", "--record", str(record), "--robots-dir", str(robots), "--trials", "1", "--json"]) == 0
    (result,) = json.loads(capsys.readouterr().out)["results"]
    assert result["trials"][0]["robots"] == ["J-s0-0000", "J-s0-0001"]
    hoppers = tmp_path / "hoppers"
    assert main(["robots", "sample", "--type", "hopper", "--count", "1", "--out", str(hoppers)]) == 0
    capsys.readouterr()
    assert main(["eval", "--record", str(record), "--robots-dir", str(hoppers)]) == 2
    assert "is a hopper; the record's policy drives manipulator robots" in capsys.readouterr().err
    (record / "evaluation.json").write_text((record / "evaluation.json").read_text() + " ")
    assert main(["eval", "--record", str(record), "--pool", "test:A", "--trials", "1", "--robots", "2"]) == 2
    error = capsys.readouterr().err.strip()
    assert error.endswith("evaluation.json does not match its record (sha256 differs from record.json's)")
    assert "\n" not in error


def test_a_board_row_pins_its_records_manifest(finished, tmp_path, capsys):
    from hcp_bench.cli import main
    from hcp_bench.leaderboard.build import build

    boards = tmp_path / "boards"
    record = publish_record(finished, boards)
    build(boards / "records", boards, report=lambda line: None)
    manifest = json.loads((record / MANIFEST).read_text())
    manifest["seed"] = 1  # a manifest rewritten to match files changed with it
    (record / MANIFEST).write_text(json.dumps(manifest))
    assert main(["eval", "--record", str(record), "--pool", "test:A", "--trials", "1", "--robots", "2"]) == 2
    assert "its record.json is not the one its board row names" in capsys.readouterr().err


def test_a_robot_the_policy_cannot_drive_is_refused_by_name():
    from hcp_bench.runner.records import check_drivable
    from tests.conftest import nominal_spec

    trained_on_six = {"task": "peg-fixed", "split": "peg-fixed-I"}  # types A-H: at most 6 joints
    check_drivable(trained_on_six, [nominal_spec("E")])
    with pytest.raises(ValueError, match="'test-I' has 7 actuated joints; .* at most 6"):
        check_drivable(trained_on_six, [nominal_spec("I")])


def test_finetune_starts_from_a_record(finished, tmp_path):
    from hcp_bench.cli import main

    record = publish_record(finished, tmp_path / "boards")
    out = tmp_path / "from-records"
    arguments = ["finetune", "--record", str(record), "--pool", "test:E", "--episodes", "2", "--robots", "2"]
    assert main([*arguments, "--out", str(out), "--no-scratch"]) == 0
    tuned = out / record.name / "finetune" / "test-E"
    assert json.loads((tuned / "finetune.json").read_text())["start"]["episodes"] == 5  # the record's policy
    assert [int(row["episodes"]) for row in read_progress(tuned / "pretrained")] == [0, 1, 2]
