"""The boards committed in `leaderboards/`: built by `leaderboard build` from real runs, each row
with the command and clean commit that reproduce it, on the frozen splits as they are now."""

import csv
import re
from pathlib import Path

import pytest

from hcp_bench.leaderboard.build import COLUMNS
from hcp_bench.robots.splits import list_splits, load_split, split_sha256

BOARDS = sorted((Path(__file__).parents[2] / "leaderboards").glob("*.csv"))


def _rows(path):
    with path.open(newline="") as stream:
        reader = csv.DictReader(stream)
        return reader.fieldnames, list(reader)


def test_there_are_boards():
    assert {path.stem for path in BOARDS} >= {"reacher", "hopper"}


@pytest.mark.parametrize("path", BOARDS, ids=lambda path: path.name)
def test_every_committed_row_is_a_full_protocol_run_of_a_clean_commit_on_todays_splits(path):
    fields, rows = _rows(path)
    assert tuple(fields) == COLUMNS and rows
    for row in rows:
        assert row["task"] == path.stem and row["pool"] in load_split(row["split"]).test
        assert row["split_sha256"] == split_sha256(row["split"])  # the frozen split it was tested on
        assert row["bank_sha256"] == load_split(row["split"]).bank_sha256
        commits = row["git_commit"].split()  # a resumed run names each commit it ran at
        assert commits and all(re.fullmatch(r"[0-9a-f]{40}", c) for c in commits), row["git_commit"]  # none +dirty
        assert row["command"].startswith("hcp-bench run --algo ") and f"--split {row['split']}" in row["command"]
        assert (int(row["trials"]), int(row["robots"])) == (10, 100)  # the paper's protocol
        assert int(row["seeds"]) == len(row["seed_list"].split()) >= 1
        if row["metric"] == "success":
            assert 0.0 <= float(row["mean"]) <= 1.0


def test_the_hopper_board_shows_the_do_nothing_floor():
    (_, rows) = _rows(next(path for path in BOARDS if path.stem == "hopper"))
    floors = [row for row in rows if row["algorithm"] == "zero-action" and row["pool"] == "test:hopper"]
    assert floors and float(floors[0]["mean"]) > 100  # joint friction holds many hoppers up


def test_every_test_pool_of_every_split_and_task_has_its_reference_rows():
    """Issue 12's first real rows: the rows that need no training, on every pool a split tests."""
    present = {(row["task"], row["split"], row["pool"], row["algorithm"]) for path in BOARDS for row in _rows(path)[1]}
    wanted = {
        (task, name, pool, algorithm)
        for name in list_splits()
        for task in load_split(name).tasks
        for pool in load_split(name).test
        for algorithm in ("zero-action", "random") + (() if task == "hopper" else ("oracle",))  # it controls arms
    }
    assert len(wanted) > 250 and sorted(wanted - present) == []
