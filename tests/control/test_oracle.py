"""The oracle proves the tasks solvable: success rates on held-out robots."""

import gymnasium
import pytest

import hcp_bench  # noqa: F401
from hcp_bench.control import OracleController
from hcp_bench.control.evaluate import oracle_success
from tests.conftest import nominal_spec


def test_oracle_reaches_on_type_i_robots():
    assert oracle_success("reacher", "I", robots=10) >= 0.9


def test_oracle_inserts_the_peg_with_the_nominal_arm():
    env = gymnasium.make("hcp_bench/PegInsertion-v0", robot=nominal_spec("I"), mode="eval")
    oracle = OracleController(env)
    observation, _ = env.reset(seed=0)
    for _ in range(200):
        observation, _, terminated, _, info = env.step(oracle.act(observation))
        if terminated:
            break
    assert info["is_success"]


def test_oracle_needs_a_manipulator_env():
    with pytest.raises(ValueError, match="manipulator tasks"):
        OracleController(gymnasium.make("hcp_bench/Hopper-v0"))


@pytest.mark.slow
@pytest.mark.parametrize("task,threshold", [("reacher", 0.95), ("peg-fixed", 0.90)])
def test_oracle_meets_the_issue_thresholds_on_100_type_i_robots(task, threshold):
    assert oracle_success(task, "I", robots=100) >= threshold
