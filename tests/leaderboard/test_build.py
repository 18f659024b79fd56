"""Leaderboards: one row per (split, pool, algorithm, budget, config), statistics that match an
independent computation, provenance, merging under a lock, and export."""

import csv
import hashlib
import json
import multiprocessing
import re

import numpy as np
import pytest

from hcp_bench.cli import main
from hcp_bench.leaderboard import COLUMNS, build, export, leaderboard_rows
from hcp_bench.leaderboard.build import read_rows
from hcp_bench.leaderboard.export import collected_rows
from hcp_bench.robots.splits import split_sha256


def _today_cpu(algorithm):
    """The algorithm's `cpu` config as a run of today records it."""
    import dataclasses

    from hcp_bench.algorithms import get_algorithm

    config = get_algorithm(algorithm).preset("cpu")
    return dataclasses.asdict(config) if dataclasses.is_dataclass(config) else {}


def _fake_run(root, name, seed, scores, config=None, algorithm="hcp-e", pool="test:E"):
    """A finished run directory with the given trial scores on one pool (its config today's
    `cpu`, unless given)."""
    directory = root / name
    directory.mkdir(parents=True)
    run = {
        "algorithm": algorithm,
        "distribution": "hcp-bench",
        "distribution_version": "0.1.0",
        "preset": "cpu",
        "config": _today_cpu(algorithm) if config is None else config,
        "split": "reacher-E",
        "split_sha256": "s" * 64,
        "bank_sha256": "b" * 64,
        "task": "reacher",
        "seed": seed,
        "budget": {"episodes": 100, "steps": None},
        "git_commit": "abc123",
        "platform": "Linux-test",
    }
    trials = [
        {"robots": [f"E-test-{k:04d}"], "score": s, "distance": 0.1, "length": 50.0} for k, s in enumerate(scores)
    ]
    evaluation = {
        "algorithm": algorithm,
        "episodes": 100,
        "steps": 19_000 + 1_000 * seed,  # episodes end early at success
        "training_seconds": 60.0 * (seed + 1),
        "finished_at": f"2026-12-1{seed}T00:00:00+00:00",
        "results": [{"pool": pool, "metric": "success", "trials": trials}],
    }
    (directory / "run.json").write_text(json.dumps(run))
    (directory / "evaluation.json").write_text(json.dumps(evaluation))
    return directory


SEEDS = {0: [0.5, 0.6], 1: [0.7, 0.9], 2: [0.2, 0.4], 3: [0.8, 0.8]}


def test_a_row_pools_the_seeds_trials_and_gives_the_iqm_with_its_interval(tmp_path):
    for seed, scores in SEEDS.items():
        _fake_run(tmp_path, f"hcp-e-seed{seed}", seed, scores)
    _fake_run(tmp_path, "unfinished", 9, [1.0]).joinpath("evaluation.json").unlink()
    (row,) = leaderboard_rows(tmp_path)
    trials = [s for scores in SEEDS.values() for s in scores]
    seed_means = [np.mean(scores) for scores in SEEDS.values()]
    assert row["seeds"] == 4 and row["seed_list"] == "0 1 2 3"
    assert row["mean"] == pytest.approx(np.mean(trials)) and row["std"] == pytest.approx(np.std(trials))
    assert sorted(seed_means) == pytest.approx([0.3, 0.55, 0.8, 0.8])
    assert row["iqm"] == pytest.approx((0.55 + 0.8) / 2)  # a quarter trimmed at each end: the middle two
    assert min(seed_means) - 1e-6 <= row["iqm_low"] < row["iqm"] < row["iqm_high"] <= max(seed_means) + 1e-6
    assert row["wall_seconds"] == pytest.approx(150.0) and row["date"] == "2026-12-13T00:00:00+00:00"
    assert row["command"].endswith("--episodes 100 --seed N (N in 0 1 2 3)")
    assert (row["budget_episodes"], row["budget_steps"]) == (100, None)
    assert (row["trained_episodes"], row["trained_steps"]) == (100, 20_500)  # both counted, the seeds' mean
    assert set(row) == set(COLUMNS)


