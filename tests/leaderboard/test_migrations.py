"""Renames reach the boards and run directories by a migration that changes names only."""

import csv
import json
from pathlib import Path

from hcp_bench.algorithms import get_algorithm
from hcp_bench.algorithms.renames import RENAMES, former_names, migrated_run_info
from hcp_bench.leaderboard.build import COLUMNS, read_rows, write_rows
from hcp_bench.leaderboard.migrations import APPLIED, migrate_boards, migrate_row, migrate_run_directory

BOARDS = Path(__file__).parents[2] / "leaderboards"


def _row(algorithm, date="2026-12-18T07:23:34+00:00", config="5755057098d1", mean="0.783"):
    row = {column: f"{column}-cell" for column in COLUMNS}
    row.update(std="0.02", iqm="0.78", iqm_low="0.78", iqm_high="0.78", seeds="1", seed_list="0")
    return {
        **row,
        "algorithm": algorithm,
        "date": date,
        "config_sha256": config,
        "mean": mean,
        "command": f"hcp-bench run --algo {algorithm} --split reacher-E --preset cpu --seed 0",
        "task": "reacher",
    }


def test_the_q0_form_becomes_the_static_control_and_the_authors_vector_takes_the_name():
    for old, new in (("hcp-e", "hcp-e-static"), ("hcp-e-world", "hcp-e")):
        row = _row(old)
        migrated, reason = migrate_row(row)
        assert reason is None and migrated["algorithm"] == new
        assert migrated["command"] == f"hcp-bench run --algo {new} --split reacher-E --preset cpu --seed 0"
        assert {k: v for k, v in migrated.items() if k not in ("algorithm", "command")} == {
            k: v for k, v in row.items() if k not in ("algorithm", "command")
        }
        get_algorithm(new)  # a name of today


def test_rows_made_after_the_rename_and_other_algorithms_are_left_as_they_are():
    for row in (_row("hcp-e", date="2026-12-24T10:00:00+00:00"), _row("ddpg-her"), _row("hcp-e-dyn")):
        assert migrate_row(row) == (row, None)


def test_the_rows_with_the_tool_position_by_accident_leave_with_their_reason():
    migrated, reason = migrate_row(_row("hcp-e", config="02691f30d905"))
    assert "achieved goal" in reason and migrated["algorithm"] == "hcp-e"  # archived as it was named


def test_a_run_directory_is_renamed_by_the_input_its_run_json_records(tmp_path):
    for old, hardware, new in (("hcp-e", "kinematic", "hcp-e-static"), ("hcp-e-world", "kinematic_world", "hcp-e")):
        info = {"algorithm": old, "hardware": hardware, "command": f"hcp-bench run --algo {old} --split s"}
        assert migrated_run_info(info) == {**info, "algorithm": new, "command": f"hcp-bench run --algo {new} --split s"}
    today = {"algorithm": "hcp-e", "hardware": "kinematic_world", "command": "hcp-bench run --algo hcp-e"}
    assert migrated_run_info(today) is today  # the new hcp-e: nothing to do, however often it is applied
    (tmp_path / "run.json").write_text(json.dumps({**today, "algorithm": "hcp-e-world"}))
    assert migrate_run_directory(tmp_path) and not migrate_run_directory(tmp_path)
    assert json.loads((tmp_path / "run.json").read_text())["algorithm"] == "hcp-e"


def test_a_checkpoint_written_under_a_former_name_is_its_algorithms_own(tmp_path):
    import pytest

    from hcp_bench.algorithms.checkpoint import read_checkpoint, write_checkpoint

    assert former_names("hcp-e") == ("hcp-e-world",) and former_names("hcp-e-static") == ("hcp-e",)
    assert former_names("ddpg-her") == ()
    path = write_checkpoint(tmp_path / "old.pt", "hcp-e-world", {}, 0, {})
    assert read_checkpoint(path, "hcp-e")["algorithm"] == "hcp-e-world"
    with pytest.raises(ValueError, match="is a checkpoint of 'hcp-e-world', not of 'hcp-e-static'"):
        read_checkpoint(path, "hcp-e-static")


def test_a_board_folder_is_migrated_once_and_keeps_what_left_in_its_archive(tmp_path):
    rows = [_row("hcp-e"), _row("hcp-e-world"), _row("hcp-e", config="02691f30d905"), _row("oracle")]
    write_rows(tmp_path / "reacher.csv", rows)
    assert migrate_boards(tmp_path) == {"reacher.csv": (2, 1)}
    assert sorted(row["algorithm"] for row in read_rows(tmp_path / "reacher.csv")) == [
        "hcp-e",
        "hcp-e-static",
        "oracle",
    ]
    with (tmp_path / "archive" / "reacher.csv").open(newline="") as stream:
        (archived,) = list(csv.DictReader(stream))
    assert archived["config_sha256"] == "02691f30d905" and archived["reason"]
    before = (tmp_path / "reacher.csv").read_bytes()
    assert migrate_boards(tmp_path) == {} and (tmp_path / "reacher.csv").read_bytes() == before  # once only


def test_the_committed_boards_are_migrated_and_show_one_hcp_e_input():
    applied = json.loads((BOARDS / APPLIED).read_text())["applied"]
    assert applied == [rename.name for rename in RENAMES]
    rows = [row for path in sorted(BOARDS.glob("*.csv")) for row in read_rows(path)]
    for row in rows:
        get_algorithm(row["algorithm"])  # every name is registered today
        assert f"--algo {row['algorithm']} " in row["command"]
    hcp_e = {row["config_sha256"] for row in rows if row["algorithm"] == "hcp-e"}
    assert len(hcp_e) == 1, hcp_e  # one input under the name (the tool-position rows are archived)
    archived = read_rows(BOARDS / "archive" / "reacher.csv")
    assert archived and all(row["config_sha256"].startswith("02691f30") for row in archived)


def test_a_run_made_with_another_input_than_its_algorithm_takes_today_is_refused(tmp_path):
    """hcp-e-dyn's vector became the per-step one on 2026-12-24, under the same name: a run of
    the old one cannot be tested or go on as today's."""
    import pytest

    from hcp_bench.runner.rundir import check_same_input

    check_same_input({"hardware": "kinematic_world+dynamics"}, get_algorithm("hcp-e-dyn"), tmp_path)
    with pytest.raises(ValueError, match="trained on the hardware vector 'kinematic\\+dynamics'; hcp-e-dyn takes"):
        check_same_input({"hardware": "kinematic+dynamics"}, get_algorithm("hcp-e-dyn"), tmp_path)
