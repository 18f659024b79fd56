"""The benchmark's version: every row carries it, the committed rows by a migration, and a
change to what defines the benchmark fails here until the version is bumped (and the change
written in CHANGELOG.md).

`DEFINITIONS` pins, per version, the SHA-256 of `definition()`: the definition table (every
number of the tasks, dynamics ranges and protocol), the registered envs and their time limits,
every split's and the bank's hash, the presets' configs of hcp-bench's own algorithms and their
budgets, and the run protocols. Changing any of them fails
`test_a_change_to_the_definition_bumps_the_version`: bump `BENCHMARK_VERSION`
(hcp_bench/definition.py), say what changed in CHANGELOG.md, and add the new version's hash
below.
"""

import csv
import dataclasses
import hashlib
import json
import re
from pathlib import Path

from hcp_bench.definition import BENCHMARK_VERSION
from hcp_bench.leaderboard import leaderboard_rows
from hcp_bench.leaderboard.build import COLUMNS, read_rows, write_rows
from hcp_bench.leaderboard.migrations import add_benchmark_version
from tests.leaderboard.test_build import _fake_run

ROOT = Path(__file__).parents[2]
DEFINITIONS = {
    "1.0": "9fabbe471b29819d446883dd197764706f0d15ffca340670d49a8fb234ff4e75",
}
"""Version -> the SHA-256 of `definition()` under it."""


def _plain(value):
    return dataclasses.asdict(value) if dataclasses.is_dataclass(value) else value


def definition() -> dict:
    """What a version of the benchmark fixes, as plain data."""
    import gymnasium

    from hcp_bench.algorithms.registry import registrations
    from hcp_bench.definition import definition_table
    from hcp_bench.robots.bank import BANK_PATH, load_bank
    from hcp_bench.robots.splits import list_splits, load_split, split_sha256
    from hcp_bench.runner.plan import PRESET_BUDGETS, PROTOCOLS

    ours = [name for name, registration in registrations().items() if registration.distribution == "hcp-bench"]
    presets = {}
    for name in ours:
        algorithm = registrations()[name].load()
        presets[name] = {preset: _plain(config) for preset, config in sorted(algorithm.presets.items())}
    envs = {
        env_id: [spec.entry_point, spec.max_episode_steps, spec.kwargs]
        for env_id, spec in sorted(gymnasium.registry.items())
        if env_id.startswith("hcp_bench/")
    }
    return {
        "table": definition_table(),
        "envs": envs,
        "splits": {name: [split_sha256(name), load_split(name).bank_sha256] for name in list_splits()},
        "bank": load_bank(BANK_PATH).sha256,
        "presets": presets,
        "budgets": {name: _plain(budget) for name, budget in sorted(PRESET_BUDGETS.items())},
        "protocols": {name: _plain(protocol) for name, protocol in sorted(PROTOCOLS.items())},
    }


def definition_sha256() -> str:
    return hashlib.sha256(json.dumps(definition(), sort_keys=True, default=repr).encode()).hexdigest()


def test_a_change_to_the_definition_bumps_the_version():
    import hcp_bench  # noqa: F401 - registers the envs

    now = definition_sha256()
    assert BENCHMARK_VERSION in DEFINITIONS, f"pin version {BENCHMARK_VERSION}'s definition here: {now}"
    assert now == DEFINITIONS[BENCHMARK_VERSION], (
        f"the benchmark's definition changed (now {now}) under version {BENCHMARK_VERSION}: bump BENCHMARK_VERSION "
        "in hcp_bench/definition.py, say what changed in CHANGELOG.md, and pin the new hash in DEFINITIONS"
    )
    assert list(DEFINITIONS)[-1] == BENCHMARK_VERSION  # the latest version is today's


def test_the_changelog_says_what_each_version_is():
    headings = re.findall(r"^## (\S+)", (ROOT / "CHANGELOG.md").read_text(), re.M)
    assert headings and headings[0] == BENCHMARK_VERSION  # the newest first
    assert sorted(headings) == sorted(DEFINITIONS)


def test_every_row_carries_the_version_its_runs_record_else_todays(tmp_path):
    _fake_run(tmp_path, "a", 0, [0.5])
    directory = _fake_run(tmp_path, "b", 1, [0.5])
    info = json.loads((directory / "run.json").read_text())
    (directory / "run.json").write_text(json.dumps({**info, "benchmark_version": "2.0"}))
    rows = leaderboard_rows(tmp_path)
    versions = sorted((row["benchmark_version"], row["seed_list"]) for row in rows)
    assert versions == [(BENCHMARK_VERSION, "0"), ("2.0", "1")]  # another version: another row


def test_every_committed_row_is_of_version_1_0():
    rows = [row for path in sorted((ROOT / "leaderboards").glob("*.csv")) for row in read_rows(path)]
    assert rows and {row["benchmark_version"] for row in rows} == {"1.0"}


def test_the_migration_adds_the_new_columns_and_changes_no_other_cell(tmp_path):
    """As it rewrote the committed boards: each line is the line it was, with two cells more."""
    boards = tmp_path / "boards"
    _fake_run(tmp_path / "runs", "a", 0, [0.5], algorithm="hcp-e")
    _fake_run(tmp_path / "runs", "b", 0, [0.9], algorithm="oracle")
    _fake_run(tmp_path / "runs", "c", 0, [0.1], algorithm="random")
    rows = [{k: str(v) if v is not None else "" for k, v in row.items()} for row in leaderboard_rows(tmp_path / "runs")]
    before = [column for column in COLUMNS if column not in ("benchmark_version", "normalised")]
    boards.mkdir()
    with (boards / "reacher.csv").open("w", newline="") as stream:  # a board as written before the columns
        writer = csv.DictWriter(stream, fieldnames=before, extrasaction="ignore")
        writer.writeheader()
        writer.writerows(rows)
    old = (boards / "reacher.csv").read_text().splitlines()
    assert add_benchmark_version(boards) == {"reacher.csv": 3}
    new = (boards / "reacher.csv").read_text().splitlines()
    assert new[0] == old[0] + ",benchmark_version,normalised"
    scores = {line.split(",")[3]: line[len(old_line) :] for line, old_line in zip(new[1:], old[1:], strict=True)}
    assert scores == {"hcp-e": ",1.0,50.0", "oracle": ",1.0,100.0", "random": ",1.0,0.0"}
    assert all(line.startswith(old_line) for line, old_line in zip(new, old, strict=True))
    again = (boards / "reacher.csv").read_bytes()
    assert add_benchmark_version(boards) == {} and (boards / "reacher.csv").read_bytes() == again
    write_rows(boards / "reacher.csv", read_rows(boards / "reacher.csv"))  # as build writes it: the same bytes
    assert (boards / "reacher.csv").read_bytes() == again
