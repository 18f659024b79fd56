"""The README cannot rot: its Python snippets run as written, in order, in one namespace (its
SAC example crashed as written once, and nothing had run it), its shell commands run as
written (all but the costly ones named in `COSTLY`, with why), and its command templates name
commands and options that exist.

A prelude gives the names and files the snippets leave to the reader (`q`, `torques`,
`my_spec`, `env_factory`, `observation`, `test_env`, `my_arm.urdf` with a `tool0` link), and
training budgets are cut to a few episodes or steps (`BUDGETS`); nothing else is changed.
"""

import re
import textwrap
from pathlib import Path

import numpy as np
import pytest

README = Path(__file__).resolve().parents[1] / "README.md"
BUDGETS = {
    "total_timesteps=10_000": "total_timesteps=450",
    "Budget(episodes=10_000)": "Budget(episodes=1)",
    "Budget(episodes=100)": "Budget(episodes=1)",
    "episodes=50,": "episodes=1,",
}


def python_snippets() -> list[str]:
    return [
        code for language, code in re.findall(r"```(\w+)\n(.*?)```", README.read_text(), re.S) if language == "python"
    ]


def _prelude(namespace: dict) -> None:
    import gymnasium

    import hcp_bench  # noqa: F401
    from hcp_bench.robots import sample_robots
    from hcp_bench.robots.export import portable_urdf

    spec = sample_robots("I", 1, seed=0)[0]
    Path("my_arm.urdf").write_text(portable_urdf(spec).replace('"poi"', '"tool0"'))
    namespace.update(
        my_spec=spec,
        env_factory=lambda index=0: gymnasium.make("hcp_bench/Reacher-v0", split="reacher-E"),
        gymnasium=gymnasium,
    )


def test_the_readme_has_snippets_and_every_budget_cut_is_used():
    text = "\n".join(python_snippets())
    assert len(python_snippets()) >= 8
    assert all(original in text for original in BUDGETS), [o for o in BUDGETS if o not in text]


def test_the_readme_python_snippets_run(tmp_path, monkeypatch):
    pytest.importorskip("stable_baselines3")
    monkeypatch.chdir(tmp_path)  # `runs/oracle.pt` and the like land here
    namespace: dict = {}
    _prelude(namespace)  # in tmp_path
    for index, code in enumerate(python_snippets()):
        for original, cut in BUDGETS.items():
            code = code.replace(original, cut)
        if "spec" in namespace:  # the snippets' own robot
            namespace["q"] = namespace["torques"] = np.zeros(namespace["spec"].dof)
        code = textwrap.dedent(code)  # a snippet inside a list item is indented
        if "agent(test_env)" in code:
            namespace["test_env"] = namespace["gymnasium"].make(
                "hcp_bench/Reacher-v0", split="reacher-E", pool="test:E"
            )
            namespace["observation"], _ = namespace["test_env"].reset(seed=0, options={"robot": "E-test-0000"})
        elif "agent.act(observation)" in code:
            namespace["observation"], _ = namespace["env"].reset(seed=0)
        try:
            exec(compile(code, f"README.md snippet {index}", "exec"), namespace)
        except Exception as error:
            raise AssertionError(f"README snippet {index} fails:\n{code}") from error


COSTLY = {
    "hcp-bench bank generate --force": "rewrites the frozen bank",
    "hcp-bench eval --algo oracle --split reacher-E": "the full protocol: 9 pools of 10 x 100 episodes",
    "hcp-bench plot damping --out damping.png": "needs finished runs of the damping-stress split",
    "hcp-bench sweep --algos hcp-e,ddpg-her --splits reacher-E --seeds 0-2 --preset cpu --backend local --workers 2": (
        "hours of training"
    ),
}
"""README commands that are not run as written, and why; every other one is."""


def shell_commands() -> list[str]:
    """The `hcp-bench ...` commands of the README's bash blocks in order (comments cut, `&&`
    chains split)."""
    commands = []
    for language, code in re.findall(r"```(\w*)\n(.*?)```", README.read_text(), re.S):
        if language == "bash":
            for line in code.splitlines():
                line = re.sub(r"\s+#.*$", "", line.strip())
                commands += [part for part in line.split(" && ") if part.startswith("hcp-bench")]
    return commands


def is_template(command: str) -> bool:
    """A command with placeholders (NAME, DIR), optional parts ([--seed N]) or alternatives."""
    return bool(re.search(r"\b[A-Z][A-Z_]+\b|\[|\|", command))


def test_every_template_names_a_command_and_options_that_exist(capsys):
    from hcp_bench.cli import main

    templates = [command for command in shell_commands() if is_template(command)]
    assert len(templates) >= 8
    for command in templates:
        words = command.split()[1:]
        path = [word.split("|")[0] for word in words[: next(i for i, w in enumerate([*words, "-"]) if w[0] in "-[|")]]
        with pytest.raises(SystemExit) as exit_:
            main([*path, "--help"])
        assert exit_.value.code == 0, command
        usage = capsys.readouterr().out
        for option in re.findall(r"(--[a-z][a-z-]*)", command):
            assert option in usage, f"README: {command!r} uses {option}, which `{' '.join(path)}` lacks"


def test_the_readme_shell_commands_run_as_written(tmp_path):
    """Main job, leaderboard, export, plots and the cheap command-line examples, in README order."""
    import shlex
    import subprocess
    import sys

    runnable = [command for command in shell_commands() if not is_template(command)]
    assert set(COSTLY) <= set(runnable), set(COSTLY) - set(runnable)  # the exemptions are still in the README
    for command in [command for command in runnable if command not in COSTLY]:
        argv = [sys.executable, "-m", "hcp_bench", *shlex.split(command)[1:]]
        result = subprocess.run(argv, cwd=tmp_path, capture_output=True, text=True)
        assert result.returncode == 0, f"README: {command!r} failed:\n{result.stderr[-2000:]}"
    assert (tmp_path / "board.md").read_text().count("hcp-e") >= 1  # the smoke run reached the board
    assert (tmp_path / "curves.png").stat().st_size > 0 and (tmp_path / "zero-shot.png").stat().st_size > 0


def test_ci_and_the_readmes_test_command_install_the_example_plug_in():
    """Without it, tests/test_plugin_example.py is skipped, and CI would pass without training
    an outside plug-in through the command line, as issue 11 asks."""
    ci = (README.parent / ".ci" / "run").read_text().splitlines()
    assert any(line.startswith("pip install") and "-e examples/plugin_sb3" in line for line in ci)
    test_command = next(line for line in README.read_text().splitlines() if line.endswith("python -m pytest -q"))
    assert "pip install -e '.[test]' -e examples/plugin_sb3 -e examples/plugin_minimal &&" in test_command
    assert any(line.startswith("pip install") and "-e examples/plugin_minimal" in line for line in ci)


def test_the_readmes_minimal_plug_in_is_the_one_ci_installs():
    """The README's "Write your own algorithm" shows the package's two files as they are."""
    text = README.read_text()
    plugin = README.parent / "examples" / "plugin_minimal"
    assert f"```python\n{(plugin / 'hcp_minimal_plugin.py').read_text().rstrip()}\n```" in text
    assert f"```toml\n{(plugin / 'pyproject.toml').read_text().rstrip()}\n```" in text
