"""Issue 34, notebooks: `hcp_bench.evaluate` scores any policy by the protocol, and
`hcp_bench.algorithms.register` makes a class trainable and scorable without packaging it."""

import json
import subprocess
import sys
from dataclasses import dataclass

import numpy as np
import pytest

import hcp_bench
from hcp_bench.algorithms import Algorithm, get_algorithm, register, registrations, unregister
from hcp_bench.cli import main
from hcp_bench.runner.evaluation import PoolResult, untrained_algorithm


class _Still:
    """Any object with `act`: zero torque on the reacher's 7 joints."""

    def act(self, observation):
        return np.zeros(7, dtype=np.float32)


class _StillWithHardware(_Still):
    hardware = "kinematic"

    def __init__(self):
        self.seen = []

    def act(self, observation):
        self.seen.append(observation["hardware"].shape)
        return super().act(observation)


def test_evaluate_scores_any_object_with_act_as_the_protocol_does():
    result = hcp_bench.evaluate(_Still(), "reacher-E", "test:E", trials=1, robots=2)
    assert isinstance(result, PoolResult)
    assert (result.split, result.pool, result.task, result.metric) == ("reacher-E", "test:E", "reacher", "success")
    assert len(result.trials) == 1 and len(result.trials[0].robots) == 2
    zero = untrained_algorithm("zero-action", "reacher-E", "reacher")
    expected = hcp_bench.evaluate(zero, "reacher-E", "test:E", trials=1, robots=2)  # an Algorithm too
    assert result.to_dict() == expected.to_dict()  # zero torque is zero torque: the same episodes


def test_evaluate_gives_an_agent_the_hardware_it_asks_for():
    agent = _StillWithHardware()
    hcp_bench.evaluate(agent, "reacher-E", "test:E", trials=1, robots=1, task="reacher")
    assert agent.seen and all(shape == (48,) for shape in agent.seen)


@pytest.mark.parametrize(
    "agent, kwargs, error, message",
    [
        (object(), {}, TypeError, "expected an Algorithm or an object with act"),
        (_Still(), {"task": "hopper"}, ValueError, "has tasks ['reacher'], not 'hopper'"),
        (_Still(), {"robots": 0}, ValueError, "at least 1"),
    ],
    ids=["no-act", "task", "robots"],
)
def test_evaluate_refuses_what_it_cannot_score(agent, kwargs, error, message):
    with pytest.raises(error) as caught:
        hcp_bench.evaluate(agent, "reacher-E", "test:E", **{"trials": 1, "robots": 1, **kwargs})
    assert message in str(caught.value)


def test_import_hcp_bench_stays_light():
    code = "import sys, hcp_bench; hcp_bench.evaluate; print('torch' in sys.modules, 'hcp_bench.runner' in sys.modules)"
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert result.stdout.split() == ["False", "False"]


@dataclass(frozen=True, kw_only=True)
class _StillConfig:
    torque: float = 0.0
    """The torque on every joint."""


class _NotebookPolicy(Algorithm):
    """A policy written in a notebook: no package, no entry point, no presets."""

    name = "notebook-still"
    conditions_on = "nothing: a constant torque"
    families = ("manipulator",)
    learns = False
    Config = _StillConfig

    def train(self, budget, callback=None):
        pass

    def act(self, observation):
        return np.full(7, self.config.torque, dtype=np.float32)


@pytest.fixture
def registered():
    register(_NotebookPolicy)
    yield _NotebookPolicy
    unregister(_NotebookPolicy.name)


def test_a_registered_class_is_found_by_name_until_unregistered(registered):
    assert get_algorithm("notebook-still") is _NotebookPolicy
    assert registrations()["notebook-still"].distribution == "(this process)"
    assert register(_NotebookPolicy) is _NotebookPolicy  # the same class again: nothing changes
    unregister("notebook-still")
    with pytest.raises(ValueError, match="no algorithm 'notebook-still'"):
        get_algorithm("notebook-still")
    register(_NotebookPolicy)  # for the fixture to unregister


def test_a_duplicate_name_is_an_error(registered):
    class Another(_NotebookPolicy):
        pass

    with pytest.raises(ValueError, match=r"'notebook-still' is registered already, by \(this process\) .*unregister"):
        register(Another)

    class Clash(_NotebookPolicy):
        name = "zero-action"

    with pytest.raises(ValueError, match=r"'zero-action' is registered already, by hcp-bench .*choose another name"):
        register(Clash)
    with pytest.raises(ValueError, match="no algorithm 'zero-action' was registered in this process"):
        unregister("zero-action")
    with pytest.raises(TypeError, match="expected an Algorithm subclass"):
        register(_Still)


def test_a_registered_class_runs_scores_and_shows_without_a_package(registered, tmp_path, capsys):
    assert main(["run", "--algo", "notebook-still", "--split", "reacher-E", "--out", str(tmp_path)]) == 0
    run = tmp_path / "notebook-still-reacher-E-seed0"
    info = json.loads((run / "run.json").read_text())
    assert info["algorithm"] == "notebook-still" and info["distribution"] == "(this process)"
    assert info["config"] == {"torque": 0.0}  # no presets: its config's defaults
    assert "test:E" in [result["pool"] for result in json.loads((run / "evaluation.json").read_text())["results"]]
    capsys.readouterr()
    assert main(["algos", "show", "notebook-still"]) == 0
    shown = capsys.readouterr().out
    assert "(this process" in shown and "presets:       none" in shown and "torque" in shown
    assert main(["algos", "list"]) == 0
    assert any(line.startswith("notebook-still ") for line in capsys.readouterr().out.splitlines())
    algorithm = _NotebookPolicy(_NotebookPolicy.preset("smoke"), lambda index: None)
    assert hcp_bench.evaluate(algorithm, "reacher-E", "test:E", trials=1, robots=2).mean == 0.0
