"""The README's Python snippets run as written, in order, in one namespace (its SAC example
crashed as written once, and nothing had run it).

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
