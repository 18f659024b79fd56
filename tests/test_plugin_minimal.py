"""The smallest plug-in (`examples/plugin_minimal`, the README's "Write your own algorithm"):
one module and one entry point register `hill-climb`, which hcp-bench lists, trains and tests
through its command line. It has no presets and keeps its state in numpy arrays.

Where its distribution is not installed (`pip install -e examples/plugin_minimal`), these tests
are skipped. Installed but not registered (an entry point renamed) fails.
"""

import importlib.metadata
import json
import subprocess
import sys

import numpy as np
import pytest

from hcp_bench.algorithms import get_algorithm, registrations


def _installed() -> bool:
    try:
        importlib.metadata.distribution("hcp-minimal-plugin")
    except importlib.metadata.PackageNotFoundError:
        return False
    return True


pytestmark = pytest.mark.skipif(
    not _installed(), reason="the minimal plug-in is not installed (pip install -e examples/plugin_minimal)"
)


def test_the_plugin_is_registered_by_its_own_distribution():
    registration = registrations()["hill-climb"]
    assert registration.distribution == "hcp-minimal-plugin"
    plugin = get_algorithm("hill-climb")
    assert plugin.hardware == "kinematic" and not plugin.presets
    assert plugin.preset("smoke") == plugin.Config()  # no presets: its config's defaults


def _hcp_bench(*arguments):
    return subprocess.run([sys.executable, "-m", "hcp_bench", *arguments], capture_output=True, text=True)


def test_hcp_bench_lists_trains_and_tests_the_plugin_through_its_command_line(tmp_path):
    listed = _hcp_bench("algos", "list")
    assert listed.returncode == 0 and any(line.startswith("hill-climb ") for line in listed.stdout.splitlines())
    run = ["run", "--algo", "hill-climb", "--split", "reacher-E", "--preset", "smoke", "--out", str(tmp_path)]
    result = _hcp_bench(*run, "--episodes", "3", "--set", "noise=0.05")
    assert result.returncode == 0, result.stderr
    directory = tmp_path / "hill-climb-reacher-E-seed0"
    info = json.loads((directory / "run.json").read_text())
    assert info["distribution"] == "hcp-minimal-plugin" and info["config"] == {"noise": 0.05}
    evaluation = json.loads((directory / "evaluation.json").read_text())
    assert (evaluation["episodes"], evaluation["steps"]) == (3, 600)  # its own counters
    assert len(evaluation["results"]) == 9  # every test pool of reacher-E

    plugin = get_algorithm("hill-climb")
    from hcp_bench.runner.train import training_env_factory

    factory = training_env_factory(plugin, "reacher-E", "reacher")
    restored = plugin.load(directory / "checkpoint.pt", factory)  # its numpy state, read with weights_only=True
    assert isinstance(restored.weights, np.ndarray) and restored.weights.any()  # it moved from zero
    assert (restored.episodes, restored.steps) == (3, 600)
    env = factory(0)
    observation, _ = env.reset(seed=0)
    assert env.action_space.contains(restored.act(observation))
    env.close()

    scored = _hcp_bench("eval", "--run", str(directory), "--pool", "test:E", "--trials", "1", "--robots", "2")
    assert scored.returncode == 0, scored.stderr
    assert "test:E: success" in scored.stdout
