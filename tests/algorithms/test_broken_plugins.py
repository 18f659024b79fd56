"""Issue 34: one broken plug-in (its module does not import, its class names itself otherwise)
breaks only itself. `hcp-bench algos list` lists it as broken with its reason beside the rest,
every other algorithm keeps working, and asking for it is one line naming its distribution."""

import sys
from types import SimpleNamespace

import pytest

from hcp_bench.algorithms import BrokenAlgorithm, get_algorithm, registrations, registry
from hcp_bench.cli import main


def _entry(name, value, distribution, version="1.0"):
    """An entry point of `distribution`, as `importlib.metadata` gives one (loaded as it would be)."""
    from importlib.metadata import EntryPoint

    real = EntryPoint(name, value, registry.GROUP)
    return SimpleNamespace(
        name=name, value=value, dist=SimpleNamespace(name=distribution, version=version), load=real.load
    )


@pytest.fixture
def plugins(monkeypatch):
    """A good plug-in beside one whose module does not import and one whose class names itself otherwise."""
    entries = [
        _entry("zero-action", "hcp_baselines.reference:ZeroAction", "hcp-bench", "0.1.0"),
        _entry("needs-jax", "hcp_jax_plugin.policy:JaxPolicy", "hcp-jax-plugin", "0.3.0"),
        _entry("renamed", "hcp_baselines.reference:RandomActions", "hcp-old-plugin", "2.0"),
    ]
    monkeypatch.setattr(registry, "entry_points", lambda group: entries)
    monkeypatch.delitem(sys.modules, "hcp_jax_plugin", raising=False)


def test_the_good_plugin_keeps_working_beside_broken_ones(plugins):
    assert set(registrations()) == {"zero-action", "needs-jax", "renamed"}  # nothing imported to list them
    assert get_algorithm("zero-action").name == "zero-action"


def test_a_plugin_that_does_not_import_is_one_line_naming_its_distribution(plugins):
    with pytest.raises(BrokenAlgorithm) as caught:
        get_algorithm("needs-jax")
    message = str(caught.value)
    assert message.startswith("algorithm 'needs-jax' of hcp-jax-plugin 0.3.0 cannot be used: ")
    assert (
        "hcp_jax_plugin.policy:JaxPolicy does not import (ModuleNotFoundError: No module named 'hcp_jax_plugin'"
        in message
    )
    assert len(message.splitlines()) == 1
    assert isinstance(caught.value.__cause__, ImportError)  # the traceback is kept, for the plug-in's author


def test_a_plugin_whose_class_names_itself_otherwise_is_one_line(plugins):
    with pytest.raises(
        BrokenAlgorithm,
        match=r"of hcp-old-plugin 2.0 cannot be used: .* is registered as 'renamed' but names itself 'random'",
    ):
        get_algorithm("renamed")


def test_algos_list_lists_the_broken_plugins_with_their_reason(plugins, capsys):
    assert main(["algos", "list"]) == 0
    lines = {line.split()[0]: line for line in capsys.readouterr().out.splitlines()}
    assert lines["NAME"].split() == ["NAME", "DISTRIBUTION", "VERSION", "TASKS", "CONDITIONS", "ON"]
    assert "hcp-bench" in lines["zero-action"] and "reacher,peg-fixed,peg-random,hopper" in lines["zero-action"]
    jax, renamed = lines["needs-jax"], lines["renamed"]
    assert "(broken)" in jax and "broken: hcp_jax_plugin.policy:JaxPolicy does not import" in jax
    assert "hcp-old-plugin" in renamed and "broken: " in renamed and "names itself 'random'" in renamed


def test_commands_that_name_a_broken_plugin_say_why_in_one_line(plugins, capsys, tmp_path):
    for argv in (
        ["algos", "show", "needs-jax"],
        ["run", "--algo", "needs-jax", "--split", "reacher-E", "--out", str(tmp_path)],
        ["eval", "--algo", "renamed", "--split", "reacher-E", "--trials", "1", "--robots", "1"],
    ):
        assert main(argv) == 2, argv
        error = capsys.readouterr().err
        assert error.startswith("hcp-bench: error: algorithm ") and "cannot be used" in error, argv
        assert len(error.strip().splitlines()) == 1, argv
    assert not any(tmp_path.iterdir())  # the run wrote nothing
    assert main(["algos", "show", "zero-action"]) == 0  # and the good one still shows


def test_a_plugin_whose_module_raises_anything_on_import_is_broken_too(monkeypatch, tmp_path):
    (tmp_path / "hcp_raising_plugin.py").write_text("raise RuntimeError('needs a GPU driver')\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    entries = [_entry("raising", "hcp_raising_plugin:Policy", "hcp-raising-plugin")]
    monkeypatch.setattr(registry, "entry_points", lambda group: entries)
    with pytest.raises(
        BrokenAlgorithm,
        match=r"does not import \(RuntimeError: needs a GPU driver; `import "
        r"hcp_raising_plugin` shows where\)",
    ):
        get_algorithm("raising")
