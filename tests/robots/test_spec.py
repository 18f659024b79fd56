import dataclasses
import json

import pytest

from hcp_bench.robots import RobotSpec, sample_robots
from hcp_bench.robots.types import ROBOT_TYPES


@pytest.mark.parametrize("kind", list(ROBOT_TYPES))
def test_round_trip_through_json(kind):
    for spec in sample_robots(kind, 3, seed=1):
        again = RobotSpec.from_dict(json.loads(json.dumps(spec.to_dict())))
        assert again == spec
        assert again.to_dict() == spec.to_dict()
        assert hash(again) == hash(spec)


def test_a_spec_pickles_and_deep_copies_so_envs_and_workers_can_take_it():
    import copy
    import pickle

    spec = sample_robots("hopper", 1, seed=2)[0]
    assert pickle.loads(pickle.dumps(spec)) == spec
    copied = copy.deepcopy(spec)
    assert copied == spec and copied.link_lengths == spec.link_lengths


def _invalid(**changes):
    data = sample_robots("E", 1, seed=0)[0].to_dict()
    data.update(changes)
    with pytest.raises(ValueError) as error:
        RobotSpec.from_dict(data)
    return str(error.value)


def test_unknown_type_is_named():
    message = _invalid(robot_type="Z")
    assert "'Z'" in message and "fetch_like" in message


def test_length_outside_range_names_field_value_and_range():
    data = sample_robots("E", 1, seed=0)[0].to_dict()
    message = _invalid(link_lengths={**data["link_lengths"], "l2": 0.9})
    assert "link_lengths['l2']" in message and "0.9" in message and "[0.143, 0.383]" in message


def test_damping_outside_range_names_joint():
    message = _invalid(damping=[1.0, 1.0, 60.0, 1.0, 1.0, 1.0])
    assert "damping[j3]" in message and "60.0" in message and "[0.01, 50]" in message


def test_wrong_count_of_joint_values():
    message = _invalid(friction=[1.0] * 7)
    assert "friction" in message and "expected 6" in message and "got 7" in message


def test_mass_scale_range_and_names():
    data = sample_robots("E", 1, seed=0)[0].to_dict()
    assert "mass_scale['l0']" in _invalid(mass_scale={**data["mass_scale"], "l0": 5.0})
    assert "mass_scale" in _invalid(mass_scale={"l0": 1.0})


def test_family_must_match_type():
    assert "family" in _invalid(family="hopper")


def test_missing_field():
    data = sample_robots("E", 1, seed=0)[0].to_dict()
    del data["armature"]
    with pytest.raises(ValueError, match="armature"):
        RobotSpec.from_dict(data)


def test_spec_is_immutable():
    spec = sample_robots("I", 1, seed=0)[0]
    with pytest.raises(dataclasses.FrozenInstanceError):
        spec.damping = (1.0,)
    with pytest.raises(TypeError):
        spec.link_lengths["l0"] = 0.3
