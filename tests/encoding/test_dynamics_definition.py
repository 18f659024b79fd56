"""The dynamics ranges of both families as the reference states them (sections 1 and 2), and the
dynamics vector that scales each quantity by its own family's range into [0, 1)."""

import dataclasses

import numpy as np
import pytest

from hcp_bench.encoding import dynamics_encoding
from hcp_bench.robots.ranges import FAMILY_DYNAMICS, Range
from hcp_bench.robots.sampling import sample_robots
from hcp_bench.robots.types import MAX_JOINTS

RANGES = {
    "manipulator": {
        "damping": (0.01, 30.0),
        "friction": (0.0, 10.0),
        "armature": (0.01, 4.0),
        "mass_scale": (0.25, 4.0),
    },
    "hopper": {"damping": (0.01, 5.0), "friction": (0.0, 2.0), "armature": (0.1, 2.0), "mass_scale": (0.25, 2.0)},
}
QUANTITIES = ("damping", "friction", "armature", "mass_scale")
"""In the order the dynamics vector holds them, 7 slots each."""
TYPES = {"manipulator": ("A", "I"), "hopper": ("hopper",)}


def _values(spec, quantity):
    values = getattr(spec, quantity)
    return np.array(list(values.values()) if quantity == "mass_scale" else list(values))


def _robots(family, n=150):
    return [robot for kind in TYPES[family] for robot in sample_robots(kind, n, seed=11)]


@pytest.mark.parametrize("family", RANGES)
def test_each_quantitys_range_is_the_references(family):
    for quantity, (low, high) in RANGES[family].items():
        assert getattr(FAMILY_DYNAMICS[family], quantity) == Range(low, high), (family, quantity)


@pytest.mark.parametrize("family", RANGES)
def test_sampled_robots_cover_each_range_and_stay_in_it(family):
    robots = _robots(family)
    for quantity, (low, high) in RANGES[family].items():
        values = np.concatenate([_values(robot, quantity) for robot in robots])
        assert values.min() >= low and values.max() < high, (family, quantity)
        span = high - low
        assert values.min() < low + 0.02 * span and values.max() > high - 0.02 * span, (family, quantity)


def test_the_manipulators_damping_armature_and_mass_draw_half_below_one():
    robots = _robots("manipulator")
    for quantity in ("damping", "armature", "mass_scale"):
        values = np.concatenate([_values(robot, quantity) for robot in robots])
        assert np.mean(values < 1.0) == pytest.approx(0.5, abs=0.05), quantity


@pytest.mark.parametrize("family", RANGES)
def test_the_dynamics_vector_scales_each_quantity_by_its_own_familys_range(family):
    for robot in _robots(family, n=20):
        vector = dynamics_encoding(robot).reshape(len(QUANTITIES), MAX_JOINTS)
        assert np.all(vector >= 0.0) and np.all(vector < 1.0)
        for row, quantity in zip(vector, QUANTITIES):
            low, high = RANGES[family][quantity]
            values = _values(robot, quantity)
            np.testing.assert_allclose(row[: len(values)], (values - low) / (high - low), rtol=1e-12, atol=1e-12)
            np.testing.assert_array_equal(row[len(values) :], 0.0)


@pytest.mark.parametrize("family", RANGES)
def test_each_quantitys_range_ends_map_to_zero_and_one(family):
    """A robot at the low end of every range encodes as 0, one at the high end as 1."""
    (robot,) = sample_robots(TYPES[family][-1], 1, seed=0)
    for end in (0, 1):
        at = {quantity: RANGES[family][quantity][end] for quantity in QUANTITIES}
        spec = dataclasses.replace(
            robot,
            damping=[at["damping"]] * robot.dof,
            friction=[at["friction"]] * robot.dof,
            armature=[at["armature"]] * robot.dof,
            mass_scale=dict.fromkeys(robot.mass_scale, at["mass_scale"]),
        )
        vector = dynamics_encoding(spec).reshape(len(QUANTITIES), MAX_JOINTS)
        for row, quantity in zip(vector, QUANTITIES):
            np.testing.assert_allclose(row[: len(_values(spec, quantity))], float(end), atol=1e-12)