def test_below_four_seeds_the_iqm_trims_none(tmp_path):
    for seed, scores in {0: [0.2], 1: [0.5], 2: [0.9]}.items():
        _fake_run(tmp_path, f"hcp-e-seed{seed}", seed, scores)
    (row,) = leaderboard_rows(tmp_path)
    assert row["iqm"] == pytest.approx((0.2 + 0.5 + 0.9) / 3)
    assert 0.2 - 1e-6 <= row["iqm_low"] < row["iqm"] < row["iqm_high"] <= 0.9 + 1e-6


def test_another_config_or_algorithm_is_another_row(tmp_path):
    _fake_run(tmp_path, "a", 0, [0.5])
    _fake_run(tmp_path, "b", 0, [0.5], config={"actor_lr": 1e-3})
    _fake_run(tmp_path, "c", 0, [0.5], algorithm="ddpg-her")
    rows = leaderboard_rows(tmp_path)
    assert len(rows) == 3 and len({row["config_sha256"] for row in rows}) == 2


def test_a_run_recorded_before_a_field_came_shares_the_row_of_one_at_the_value_it_ran_with(tmp_path):
    """`decay_biases` came on 2026-12-18; runs before it decayed the critic's biases, as `cpu`
    does today (its `FIELDS_ADDED`), so today's `cpu` run and one recorded without the field are
    one row; `decay_biases=False` (as `paper`) is another, and so is any other field's change."""
    today = _today_cpu("hcp-e")
    assert today["decay_biases"] is True
    before = {name: value for name, value in today.items() if name != "decay_biases"}
    _fake_run(tmp_path, "today", 0, [0.5], config=today)
    _fake_run(tmp_path, "before", 1, [0.7], config=before)
    _fake_run(tmp_path, "spared", 2, [0.5], config={**today, "decay_biases": False})
    _fake_run(tmp_path, "lr", 3, [0.5], config={**before, "actor_lr": 1e-4})
    rows = {row["seed_list"]: row for row in leaderboard_rows(tmp_path)}
    assert set(rows) == {"0 1", "2", "3"}
    # the hash leaves out the fields added since at the values they were added with
    assert (today["learn_during_warmup"], today["achieved_goal_input"]) == (True, False)
    hashed = {name: value for name, value in before.items() if name != "learn_during_warmup"}
    assert rows["0 1"]["config_sha256"] == hashlib.sha256(json.dumps(hashed, sort_keys=True).encode()).hexdigest()


def test_a_board_built_before_the_hash_left_added_fields_out_gets_the_row_under_its_new_hash(tmp_path):
    """Boards before 2026-12-18 hashed the recorded config as it was: rebuilding one replaces
    such a row (the same seeds) by the row under today's hash, and says so, instead of adding
    a second row of the same runs."""
    runs, boards, lines = tmp_path / "runs", tmp_path / "boards", []
    before = {name: value for name, value in _today_cpu("hcp-e").items() if name != "decay_biases"}
    _fake_run(runs, "a", 0, [0.5], config=before)
    build(runs, boards)
    (row,) = read_rows(boards / "reacher.csv")
    raw = hashlib.sha256(json.dumps(before, sort_keys=True).encode()).hexdigest()
    assert row["config_sha256"] != raw
    text = (boards / "reacher.csv").read_text()
    (boards / "reacher.csv").write_text(text.replace(row["config_sha256"], raw))  # as built before
    build(runs, boards, report=lines.append)
    assert [other["config_sha256"] for other in read_rows(boards / "reacher.csv")] == [row["config_sha256"]]
    assert lines == [
        f"{boards / 'reacher.csv'}: the row of hcp-e on reacher-E test:E under config {raw[:8]} "
        f"(as hashed before 2026-12-18) is now under {row['config_sha256'][:8]}"
    ]


def _build_many(runs, out, times):
    for _ in range(times):
        build(runs, out)


