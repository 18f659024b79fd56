import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import hcp_bench  # noqa: F401
from hcp_bench.encoding import dynamics_encoding, kinematic_encoding, random_encoding
from hcp_bench.wrappers import HardwareObservation


def _env(kind, **kwargs):
    return HardwareObservation(gymnasium.make("hcp_bench/Reacher-v0", **kwargs), kind)


@pytest.mark.parametrize("kind", ["kinematic", "kinematic_world", "dynamics", "random", "robot_index"])
def test_wrapped_env_passes_the_checker(kind):
    env = _env(kind, split="reacher-E")
    check_env(env, skip_render_check=True)
    observation, _ = env.reset(seed=0)
    assert env.observation_space.contains(observation)


def test_vectors_are_the_robot_encodings():
    for kind, encode in (
        ("kinematic", kinematic_encoding),
        ("dynamics", dynamics_encoding),
        ("random", random_encoding),
    ):
        env = _env(kind, split="reacher-E")
        for seed in range(2):
            observation, info = env.reset(seed=seed)
            spec = env.unwrapped.robot_spec
            assert spec.robot_id == info["robot_id"]
            expected = kinematic_encoding(spec, tool="gripper") if kind == "kinematic" else encode(spec)
            np.testing.assert_allclose(observation["hardware"], expected)


def test_world_variant_follows_the_arm_and_index_names_the_pool_row():
    env = _env("kinematic_world", robot="I-test-0000")
    first, _ = env.reset(seed=0)
    moved, *_ = env.step(np.ones(7, dtype=np.float32))
    assert np.abs(moved["hardware"] - first["hardware"]).max() > 1e-4
    indexed = _env("robot_index", split="reacher-E", pool="test:E")
    observation, info = indexed.reset(seed=0)
    assert info["robot_id"] == f"E-test-{observation['hardware']:04d}"


def test_unknown_kind():
    with pytest.raises(ValueError, match="kind"):
        _env("learned", split="reacher-E")
