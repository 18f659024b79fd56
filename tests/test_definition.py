"""`hcp_bench.definition`: the benchmark's numbers in one table, which holds the reference's values
and the values the envs, the protocol and the leaderboard use; importing it stays light."""

import inspect
import re
import subprocess
import sys

import gymnasium
import numpy as np
import pytest
from scipy.stats import bootstrap, trim_mean

import hcp_bench  # noqa: F401  (registers the ids)
from hcp_bench.definition import definition_rows, definition_table
from hcp_bench.encoding import dynamics_encoding
from hcp_bench.robots.sampling import uniform_robot

REFERENCE = {
    "control rate, manipulators": [50, 10, 2],
    "control rate, hopper": [125, 4, 2],
    "episode length, manipulators": [200],
    "episode length, hopper": [1000, 2048],
    "success distance": [0.02],
    "action penalty beta": [0.1],
    "observation noise": [-0.02, 0.02],
    "reacher start box": [0.3, 0.6, -0.2, 0.2, 0.5, 0.7],
    "reacher goal box": [0.3, 0.6, -0.3, 0.3, -0.1, 0.3],
    "peg hole": [0.04, 0.04, 0.1, 0.6, 0, 0.05, 0.05],
    "random hole box": [0.1],
    "damping, manipulator": [0.01, 30],
    "friction, manipulator": [0, 10],
    "armature, manipulator": [0.01, 4],
    "mass scale, manipulator": [0.25, 4],
    "damping, hopper": [0.01, 5],
    "friction, hopper": [0, 2],
    "armature, hopper": [0.1, 2],
    "mass scale, hopper": [0.25, 2],
    "test protocol": [10, 100],
    "bootstrap": [2000, 0],
}
"""Each row's numbers in the order the table prints them (reference sections 1-4)."""
NUMBER = re.compile(r"(?<![\w.+])-?\d+(?:\.\d+)?")
"""A number in a value; the 0.1 of "+-0.1" is unsigned."""


@pytest.fixture(scope="module")
def table() -> dict[str, list[float]]:
    """The rendered table's rows: quantity -> the numbers of its value column."""
    rows = {}
    for line in definition_table().splitlines()[2:]:
        quantity, value, _ = (cell.strip() for cell in line.strip("|").split("|"))
        rows[quantity] = [float(number) for number in NUMBER.findall(value)]
    return rows


def test_importing_the_definition_loads_neither_pybullet_nor_torch():
    code = "import hcp_bench.definition, sys; print(sorted({'pybullet', 'torch'} & set(sys.modules)))"
    output = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert output.strip() == "[]"


def test_the_table_is_markdown_with_one_row_per_number():
    lines = definition_table().splitlines()
    assert lines[0] == "| quantity | value | where it lives |" and lines[1] == "|---|---|---|"
    assert all(line.startswith("| ") and line.endswith(" |") and line.count("|") == 4 for line in lines[2:])
    assert [row.quantity for row in definition_rows()] == list(REFERENCE)


def test_the_table_holds_the_references_numbers(table):
    assert table == {quantity: pytest.approx(numbers) for quantity, numbers in REFERENCE.items()}


def _success_reward(env, distance):
    goal = np.zeros(3)
    return float(env.compute_reward(goal + [distance, 0.0, 0.0], goal, {"action_penalty": 0.0}))


@pytest.mark.parametrize(
    "env_id, kwargs", [("hcp_bench/Reacher-v0", {}), ("hcp_bench/PegInsertion-v0", {"hole": "fixed"})]
)
def test_the_manipulator_rows_are_what_the_env_does(table, env_id, kwargs):
    env = gymnasium.make(env_id, robot="E-test-0001", **kwargs)
    (rate, substeps, step_ms) = table["control rate, manipulators"]
    assert 1.0 / env.unwrapped.physics.control_period == pytest.approx(rate)
    assert env.unwrapped.physics.substeps == substeps and env.unwrapped.physics.time_step * 1000 == step_ms
    (success,) = table["success distance"]
    assert _success_reward(env, 0.999 * success) == 1.0 and _success_reward(env, 1.001 * success) == -1.0
    (beta,) = table["action penalty beta"]
    low, high = table["observation noise"]
    (steps,) = table["episode length, manipulators"]
    assert env.spec.max_episode_steps == steps
    observation, _ = env.reset(seed=0)
    robot = env.unwrapped.robot
    action = np.linspace(-0.9, 0.9, 7).astype(np.float32)
    noise, truncated, length = [], False, 0
    while not truncated:
        observation, _, _, truncated, info = env.step(action)
        length += 1
        real = action[: robot.dof].astype(float)
        assert info["action_penalty"] == pytest.approx(beta * float(real @ real))
        if length <= 50:
            noise.append(observation["observation"][: robot.dof] - robot.joint_state()[0])
    assert length == steps
    assert low <= np.min(noise) < 0.9 * low and 0.9 * high < np.max(noise) <= high