def test_builders_at_once_never_corrupt_a_board_and_keep_each_others_rows(tmp_path):
    first, second, out = tmp_path / "first", tmp_path / "second", tmp_path / "boards"
    _fake_run(first, "x", 0, [0.5], algorithm="hcp-e")
    _fake_run(second, "y", 0, [0.5], algorithm="ddpg-her")
    context = multiprocessing.get_context("fork")
    workers = [context.Process(target=_build_many, args=(runs, out, 15)) for runs in (first, second)]
    for worker in workers:
        worker.start()
    for worker in workers:
        worker.join(timeout=120)
        assert worker.exitcode == 0
    with (out / "reacher.csv").open() as stream:
        rows = list(csv.DictReader(stream))
    assert sorted(row["algorithm"] for row in rows) == ["ddpg-her", "hcp-e"]
    assert not list(out.glob("*.tmp"))


@pytest.mark.parametrize(
    "broken, text, message",
    [
        ("run.json", '{"algorithm": "hcp-e", ', "is not readable JSON"),  # cut off mid-write by another tool
        ("evaluation.json", '{"algorithm": "hcp-e", ', "is not readable JSON"),
        ("run.json", b"\xff\xfe not text", "is not readable JSON"),
        (
            "run.json",
            '{"task": "reacher", "split": "reacher-E", "algorithm": "hcp-e", "preset": "cpu"}',
            "lacks ['seed']",
        ),
    ],
    ids=["run-cut", "evaluation-cut", "run-not-text", "run-without-seed"],
)
def test_a_broken_run_file_is_named_in_one_line_and_no_board_is_written(broken, text, message, tmp_path, capsys):
    directory = _fake_run(tmp_path / "runs", "hcp-e-reacher-E-seed0", 0, [0.5])
    if isinstance(text, bytes):
        (directory / broken).write_bytes(text)
    else:
        (directory / broken).write_text(text)
    assert main(["leaderboard", "build", "--runs", str(tmp_path / "runs"), "--out", str(tmp_path / "boards")]) == 2
    error = capsys.readouterr().err
    assert f"{directory / broken} {message}" in error and "Traceback" not in error
    assert not (tmp_path / "boards").exists()  # not even the folder, with only its lock in it


def test_export_writes_csv_or_markdown_and_names_a_missing_board(tmp_path, capsys):
    _fake_run(tmp_path / "runs", "a", 0, [0.25, 0.75])
    assert main(["leaderboard", "build", "--runs", str(tmp_path / "runs"), "--out", str(tmp_path / "boards")]) == 0
    assert export(tmp_path / "boards", tmp_path / "all.csv") == 1
    with (tmp_path / "all.csv").open() as exported, (tmp_path / "boards" / "reacher.csv").open() as board:
        assert list(csv.DictReader(exported)) == list(csv.DictReader(board))
    markdown_path = tmp_path / "board.md"
    argv = ["leaderboard", "export", "--boards", str(tmp_path / "boards"), "--out", str(markdown_path)]
    assert main([*argv, "--format", "md", "--task", "reacher"]) == 0
    line = "| reacher-E | test:E | hcp-e | cpu | 100 episodes | 2 x 1 | 1 | last | 50.0 +- 25.0 % | 50.0 [n/a] % |"
    assert line in markdown_path.read_text()
    capsys.readouterr()
    assert main([*argv, "--task", "hopper"]) == 2
    assert "no leaderboard for task 'hopper'" in capsys.readouterr().err


def test_export_csv_still_names_the_file_and_says_it_is_deprecated(tmp_path, capsys):
    _fake_run(tmp_path / "runs", "a", 0, [0.25, 0.75])
    build(tmp_path / "runs", tmp_path / "boards")
    argv = ["leaderboard", "export", "--boards", str(tmp_path / "boards")]
    for form in ("csv", "md"):
        assert main([*argv, "--csv", str(tmp_path / f"board.{form}"), "--format", form]) == 0
        assert "--csv is deprecated: name the file with --out" in capsys.readouterr().err
    assert "50.0 +- 25.0 %" in (tmp_path / "board.md").read_text()
    assert read_rows(tmp_path / "board.csv") == read_rows(tmp_path / "boards" / "reacher.csv")
    with pytest.raises(SystemExit):
        main([*argv, "--csv", str(tmp_path / "a.csv"), "--out", str(tmp_path / "b.csv")])
    assert "not allowed with argument" in capsys.readouterr().err


