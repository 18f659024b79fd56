"""The algorithm registry: entry points found by name, typos and duplicates caught loudly."""

from importlib.metadata import EntryPoint

import pytest

from hcp_bench.algorithms import Algorithm, Budget, algorithm_table, get_algorithm, registrations, registry
from hcp_bench.cli import main

OURS = ("oracle", "random", "zero-action")


def test_every_registered_algorithm_loads_and_names_itself():
    found = registrations()
    assert set(OURS) <= set(found)
    for name, registration in found.items():
        algorithm = registration.load()  # a typo in a "module:attr" string fails here
        assert issubclass(algorithm, Algorithm) and algorithm.name == name
        assert algorithm.conditions_on and (not algorithm.presets or set(algorithm.presets) >= {"smoke"})


def test_an_unknown_name_lists_the_closest_ones():
    with pytest.raises(ValueError, match=r"no algorithm 'zero-actoin'; did you mean zero-action"):
        get_algorithm("zero-actoin")


def _fake_entry_points(*values):
    def entry_points(group):
        assert group == registry.GROUP
        return [EntryPoint(name, value, group) for name, value in values]

    return entry_points


def test_a_name_registered_twice_is_an_error(monkeypatch):
    monkeypatch.setattr(
        registry,
        "entry_points",
        _fake_entry_points(
            ("random", "hcp_baselines.reference:RandomActions"), ("random", "other_package.algos:Random")
        ),
    )
    with pytest.raises(ValueError, match="algorithm 'random' is registered twice"):
        registrations()


def test_one_target_registered_by_two_distributions_is_an_error_and_algos_list_says_so(monkeypatch, capsys):
    from types import SimpleNamespace

    def entry(distribution):
        dist = SimpleNamespace(name=distribution, version="1.0")
        return SimpleNamespace(name="random", value="hcp_baselines.reference:RandomActions", dist=dist)

    monkeypatch.setattr(registry, "entry_points", lambda group: [entry("hcp-baselines"), entry("a-fork")])
    with pytest.raises(ValueError, match="'random' is registered twice: by hcp-baselines .* and by a-fork"):
        registrations()
    assert main(["algos", "list"]) == 2
    assert "registered twice" in capsys.readouterr().err


def test_an_entry_that_is_not_an_algorithm_or_misnamed_is_refused(monkeypatch):
    monkeypatch.setattr(
        registry,
        "entry_points",
        _fake_entry_points(
            ("budget", "hcp_bench.algorithms:Budget"), ("nothing", "hcp_baselines.reference:ZeroAction")
        ),
    )
    with pytest.raises(TypeError, match="is not an Algorithm subclass"):
        get_algorithm("budget")
    with pytest.raises(TypeError, match="registered as 'nothing' but names itself 'zero-action'"):
        get_algorithm("nothing")


def test_algos_list_prints_name_distribution_and_what_it_conditions_on(capsys):
    assert main(["algos", "list"]) == 0
    out = capsys.readouterr().out
    for row in algorithm_table():
        line = next(line for line in out.splitlines() if line.startswith(row["name"] + " "))
        assert row["distribution"] in line and row["version"] in line and row["conditions_on"] in line


@pytest.mark.parametrize(
    "kwargs, message",
    [({}, "exactly one"), ({"episodes": 1, "steps": 1}, "exactly one"), ({"steps": -1}, "count >= 0")],
)
def test_a_budget_is_episodes_or_steps(kwargs, message):
    with pytest.raises(ValueError, match=message):
        Budget(**kwargs)


def test_the_registry_imports_neither_torch_nor_pybullet():
    import subprocess
    import sys

    code = (
        "import sys; from hcp_bench.algorithms import registrations; registrations(); "
        "print('torch' in sys.modules, 'pybullet' in sys.modules)"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert result.stdout.split() == ["False", "False"]


def test_the_algorithms_depend_on_the_env_contract_only_not_on_pybullet():
    """Issue 11: algorithms see the env through Gymnasium (a Dict observation with `hardware`),
    never the simulator: importing every module of the baselines (and the example plug-in,
    where installed) loads neither PyBullet nor hcp-bench's simulator package."""
    import subprocess
    import sys

    code = (
        "import importlib, pkgutil, sys, hcp_baselines\n"
        "for module in pkgutil.walk_packages(hcp_baselines.__path__, 'hcp_baselines.'):\n"
        "    importlib.import_module(module.name)\n"
        "try:\n"
        "    import hcp_sb3_plugin\n"
        "except ImportError:\n"
        "    pass\n"
        "print(len([name for name in sys.modules if name.startswith('hcp_baselines.')]), "
        "'pybullet' in sys.modules, any(name.startswith('hcp_bench.sim') for name in sys.modules))"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    modules, pybullet, simulator = result.stdout.split()
    assert int(modules) >= 10 and (pybullet, simulator) == ("False", "False")
