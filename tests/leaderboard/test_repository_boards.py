"""The repository's own boards (`leaderboards/` of the checkout) take no smoke test and no run
with uncommitted changes unless asked, and say which runs they left out; any other board folder
takes them, and its Markdown export marks them."""

import importlib
import json
from pathlib import Path

import pytest

from hcp_bench.cli import main
from hcp_bench.leaderboard import build
from hcp_bench.leaderboard.build import is_repository_boards, read_rows
from tests.leaderboard.test_build import _fake_run

CHECKOUT = Path(__file__).resolve().parents[2]
BUILD = importlib.import_module("hcp_bench.leaderboard.build")  # the module, which the package's `build` hides


def _run(root, name, seed=0, trials=10, robots=100, commit="abc123", score=0.5):
    """A finished run of hcp-e on reacher-E test:E, tested `trials` x `robots`, made at `commit`."""
    directory = _fake_run(root, name, seed, [score] * trials)
    evaluation = json.loads((directory / "evaluation.json").read_text())
    for trial in evaluation["results"][0]["trials"]:
        trial["robots"] = [f"E-test-{k:04d}" for k in range(robots)]
    (directory / "evaluation.json").write_text(json.dumps(evaluation))
    info = json.loads((directory / "run.json").read_text())
    (directory / "run.json").write_text(json.dumps({**info, "git_commit": commit}))
    return directory


@pytest.fixture
def repository(tmp_path, monkeypatch):
    """A stand-in for the checkout's leaderboards/ (the real one is never written by a test)."""
    boards = tmp_path / "checkout" / "leaderboards"
    monkeypatch.setattr(BUILD, "REPOSITORY_BOARDS", boards)
    return boards


def test_the_checkouts_leaderboards_folder_is_recognised_by_any_path_to_it(tmp_path, monkeypatch):
    monkeypatch.chdir(CHECKOUT)
    assert is_repository_boards(Path("leaderboards")) and is_repository_boards(Path("runs/../leaderboards"))
    assert not is_repository_boards(tmp_path / "leaderboards") and not is_repository_boards(Path("runs"))
    (tmp_path / "link").symlink_to(CHECKOUT / "leaderboards")
    assert is_repository_boards(tmp_path / "link")


def test_a_smoke_test_and_a_dirty_run_stay_out_of_the_repositorys_boards_and_each_run_says_why(tmp_path, repository):
    runs, said = tmp_path / "runs", []
    small = _run(runs, "small", seed=0, trials=1, robots=2)
    dirty = _run(runs, "dirty", seed=1, commit="abc123+dirty")
    both = _run(runs, "both", seed=2, trials=2, robots=100, commit="abc123+dirty")
    _run(runs, "full", seed=3)
    build(runs, repository, report=said.append)
    (row,) = read_rows(repository / "reacher.csv")
    assert row["seed_list"] == "3"  # the full, clean run only
    where = f"left out of {repository} (the repository's boards): its pool test:E,"
    assert said == [  # one line per run, in name order
        f"{both}: {where} a test of 2 x 100 (trials x robots), smaller than the paper's 10 x 100 (--allow-small "
        "adds it) and made with uncommitted changes (abc123+dirty; --allow-dirty adds it)",
        f"{dirty}: {where} made with uncommitted changes (abc123+dirty; --allow-dirty adds it)",
        f"{small}: {where} a test of 1 x 2 (trials x robots), smaller than the paper's 10 x 100 "
        "(--allow-small adds it)",
    ]


def test_a_resume_at_a_dirty_commit_makes_the_run_dirty(tmp_path, repository):
    directory = _run(tmp_path / "runs", "resumed")
    info = json.loads((directory / "run.json").read_text())
    info["resumes"] = [{"episodes": 50, "git_commit": "def456+dirty", "command": "hcp-bench run --resume x", "at": "x"}]
    (directory / "run.json").write_text(json.dumps(info))
    said = []
    assert build(tmp_path / "runs", repository, report=said.append) == {}
    assert "made with uncommitted changes (def456+dirty;" in said[0]


def test_the_flags_let_them_in_through_the_command_line(tmp_path, repository, capsys):
    runs = tmp_path / "runs"
    _run(runs, "small", seed=0, trials=1, robots=2)
    _run(runs, "dirty", seed=1, commit="abc123+dirty")
    argv = ["leaderboard", "build", "--runs", str(runs), "--out", str(repository)]
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert out.count("left out of") == 2 and f"nothing written to {repository}: no finished run under" in out
    assert not (repository / "reacher.csv").exists()
    assert main([*argv, "--allow-dirty"]) == 0
    assert "--allow-small adds it" in capsys.readouterr().out
    assert [row["seed_list"] for row in read_rows(repository / "reacher.csv")] == ["1"]
    assert main([*argv, "--allow-small", "--allow-dirty"]) == 0
    assert "left out" not in capsys.readouterr().out
    assert [row["seed_list"] for row in read_rows(repository / "reacher.csv")] == ["0", "1"]  # 1 x 2, then 10 x 100


def test_another_board_folder_takes_them_and_its_markdown_marks_them(tmp_path, repository, capsys):
    runs, boards, said = tmp_path / "runs", tmp_path / "boards", []
    _run(runs, "small", seed=0, trials=1, robots=2, score=0.974)
    _run(runs, "dirty", seed=1, commit="abc123+dirty")
    _run(runs, "full", seed=2, trials=10, robots=100, commit="def456")
    json_path = runs / "full" / "run.json"
    json_path.write_text(json_path.read_text().replace('"preset": "cpu"', '"preset": "paper"'))  # a row of its own
    build(runs, boards, report=said.append)
    assert said == [] and len(read_rows(boards / "reacher.csv")) == 3
    argv = ["leaderboard", "export", "--boards", str(boards), "--out", str(tmp_path / "board.md"), "--format", "md"]
    assert main(argv) == 0
    lines = (tmp_path / "board.md").read_text().splitlines()
    small = next(line for line in lines if "| 1 x 2 |" in line)
    assert "| 97.4 [n/a] % |" in small and "| small test |" in small  # one seed: no interval
    dirty = next(line for line in lines if "| cpu |" in line and "| 10 x 100 |" in line)
    assert "| uncommitted changes |" in dirty
    full = next(line for line in lines if "| paper |" in line)
    assert "| n/a |  | `" in full  # no reference rows: no normalised score; no caveat
    legend = "Caveats: *small test*: fewer trials or robots than the paper's 10 x 100; *uncommitted changes*: "
    assert any(line.startswith(legend) for line in lines)
    header = lines[0]
    assert "| trials x robots | seeds | tested policy |" in header and "| caveats |" in header