def test_a_real_run_becomes_a_row(tmp_path, capsys):
    runs, boards = tmp_path / "runs", tmp_path / "boards"
    for seed in ("0", "1"):
        argv = ["run", "--algo", "zero-action", "--split", "hopper", "--steps", "1", "--seed", seed, "--out", str(runs)]
        assert main(argv) == 0
    assert main(["leaderboard", "build", "--runs", str(runs), "--out", str(boards)]) == 0
    with (boards / "hopper.csv").open() as stream:
        (row,) = list(csv.DictReader(stream))
    evaluations = [json.loads((runs / f"zero-action-hopper-seed{s}" / "evaluation.json").read_text()) for s in (0, 1)]
    assert float(row["mean"]) == pytest.approx(np.mean([e["results"][0]["mean"] for e in evaluations]), rel=1e-5)
    assert row["metric"] == "return" and row["seeds"] == "2" and row["pool"] == "test:hopper"
    recorded = json.loads((runs / "zero-action-hopper-seed0" / "run.json").read_text())
    assert row["split_sha256"] == split_sha256("hopper") == recorded["split_sha256"]
    assert row["git_commit"] == recorded["git_commit"] and row["git_commit"]


def test_the_command_names_protocol_settings_off_the_preset_and_wall_time_falls_back_to_progress(tmp_path):
    directory = _fake_run(tmp_path, "a", 0, [0.5])
    run = json.loads((directory / "run.json").read_text())
    protocol = {"every_episodes": 500, "every_steps": 98_304, "val_robots": 20, "test_trials": 10, "test_robots": 100}
    (directory / "run.json").write_text(json.dumps({**run, "protocol": protocol}))
    evaluation = json.loads((directory / "evaluation.json").read_text())
    del evaluation["training_seconds"]  # written by runs before it was recorded there
    (directory / "evaluation.json").write_text(json.dumps(evaluation))
    (directory / "progress.csv").write_text(
        "episodes,steps,wall_seconds,val_score,val_metric\n100,2000,42.5,0.1,success\n"
    )
    (row,) = leaderboard_rows(tmp_path)
    assert row["command"].endswith("--episodes 100 --val-robots 20 --seed 0") and "--eval-every" not in row["command"]
    assert row["wall_seconds"] == 42.5


def test_the_command_carries_zero_shot_pools_and_config_changes(tmp_path):
    directory = _fake_run(tmp_path, "a", 0, [0.5])
    run = json.loads((directory / "run.json").read_text())
    protocol = {"every_episodes": 500, "val_robots": 50, "zero_shot_pools": ["test:E", "test:A"]}
    (directory / "run.json").write_text(json.dumps({**run, "protocol": protocol, "overrides": ["overlap=true"]}))
    (row,) = leaderboard_rows(tmp_path)
    assert "--zero-shot test:E,test:A" in row["command"] and "--set overlap=true" in row["command"]


def test_the_command_of_a_run_from_before_a_preset_changed_trains_the_config_it_ran(tmp_path):
    """`cpu` took lr 1e-3 and the action penalty on 2026-12-17, and the POI's position left the
    input before that (a field its runs did not record): the row's command says so with
    `--set`, and those assignments give today's preset back the config the run recorded."""
    import shlex

    from hcp_bench.algorithms import get_algorithm
    from hcp_bench.algorithms.config import with_overrides
    from hcp_bench.algorithms.protocol import recorded_config

    then = {**_today_cpu("hcp-e"), "actor_lr": 1e-4, "critic_lr": 1e-4, "action_l2": 0.0}
    del then["achieved_goal_input"]  # recorded before the field existed: it was in the input
    directory = _fake_run(tmp_path, "a", 0, [0.5], config=then)
    run = json.loads((directory / "run.json").read_text())
    (directory / "run.json").write_text(json.dumps({**run, "overrides": ["overlap=false"]}))
    (row,) = leaderboard_rows(tmp_path)
    words = shlex.split(row["command"])
    assignments = [words[i + 1] for i, word in enumerate(words) if word == "--set"]
    assert assignments[0] == "overlap=false"  # the run's own --set first, then what changed since
    changed = ["achieved_goal_input=true", "action_l2=0.0", "actor_lr=0.0001", "critic_lr=0.0001"]
    assert sorted(assignments[1:]) == changed
    hcp_e = get_algorithm("hcp-e")
    assert with_overrides(hcp_e.preset("cpu"), assignments) == recorded_config(hcp_e, then, "run.json")
    _fake_run(tmp_path / "today", "a", 0, [0.5])
    (today,) = leaderboard_rows(tmp_path / "today")
    assert "--set" not in today["command"]


