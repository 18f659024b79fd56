"""The command line as people meet it: what the tool is for, its version, every option's help and
default, and robot types in either case."""

import argparse

import pytest

from hcp_bench import __version__
from hcp_bench.cli import build_parser, main


def _parsers(parser):
    yield parser
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                yield from _parsers(sub)


def test_every_option_has_help_and_shows_its_default():
    for parser in _parsers(build_parser()):
        for action in parser._actions:
            if isinstance(action, (argparse._HelpAction, argparse._VersionAction, argparse._SubParsersAction)):
                continue
            assert action.help, f"{parser.prog}: {action.dest} has no help"
        text = parser.format_help()
        for action in parser._actions:
            default = action.default
            hidden = any(default is value for value in (None, False, argparse.SUPPRESS)) or default == []
            if action.option_strings and not hidden:  # an empty list of --set changes is not shown
                assert f"(default: {action.default})" in " ".join(text.split()), (parser.prog, action.dest)


def test_the_top_level_help_says_what_the_tool_is_for_and_version_prints(capsys):
    assert "never seen" in build_parser().format_help()
    with pytest.raises(SystemExit):
        main(["--version"])
    assert capsys.readouterr().out.strip() == f"hcp-bench {__version__}"


def test_robot_types_are_accepted_in_either_case(tmp_path, capsys):
    assert main(["robots", "sample", "--type", "e", "--count", "1", "--out", str(tmp_path)]) == 0
    assert (tmp_path / "E-s0-0000.json").exists()
    assert main(["robots", "sample", "--type", "FETCH_LIKE", "--count", "1", "--out", str(tmp_path)]) == 0


def test_the_command_line_loads_no_simulator_or_torch_before_a_command_needs_them():
    """`hcp-bench --help` and `algos list` start in a moment: importing the command line pulls in
    neither PyBullet, Pinocchio, torch nor matplotlib."""
    import subprocess
    import sys

    heavy = ("pybullet", "pinocchio", "torch", "matplotlib")
    code = f"import sys, hcp_bench.cli; print([m for m in {heavy!r} if m in sys.modules])"
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert result.stdout.strip() == "[]"
