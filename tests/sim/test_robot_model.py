"""RobotModel's inverse kinematics: the axis as a cone, weights that keep joints still."""

import numpy as np
import pytest

from hcp_bench.sim.robot_model import RobotModel
from tests.conftest import nominal_spec

UP = np.array([0.0, 0.0, 1.0])
TARGET = np.array([0.6, 0.1, 0.15])


def _lean(model: RobotModel, q: np.ndarray) -> float:
    """Angle (rad) between poi's z axis and the vertical."""
    return float(np.arccos(np.clip(model.poi_pose(q)[1][:, 2] @ UP, -1.0, 1.0)))


@pytest.fixture(scope="module")
def model():
    return RobotModel(nominal_spec("I"), "peg")


@pytest.mark.parametrize("tolerance", [0.0, 0.3])
def test_the_axis_is_met_within_its_tolerance(model, tolerance):
    q = model.inverse_kinematics(TARGET, np.random.default_rng(0), axis=UP, axis_tolerance=tolerance)
    assert q is not None
    assert np.linalg.norm(model.poi_position(q) - TARGET) < 1e-3
    assert _lean(model, q) <= tolerance + 1e-3


@pytest.mark.parametrize("target", [TARGET, np.array([0.5, -0.2, 0.2]), np.array([0.7, 0.0, 0.1])])
def test_a_cone_asks_less_motion_than_exactly_upright(model, target):
    """From q = 0 (the peg horizontal) the cone's solution turns the joints less far."""
    exact = model.inverse_kinematics(target, np.random.default_rng(0), axis=UP, attempts=1)
    loose = model.inverse_kinematics(target, np.random.default_rng(0), axis=UP, axis_tolerance=0.3, attempts=1)
    assert _lean(model, exact) < 1e-3 < _lean(model, loose)
    assert np.linalg.norm(loose) < np.linalg.norm(exact)


def test_a_joint_of_weight_zero_stays_where_it_starts(model):
    weights = np.ones(model.dof)
    weights[3] = 0.0
    initial = np.full(model.dof, 0.2)
    q = model.inverse_kinematics(TARGET, np.random.default_rng(0), initial=initial, weights=weights)
    assert q is not None
    assert q[3] == initial[3]


def _arm_joint_heights(model: RobotModel, q: np.ndarray) -> np.ndarray:
    """Heights of the joints that the floor holds up: after the first, before the last two."""
    model.poi_pose(q)
    return np.array([model.data.oMi[joint].translation[2] for joint in model.joints[1:-2]])


def test_the_floor_holds_the_arm_joints_up(model):
    target, floor = np.array([1.1, 0.0, 0.0]), 0.3  # far and low: the arm stretches down
    options = dict(axis=UP, axis_tolerance=0.15, attempts=1)  # one solve from q = 0: no lucky restart
    free = model.inverse_kinematics(target, np.random.default_rng(0), **options)
    assert _arm_joint_heights(model, free).min() < floor - 0.01  # without the floor a joint goes below it
    q = model.inverse_kinematics(target, np.random.default_rng(0), floor=floor, **options)
    assert q is not None
    assert np.linalg.norm(model.poi_position(q) - target) < 1e-3
    assert _arm_joint_heights(model, q).min() > floor - 1e-3


def test_the_inverse_kinematics_kernels_give_np_linalgs_results_to_the_bit():
    """`inverse_kinematics` calls numpy's kernels without np.linalg's checks, and clips with
    minimum/maximum: the same configurations as np.linalg.inv, .solve and np.clip gave."""
    from hcp_bench.sim.robot_model import _inverse, _solve

    rng = np.random.default_rng(0)
    for size in range(3, 11):  # the position rows, plus one per joint held above a floor
        rows = rng.normal(size=(size, 7))
        matrix = rows @ rows.T + 1e-4 * np.eye(size)
        assert np.array_equal(_inverse(matrix), np.linalg.inv(matrix))
    for _ in range(20):
        turning = rng.normal(size=(3, 3))
        matrix, vector = turning @ turning.T + 0.02 * np.eye(3), rng.normal(size=3)
        assert np.array_equal(_solve(matrix, vector), np.linalg.solve(matrix, vector))
    q = np.r_[rng.normal(scale=3.0, size=1000), 0.0, -0.0, np.inf, -np.inf]
    lower, upper = np.full(q.shape, -2.0), np.full(q.shape, 2.0)
    assert np.array_equal(np.minimum(np.maximum(q, lower), upper), np.clip(q, lower, upper))