def test_a_seed_found_twice_under_the_runs_folder_is_refused_in_one_line(tmp_path, capsys):
    _fake_run(tmp_path / "runs", "hcp-e-seed0", 0, [0.5])
    _fake_run(tmp_path / "runs" / "stale", "hcp-e-seed0", 0, [0.9])  # an old copy kept beside its rerun
    argv = ["leaderboard", "build", "--runs", str(tmp_path / "runs"), "--out", str(tmp_path / "boards")]
    assert main(argv) == 2
    error = capsys.readouterr().err
    assert "are both seed 0 of the row hcp-e on reacher-E test:E" in error and "Traceback" not in error
    assert not list(tmp_path.glob("boards/*.csv"))
    plot = ["plot", "zero-shot", "--split", "reacher-E", "--runs", str(tmp_path / "runs")]
    assert main([*plot, "--out", str(tmp_path / "zero-shot.png")]) == 2  # a plot would draw it twice too
    assert "are both seed 0 of hcp-e on reacher-E" in capsys.readouterr().err


def test_runs_of_another_bank_split_or_plugin_version_are_other_rows(tmp_path):
    for name, change in (("a", {}), ("b", {"bank_sha256": "c" * 64}), ("c", {"distribution_version": "0.2.0"})):
        directory = _fake_run(tmp_path, name, 0, [0.5])
        run = json.loads((directory / "run.json").read_text())
        (directory / "run.json").write_text(json.dumps({**run, **change}))
    assert len(leaderboard_rows(tmp_path)) == 3


def test_a_rebuild_from_fewer_seeds_keeps_the_boards_row_and_says_so(tmp_path):
    out, said = tmp_path / "boards", []
    for seed in (0, 1):
        _fake_run(tmp_path / "all", f"hcp-e-seed{seed}", seed, [0.2 + 0.5 * seed])
    _fake_run(tmp_path / "new", "hcp-e-seed1", 1, [0.9])
    build(tmp_path / "all", out)
    before = (out / "reacher.csv").read_text()
    build(tmp_path / "all", out)
    assert (out / "reacher.csv").read_text() == before  # nothing new: the same bytes
    build(tmp_path / "new", out, report=said.append)
    assert (out / "reacher.csv").read_text() == before
    assert "kept the row of seeds 0 1 of hcp-e on reacher-E test:E" in said[0]
    _fake_run(tmp_path / "all", "hcp-e-seed2", 2, [0.4])
    build(tmp_path / "all", out)  # every seed of the board's row, and one more: it replaces it
    (row,) = collected_rows(out, "reacher")
    assert row["seed_list"] == "0 1 2"


def test_a_run_that_tests_its_best_validations_policy_is_another_row_and_its_command_says_so(tmp_path):
    _fake_run(tmp_path, "last", 0, [0.5])
    directory = _fake_run(tmp_path, "best", 0, [0.7])
    run = json.loads((directory / "run.json").read_text())
    (directory / "run.json").write_text(json.dumps({**run, "protocol": {"val_robots": 50, "test_policy": "best-val"}}))
    last, best = sorted(leaderboard_rows(tmp_path), key=lambda row: row["test_policy"] == "best-val")
    assert (last["test_policy"], best["test_policy"]) == ("last", "best-val")
    assert "--test-policy" not in last["command"] and "--test-policy best-val --seed 0" in best["command"]


