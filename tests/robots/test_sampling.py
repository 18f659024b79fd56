import numpy as np
import pytest

from hcp_bench.robots import ROBOT_TYPES, sample_robots
from hcp_bench.robots.ranges import MANIPULATOR_DYNAMICS, MANIPULATOR_LENGTHS, Range

EXPECTED_DOF = {
    "A": 5,
    "B": 5,
    "C": 5,
    "D": 5,
    "E": 6,
    "F": 6,
    "G": 6,
    "H": 6,
    "I": 7,
    "J": 5,
    "fetch_like": 7,
    "hopper": 3,
}
REMOVED = {
    "A": {"j2", "j4"},
    "B": {"j2", "j6"},
    "C": {"j4", "j6"},
    "D": {"j4", "j5"},
    "E": {"j2"},
    "F": {"j1"},
    "G": {"j4"},
    "H": {"j5"},
    "I": set(),
    "J": {"j2", "j4"},
}


def test_dof_and_removed_joints_per_type():
    for name, kind in ROBOT_TYPES.items():
        assert kind.dof == EXPECTED_DOF[name]
        if name in REMOVED:
            assert set(kind.actuated_joints) == {f"j{i}" for i in range(7)} - REMOVED[name]


def test_same_seed_same_robots_and_new_seed_new_robots():
    assert sample_robots("E", 5, seed=3) == sample_robots("E", 5, seed=3)
    assert sample_robots("E", 5, seed=3) != sample_robots("E", 5, seed=4)


def test_values_inside_ranges_and_bimodal():
    robots = sample_robots("I", 400, seed=0)
    damping = np.array([r.damping for r in robots]).ravel()
    armature = np.array([r.armature for r in robots]).ravel()
    mass = np.array([list(r.mass_scale.values()) for r in robots]).ravel()
    friction = np.array([r.friction for r in robots]).ravel()
    for values, r in (
        (damping, MANIPULATOR_DYNAMICS.damping),
        (armature, MANIPULATOR_DYNAMICS.armature),
        (mass, MANIPULATOR_DYNAMICS.mass_scale),
        (friction, MANIPULATOR_DYNAMICS.friction),
    ):
        assert values.min() >= r.low and values.max() <= r.high
    # half of the draws below 1, half above, for each bimodal quantity (2800 draws: +-4 sigma)
    for values in (damping, armature, mass):
        assert abs(np.mean(values < 1.0) - 0.5) < 0.04
    # friction is uniform on [0, 10]
    assert abs(friction.mean() - 5.0) < 0.3
    for name, r in MANIPULATOR_LENGTHS.items():
        lengths = np.array([spec.link_lengths[name] for spec in robots])
        assert lengths.min() >= r.low and lengths.max() <= r.high
        assert lengths.max() - lengths.min() > 0.9 * (r.high - r.low)


def test_nominal_lengths_and_damping_override():
    robots = sample_robots("I", 50, seed=0, vary_lengths=False, damping=Range(30.0, 40.0))
    assert all(r.link_lengths["l2"] == pytest.approx(0.263) for r in robots)
    damping = np.array([r.damping for r in robots])
    assert damping.min() >= 30.0 and damping.max() < 40.0


def test_type_j_keeps_collapsed_stubs_and_fetch_has_no_lengths():
    for spec in sample_robots("J", 10, seed=0):
        assert spec.link_lengths["l1_1"] == spec.link_lengths["l3_1"] == spec.link_lengths["l5_1"] == 0.02
    assert dict(sample_robots("fetch_like", 1, seed=0)[0].link_lengths) == {}


def test_ids_and_bad_input():
    robots = sample_robots("A", 3, seed=7, id_prefix="A-demo")
    assert [r.robot_id for r in robots] == ["A-demo-0000", "A-demo-0001", "A-demo-0002"]
    with pytest.raises(ValueError, match="unknown robot type 'K'"):
        sample_robots("K", 1, seed=0)


def test_a_uniform_robot_has_the_same_dynamics_on_every_joint_and_the_ranges_middle_lengths():
    from hcp_bench.robots import robot_type, uniform_robot

    spec = uniform_robot("E", "E-fixed", damping=1.0, friction=0.3, armature=0.1)
    kind = robot_type("E")
    assert (
        spec.damping == (1.0,) * kind.dof and spec.friction == (0.3,) * kind.dof and spec.armature == (0.1,) * kind.dof
    )
    assert dict(spec.link_lengths) == {name: (r.low + r.high) / 2 for name, r in kind.length_ranges.items()}
    assert set(spec.mass_scale.values()) == {1.0} and set(spec.mass_scale) == set(kind.mass_links)
    longer = uniform_robot("E", "E-long", damping=1.0, friction=0.3, armature=0.1, lengths={**spec.link_lengths})
    assert longer.link_lengths == spec.link_lengths and longer.robot_id == "E-long"
