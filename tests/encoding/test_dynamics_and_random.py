import numpy as np
import pytest

from hcp_bench.encoding import DYNAMICS_DIM, dynamics_encoding, encode, random_encoding
from tests.conftest import nominal_spec


def test_dynamics_vector_scales_each_quantity_by_its_range():
    spec = nominal_spec(
        "E",
        damping=(0.01, 30.0, 15.005, 1.0, 1.0, 1.0),
        friction=(0.0, 10.0, 5.0, 0.0, 0.0, 0.0),
        armature=(0.01, 4.0, 0.01, 0.01, 0.01, 0.01),
    )
    vector = dynamics_encoding(spec).reshape(4, 7)
    assert vector.shape == (4, 7) and DYNAMICS_DIM == 28
    np.testing.assert_allclose(vector[0, :3], [0.0, 1.0, 0.5])
    np.testing.assert_allclose(vector[1, :3], [0.0, 1.0, 0.5])
    np.testing.assert_allclose(vector[2, :2], [0.0, 1.0])
    np.testing.assert_allclose(vector[3], (1.0 - 0.25) / (4.0 - 0.25))  # seven links at scale 1
    assert np.all(vector[:3, 6] == 0.0)  # a 6-DOF robot pads its seventh joint


def test_hopper_dynamics_vector_pads_to_seven():
    vector = dynamics_encoding(nominal_spec("hopper", damping=(5.0, 0.01, 0.01))).reshape(4, 7)
    assert vector[0, 0] == pytest.approx(1.0)
    assert np.all(vector[:, 4:] == 0.0) and np.all(vector[:3, 3] == 0.0)


def test_random_vector_is_fixed_per_robot_and_differs_between_robots():
    a, b = nominal_spec("I"), nominal_spec("I", robot_id="other")
    assert random_encoding(a).shape == (DYNAMICS_DIM,)
    np.testing.assert_array_equal(random_encoding(a), random_encoding("test-I"))
    assert np.abs(random_encoding(a) - random_encoding(b)).max() > 0.1
    values = np.concatenate([random_encoding(f"robot-{i}") for i in range(100)])
    assert values.min() >= 0.0 and values.max() < 1.0 and abs(values.mean() - 0.5) < 0.03


def test_encode_dispatches_and_rejects_unknown_kinds():
    spec = nominal_spec("I")
    assert encode(spec, "kinematic").shape == (48,)
    assert encode(spec, "dynamics").shape == (28,)
    with pytest.raises(ValueError, match="kind"):
        encode(spec, "learned")