def test_a_board_from_before_the_test_policy_column_reads_as_last_and_its_rows_are_rebuilt_in_place(tmp_path):
    _fake_run(tmp_path / "runs", "hcp-e-seed0", 0, [0.5])
    (path,) = build(tmp_path / "runs", tmp_path / "boards").values()
    with path.open(newline="") as stream:
        rows = list(csv.DictReader(stream))
    with path.open("w", newline="") as stream:  # the board as written before the column
        writer = csv.DictWriter(stream, fieldnames=[column for column in COLUMNS if column != "test_policy"])
        writer.writeheader()
        writer.writerows([{k: v for k, v in row.items() if k != "test_policy"} for row in rows])
    (row,) = collected_rows(tmp_path / "boards", "reacher")
    assert row["test_policy"] == "last"
    build(tmp_path / "runs", tmp_path / "boards")  # the same run: it replaces the old row, not beside it
    (row,) = collected_rows(tmp_path / "boards", "reacher")
    assert row["test_policy"] == "last"


def test_rows_sort_by_budget_as_numbers_and_boards_are_readable_by_others(tmp_path):
    for episodes in (10_000, 500):
        directory = _fake_run(tmp_path / "runs", f"hcp-e-{episodes}", 0, [0.5])
        run = json.loads((directory / "run.json").read_text())
        (directory / "run.json").write_text(json.dumps({**run, "budget": {"episodes": episodes, "steps": None}}))
    (path,) = build(tmp_path / "runs", tmp_path / "boards").values()
    with path.open() as stream:
        assert [row["budget_episodes"] for row in csv.DictReader(stream)] == ["500", "10000"]
    assert path.stat().st_mode & 0o044 == 0o044 & ~_umask()


def _umask() -> int:
    import os

    mask = os.umask(0)
    os.umask(mask)
    return mask


def test_the_command_quotes_a_config_change_for_the_shell(tmp_path):
    import shlex

    directory = _fake_run(tmp_path, "a", 0, [0.5])
    run = json.loads((directory / "run.json").read_text())
    (directory / "run.json").write_text(json.dumps({**run, "overrides": ["hidden=[256, 256]"]}))
    (row,) = leaderboard_rows(tmp_path)
    assert "--set 'hidden=[256, 256]'" in row["command"]
    assert "hidden=[256, 256]" in shlex.split(row["command"])


def test_export_refuses_a_missing_folder_a_broken_board_or_a_folder_for_its_file(tmp_path, capsys):
    kept = tmp_path / "kept.csv"
    kept.write_text("what was there\n")
    argv = ["leaderboard", "export", "--csv", str(kept)]
    assert main([*argv, "--boards", str(tmp_path / "nowhere")]) == 2
    assert "no leaderboards folder at" in capsys.readouterr().err
    (tmp_path / "empty").mkdir()
    assert main([*argv, "--boards", str(tmp_path / "empty")]) == 2
    assert "no leaderboards (TASK.csv) in" in capsys.readouterr().err
    (tmp_path / "broken").mkdir()
    (tmp_path / "broken" / "reacher.csv").write_bytes(b"\xff\xfe not text")
    assert main([*argv, "--boards", str(tmp_path / "broken")]) == 2
    assert "reacher.csv is not a leaderboard CSV" in capsys.readouterr().err
    (tmp_path / "broken" / "reacher.csv").write_text("a,b\n1,2\n")
    assert main([*argv, "--boards", str(tmp_path / "broken")]) == 2
    assert "it lacks the columns" in capsys.readouterr().err
    assert kept.read_text() == "what was there\n"
    _fake_run(tmp_path / "runs", "a", 0, [0.5])
    build(tmp_path / "runs", tmp_path / "boards")
    assert main(["leaderboard", "export", "--csv", str(tmp_path), "--boards", str(tmp_path / "boards")]) == 2
    assert "name a file to write, not a folder" in capsys.readouterr().err
    missing = tmp_path / "no-such-folder" / "all.csv"
    assert main(["leaderboard", "export", "--csv", str(missing), "--boards", str(tmp_path / "boards")]) == 2
    assert f"no directory {missing.parent}" in capsys.readouterr().err and not missing.parent.exists()