def test_the_task_box_rows_are_where_the_envs_put_starts_and_goals(table):
    start, goal = (np.reshape(table[name], (3, 2)) for name in ("reacher start box", "reacher goal box"))
    reacher = gymnasium.make("hcp_bench/Reacher-v0", robot="I-test-0000")
    for seed in range(20):
        observation, _ = reacher.reset(seed=seed)
        assert np.all(observation["achieved_goal"] >= start[:, 0] - 1e-3)
        assert np.all(observation["achieved_goal"] <= start[:, 1] + 1e-3)
        assert np.all(observation["desired_goal"] >= goal[:, 0]) and np.all(observation["desired_goal"] <= goal[:, 1])
    _, _, _, x, y, top, depth = table["peg hole"]
    fixed = gymnasium.make("hcp_bench/PegInsertion-v0", robot="I-test-0000", hole="fixed")
    assert fixed.reset(seed=0)[0]["desired_goal"] == pytest.approx([x, y, top - depth])
    (half,) = table["random hole box"]
    moving = gymnasium.make("hcp_bench/PegInsertion-v0", robot="I-test-0000", hole="random")
    goals = np.array([moving.reset(seed=seed)[0]["desired_goal"] for seed in range(40)])
    offsets = goals - [x, y, top - depth]
    assert np.all(np.abs(offsets) <= half) and np.all(np.abs(offsets).max(axis=0) > 0.8 * half)


def test_the_hopper_rows_are_what_its_env_does(table):
    env = gymnasium.make("hcp_bench/Hopper-v0", robot="hopper-test-0000")
    rate, substeps, step_ms = table["control rate, hopper"]
    assert 1.0 / env.unwrapped.physics.control_period == pytest.approx(rate)
    assert env.unwrapped.physics.substeps == substeps and env.unwrapped.physics.time_step * 1000 == step_ms
    from hcp_bench.runner.evaluation import HOPPER_TEST_STEPS

    assert [env.spec.max_episode_steps, HOPPER_TEST_STEPS] == table["episode length, hopper"]


@pytest.mark.parametrize("family, kind", [("manipulator", "I"), ("hopper", "hopper")])
def test_the_dynamics_rows_are_the_ranges_the_dynamics_vector_scales_by(table, family, kind):
    ranges = {quantity: table[f"{quantity}, {family}"] for quantity in ("damping", "friction", "armature")}
    for end, expected in ((0, 0.0), (1, 1.0)):
        spec = uniform_robot(kind, "ends", **{quantity: bounds[end] for quantity, bounds in ranges.items()})
        vector = dynamics_encoding(spec).reshape(4, 7)[:3, : spec.dof]
        np.testing.assert_allclose(vector, expected, atol=1e-12)
    low, high = table[f"mass scale, {family}"]
    spec = uniform_robot(kind, "unit-mass", damping=1.0, friction=1.0, armature=1.0)  # every mass scale 1
    masses = dynamics_encoding(spec).reshape(4, 7)[3, : len(spec.mass_scale)]
    np.testing.assert_allclose(masses, (1.0 - low) / (high - low))


def test_the_protocol_and_bootstrap_rows_are_what_the_runner_and_the_leaderboard_use(table):
    from hcp_bench.leaderboard.build import iqm_interval
    from hcp_bench.runner.evaluation import evaluate_pool
    from hcp_bench.runner.train import PROTOCOLS

    trials, robots = table["test protocol"]
    for preset in ("cpu", "paper"):
        assert (PROTOCOLS[preset].test_trials, PROTOCOLS[preset].test_robots) == (trials, robots)
    defaults = inspect.signature(evaluate_pool).parameters
    assert (defaults["trials"].default, defaults["robots"].default) == (trials, robots)
    resamples, seed = table["bootstrap"]
    scores = np.array([0.9, 0.1, 0.4, 0.55, 0.6, 0.7, 0.35, 0.8])
    interval = bootstrap(
        (scores,),
        lambda sample, axis=-1: trim_mean(sample, 0.25, axis=axis),
        n_resamples=int(resamples),
        method="percentile",
        rng=np.random.default_rng(int(seed)),
    ).confidence_interval
    assert iqm_interval(list(scores))[1:] == pytest.approx((interval.low, interval.high), rel=1e-12)
