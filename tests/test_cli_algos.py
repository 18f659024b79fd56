"""`hcp-bench algos list` and `hcp-bench algos show NAME` (issue 34): what each algorithm
conditions on, the tasks it supports, and its config's fields, as `--set FIELD=VALUE` takes them."""

import dataclasses
from dataclasses import dataclass

import numpy as np
import pytest

from hcp_bench.algorithms import Algorithm, algorithm_table, get_algorithm, register, unregister
from hcp_bench.algorithms.config import with_overrides
from hcp_bench.cli import main
from hcp_bench.envs.tasks import TASKS


def _table(lines: list[str]) -> list[dict[str, str]]:
    """The rows of a table whose first line is its header of upper-case column names."""
    header = lines[0]  # columns are two spaces apart or more; a name may hold one ("CONDITIONS ON")
    starts = [i for i, c in enumerate(header) if c != " " and (i == 0 or header[i - 2 : i] == "  ")]
    ends = [*starts[1:], None]
    names = [header[start:end].strip() for start, end in zip(starts, ends)]
    return [{name: line[start:end].strip() for name, start, end in zip(names, starts, ends)} for line in lines[1:]]


def test_algos_list_has_a_header_and_the_tasks_each_algorithm_supports(capsys):
    assert main(["algos", "list"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].split() == ["NAME", "DISTRIBUTION", "VERSION", "TASKS", "CONDITIONS", "ON"]
    rows = {row["NAME"]: row for row in _table(lines)}
    for expected in algorithm_table():
        row = rows[expected["name"]]
        assert (row["DISTRIBUTION"], row["VERSION"]) == (expected["distribution"], expected["version"])
        assert row["CONDITIONS ON"] == expected["conditions_on"]
        families = get_algorithm(expected["name"]).families
        assert row["TASKS"].split(",") == [name for name, task in TASKS.items() if task.family in families]
    assert rows["oracle"]["TASKS"] == "reacher,peg-fixed,peg-random"  # the manipulators only
    assert rows["ppo"]["TASKS"] == "reacher,peg-fixed,peg-random,hopper"


def _show(name: str, capsys) -> tuple[dict[str, str], list[dict[str, str]]]:
    """`algos show NAME`: its `key: value` lines, and its config table's rows."""
    assert main(["algos", "show", name]) == 0
    lines = capsys.readouterr().out.splitlines()
    pairs = [line.strip().split(": ", 1) for line in lines[1:] if line.startswith("  ") and ": " in line[:17]]
    facts = {key: value.strip() for key, value in pairs}
    table = [line for line in lines if line.startswith("    ")]
    return facts | {"heading": lines[0]}, _table(table) if table else []


def test_algos_show_says_what_it_conditions_on_its_tasks_and_its_distribution(capsys):
    facts, _ = _show("hcp-e", capsys)
    hcp_e = get_algorithm("hcp-e")
    assert (
        facts["heading"].startswith("hcp-e  (hcp-bench ")
        and "hcp_baselines.ddpg_her.algorithm:HcpE" in facts["heading"]
    )
    assert facts["conditions on"] == hcp_e.conditions_on
    assert facts["hardware"].startswith("kinematic_world ")
    assert facts["tasks"].startswith("reacher, peg-fixed, peg-random, hopper")
    assert facts["learns"] == "yes"
    oracle, table = _show("oracle", capsys)
    assert oracle["learns"].startswith("no") and oracle["hardware"].startswith("none")
    assert oracle["tasks"].startswith("reacher, peg-fixed, peg-random (manipulator")
    assert oracle["config"].startswith("NoConfig, with nothing to set") and table == []


def test_algos_show_lists_each_config_field_its_type_default_and_preset_values(capsys):
    facts, rows = _show("ddpg-her", capsys)
    algorithm = get_algorithm("ddpg-her")
    assert facts["presets"].startswith(", ".join(algorithm.presets))
    assert facts["config"].startswith(f"{algorithm.Config.__name__} (hcp-bench run --set FIELD=VALUE")
    fields = dataclasses.fields(algorithm.Config)
    assert [row["FIELD"] for row in rows] == [field.name for field in fields]
    assert {row["FIELD"]: row["TYPE"] for row in rows}["hidden"] == "tuple[int, ...]"
    defaults = algorithm.Config()
    for row in rows:  # each value reads back, through --set, as what the preset holds
        assert with_overrides(defaults, [f"{row['FIELD']}={row['DEFAULT']}"]) == defaults
        for preset, config in algorithm.presets.items():
            changed = with_overrides(defaults, [f"{row['FIELD']}={row[preset]}"])
            assert getattr(changed, row["FIELD"]) == getattr(config, row["FIELD"]), (preset, row)


@dataclass(frozen=True, kw_only=True)
class _Gains:
    gain: float = 0.5
    """A gain."""
    layers: tuple[int, ...] = (64, 64)
    greedy: bool = True


class _NoPresets(Algorithm):
    name = "cli-no-presets"
    conditions_on = "nothing"
    hardware = "dynamics"
    families = ("hopper",)
    Config = _Gains

    def train(self, budget, callback=None):
        pass

    def act(self, observation):
        return np.zeros(3)


@pytest.fixture
def no_presets():
    register(_NoPresets)
    yield
    unregister(_NoPresets.name)


def test_algos_show_of_an_algorithm_without_presets_shows_its_defaults(no_presets, capsys):
    facts, rows = _show("cli-no-presets", capsys)
    assert facts["presets"].startswith("none: every --preset runs its config's defaults")
    assert facts["tasks"] == "hopper (hopper robots)" and facts["hardware"].startswith("dynamics ")
    assert rows == [
        {"FIELD": "gain", "TYPE": "float", "DEFAULT": "0.5"},
        {"FIELD": "layers", "TYPE": "tuple[int, ...]", "DEFAULT": "64,64"},
        {"FIELD": "greedy", "TYPE": "bool", "DEFAULT": "true"},
    ]
    assert "(this process)" in facts["heading"]


def test_an_algorithm_without_presets_runs_its_configs_defaults_and_says_so():
    assert _NoPresets.preset("paper") == _NoPresets.preset("smoke") == _Gains()
    assert (
        _NoPresets.preset_notice("smoke")
        == "cli-no-presets has no presets: running with its config's defaults (_Gains())"
    )
    assert get_algorithm("ddpg-her").preset_notice("smoke") is None
    with pytest.raises(ValueError, match="no preset 'fast'"):
        get_algorithm("ddpg-her").preset("fast")

    @dataclass(frozen=True, kw_only=True)
    class Required:
        gain: float

    class NoDefaults(_NoPresets):
        Config = Required

    with pytest.raises(ValueError, match="cli-no-presets has no presets, and its config has no defaults to run with"):
        NoDefaults.preset("smoke")


def test_algos_show_of_an_unknown_name_is_one_line_with_the_closest(capsys):
    assert main(["algos", "show", "ddpg-hr"]) == 2
    error = capsys.readouterr().err
    assert "no algorithm 'ddpg-hr'; did you mean ddpg-her" in error and len(error.strip().splitlines()) == 1