def test_a_run_resumed_at_other_commits_names_them_all(tmp_path):
    directory = _fake_run(tmp_path, "a", 0, [0.5])
    run = json.loads((directory / "run.json").read_text())
    resumes = [{"episodes": 50, "git_commit": "def456", "command": "hcp-bench run --resume a", "at": "x"}]
    (directory / "run.json").write_text(json.dumps({**run, "resumes": resumes}))
    (row,) = leaderboard_rows(tmp_path)
    assert row["git_commit"] == "abc123 def456"


def test_a_hopper_board_without_the_do_nothing_floor_says_so(tmp_path):
    from hcp_bench.leaderboard.build import build

    def hopper_run(name, algorithm, scores=(900.0, 1100.0)):
        directory = _fake_run(tmp_path / "runs", name, 0, list(scores), algorithm=algorithm, pool="test:hopper")
        info = json.loads((directory / "run.json").read_text())
        (directory / "run.json").write_text(json.dumps({**info, "split": "hopper", "task": "hopper"}))
        evaluation = json.loads((directory / "evaluation.json").read_text())
        evaluation["results"][0]["metric"] = "return"
        (directory / "evaluation.json").write_text(json.dumps(evaluation))

    hopper_run("ppo", "ppo")
    said = []
    build(tmp_path / "runs", tmp_path / "boards", report=said.append)
    (line,) = said
    assert "no zero-action row on hopper test:hopper" in line and "--algos zero-action --splits hopper" in line
    said.clear()
    build(tmp_path / "runs", tmp_path / "boards", report=said.append, check_floor=False)  # a sweep, between runs
    assert said == []
    hopper_run("smoke-floor", "zero-action", scores=[1000.0])  # one trial, not the ppo row's two: no floor for it
    build(tmp_path / "runs", tmp_path / "boards", report=said.append)
    (line,) = said
    assert "no zero-action row on hopper test:hopper" in line
    hopper_run("floor", "zero-action")
    said.clear()
    build(tmp_path / "runs", tmp_path / "boards", report=said.append)
    assert said == []


def test_an_export_in_the_boards_folder_is_not_read_back_as_a_board(tmp_path, capsys):
    """Before, every `*.csv` there was a board, so each export added its own rows again."""
    _fake_run(tmp_path / "runs", "a", 0, [0.5])
    boards = tmp_path / "boards"
    build(tmp_path / "runs", boards)
    for _ in range(3):
        assert export(boards, boards / "all.csv") == 1
    assert len(collected_rows(boards)) == 1
    assert main(["leaderboard", "export", "--boards", str(boards), "--csv", str(boards / "reacher.csv")]) == 2
    assert "is a leaderboard: name another file" in capsys.readouterr().err


def test_markdown_keeps_one_row_per_line_whatever_the_command_holds(tmp_path):
    """A `--set` value with a `|`, a line break or backticks: one table row of nine cells."""
    from hcp_bench.leaderboard.export import markdown

    _fake_run(tmp_path / "runs", "a", 0, [0.5])
    (row,) = leaderboard_rows(tmp_path / "runs")
    row = {key: str(value) for key, value in row.items()}
    command = "hcp-bench run --set 'note=a|b' --set 'tag=x\ny' --set 'name=`q`'"
    header, rule, line = markdown([{**row, "command": command}]).splitlines()[:3]
    cells = [cell for cell in re.split(r"(?<!\\)\|", line)[1:-1]]
    assert len(cells) == len(header.split("|")) - 2 == 13
    assert cells[-1].strip() == "``hcp-bench run --set 'note=a\\|b' --set 'tag=x\\ny' --set 'name=`q`'``"


@pytest.mark.parametrize(
    "change, message",
    [
        (lambda e: e["results"][0].update(trials=[]), "test:E has no trials"),
        (lambda e: e["results"][0]["trials"][0].pop("score"), "a trial of test:E lacks"),
        (lambda e: e["results"][0].pop("pool"), "a result lacks"),
        (lambda e: e.update(results={}), "its results are not a list"),
    ],
    ids=["no-trials", "trial-without-score", "result-without-pool", "results-not-a-list"],
)
def test_an_evaluation_without_its_trials_is_named_in_one_line(change, message, tmp_path, capsys):
    directory = _fake_run(tmp_path / "runs", "a", 0, [0.5])
    evaluation = json.loads((directory / "evaluation.json").read_text())
    change(evaluation)
    (directory / "evaluation.json").write_text(json.dumps(evaluation))
    assert main(["leaderboard", "build", "--runs", str(tmp_path / "runs"), "--out", str(tmp_path / "boards")]) == 2
    error = capsys.readouterr().err
    assert f"{directory / 'evaluation.json'} is not an evaluation hcp-bench wrote: " in error and message in error
    assert "Traceback" not in error


def test_a_board_without_a_column_or_with_a_score_that_is_no_number_is_named_in_one_line(tmp_path, capsys):
    _fake_run(tmp_path / "runs", "a", 0, [0.5])
    board = build(tmp_path / "runs", tmp_path / "boards")["reacher"]
    text = board.read_text()
    argv = ["leaderboard", "export", "--boards", str(tmp_path / "boards"), "--csv", str(tmp_path / "out.md")]
    with board.open(newline="") as stream:
        rows = list(csv.DictReader(stream))
    with board.open("w", newline="") as stream:  # a board without `seeds`
        writer = csv.DictWriter(stream, [c for c in COLUMNS if c != "seeds"], extrasaction="ignore")
        writer.writeheader()
        writer.writerows(rows)
    assert main([*argv, "--format", "md"]) == 2
    assert "lacks the columns ['seeds']" in capsys.readouterr().err
    board.write_text(text.replace(f",{rows[0]['mean']},", ",,", 1))
    assert main([*argv, "--format", "md"]) == 2
    error = capsys.readouterr().err
    assert f"{board} line 2: mean '' is not a number" in error and "Traceback" not in error


def test_a_board_from_before_a_column_was_added_is_still_merged_and_exported(tmp_path):
    """Boards written before `trained_episodes` and `trained_steps` existed lack them: a rebuild
    fills them in rather than refusing the board it would fix."""
    _fake_run(tmp_path / "runs", "a", 0, [0.5])
    board = build(tmp_path / "runs", tmp_path / "boards")["reacher"]
    with board.open(newline="") as stream:
        rows = list(csv.DictReader(stream))
    older = [c for c in COLUMNS if c not in ("trained_episodes", "trained_steps")]
    with board.open("w", newline="") as stream:
        writer = csv.DictWriter(stream, older, extrasaction="ignore")
        writer.writeheader()
        writer.writerows(rows)
    assert export(tmp_path / "boards", tmp_path / "all.csv") == 1
    build(tmp_path / "runs", tmp_path / "boards")
    (row,) = collected_rows(tmp_path / "boards")
    assert row["trained_episodes"] == "100"


def test_an_export_is_not_written_where_build_would_take_it_for_a_board(tmp_path, capsys):
    _fake_run(tmp_path / "runs", "a", 0, [0.5])
    build(tmp_path / "runs", tmp_path / "boards")
    argv = ["leaderboard", "export", "--boards", str(tmp_path / "boards"), "--task", "reacher"]
    assert main([*argv, "--csv", str(tmp_path / "boards" / "hopper.csv")]) == 2  # no hopper board yet
    assert "is a leaderboard: name another file" in capsys.readouterr().err
    assert not (tmp_path / "boards" / "hopper.csv").exists()


def test_a_run_without_a_budget_has_a_key_of_blank_budgets():
    """A plot reads run.json files of runs still training, or of plug-ins: `budget: null` is
    no budget, not an AttributeError."""
    from hcp_bench.leaderboard.build import run_key_fields

    run = {"task": "hopper", "split": "hopper", "algorithm": "ppo", "preset": "cpu", "budget": None}
    fields = run_key_fields(run)
    assert fields["budget_episodes"] is None and fields["budget_steps"] is None
