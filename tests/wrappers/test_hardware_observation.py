import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import hcp_bench  # noqa: F401
from hcp_bench.encoding import dynamics_encoding, kinematic_encoding, random_encoding
from hcp_bench.wrappers import HardwareObservation


def _env(kind, **kwargs):
    return HardwareObservation(gymnasium.make("hcp_bench/Reacher-v0", **kwargs), kind)


KINDS = [
    "kinematic",
    "kinematic_world",
    "tool_pose",
    "dynamics",
    "lengths",
    "random",
    "robot_index",
    "kinematic+dynamics",
    "kinematic_world+dynamics",
]


@pytest.mark.parametrize("kind", KINDS)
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


@pytest.mark.parametrize("task, split", [("Reacher", "reacher-E"), ("PegInsertion", "peg-fixed-H")])
def test_tool_pose_is_the_achieved_goal_and_the_tool_frame_at_every_step(task, split):
    """`ddpg-her-tool`'s input: the tool point's world position (the env's achieved goal: the
    gripper point, or the peg's bottom) and its frame's rotation, at the simulator's current
    angles, checked against PyBullet's own link state at every step."""
    import pybullet
    from scipy.spatial.transform import Rotation

    env = HardwareObservation(gymnasium.make(f"hcp_bench/{task}-v0", split=split), "tool_pose")
    assert env.observation_space["hardware"].shape == (6,)
    rng = np.random.default_rng(0)
    observation, _ = env.reset(seed=3)
    robot = env.unwrapped.robot
    for step in range(60):
        _, _, _, _, world_position, world_orientation = pybullet.getLinkState(
            robot.body_id, robot.poi_link, computeForwardKinematics=True, physicsClientId=robot.client_id
        )
        pose = observation["hardware"]
        np.testing.assert_allclose(pose[:3], observation["achieved_goal"], atol=1e-9, err_msg=f"step {step}")
        np.testing.assert_allclose(pose[:3], world_position, atol=1e-5, err_msg=f"step {step}")
        tool_frame = Rotation.from_euler("XYZ", pose[3:]).as_matrix()
        bullet_frame = Rotation.from_quat(world_orientation).as_matrix()
        np.testing.assert_allclose(tool_frame, bullet_frame, atol=1e-5, err_msg=f"step {step}")
        observation, *_ = env.step(rng.uniform(-1, 1, env.action_space.shape).astype(np.float32))
    assert np.abs(observation["hardware"] - env.reset(seed=3)[0]["hardware"]).max() > 1e-2  # it moved


def test_combined_kinds_concatenate_their_parts_in_order():
    kinds = ("kinematic+dynamics", "kinematic", "dynamics")
    combined, kinematic, dynamics = (_env(kind, split="reacher-E") for kind in kinds)
    for seed in range(2):
        observation, _ = combined.reset(seed=seed)
        parts = [env.reset(seed=seed)[0]["hardware"] for env in (kinematic, dynamics)]
        np.testing.assert_allclose(observation["hardware"], np.concatenate(parts))
    assert combined.observation_space["hardware"].shape == (48 + 28,)


def test_hopper_true_parameters_are_its_scaled_lengths_and_dynamics():
    """Lengths scaled by reference section 2's ranges (torso 0.40 +- 0.10, thigh 0.45 +- 0.10,
    leg 0.50 +- 0.15, foot 0.39 +- 0.10), padded to 10, then the dynamics vector."""
    env = HardwareObservation(gymnasium.make("hcp_bench/Hopper-v0", split="hopper"), "lengths+dynamics")
    check_env(env, skip_render_check=True)
    observation, _ = env.reset(seed=0)
    spec = env.unwrapped.robot_spec
    nominal_and_spread = {"torso": (0.40, 0.10), "thigh": (0.45, 0.10), "leg": (0.50, 0.15), "foot": (0.39, 0.10)}
    lengths = [(spec.link_lengths[n] - (m - d)) / (2 * d) for n, (m, d) in nominal_and_spread.items()]
    np.testing.assert_allclose(observation["hardware"][:4], lengths)
    scaled = observation["hardware"][:4]
    assert np.all(observation["hardware"][4:10] == 0.0) and np.all((scaled >= 0) & (scaled <= 1))
    np.testing.assert_allclose(observation["hardware"][10:], dynamics_encoding(spec))
    assert observation["observation"].shape == (11,)


def test_a_manipulator_length_the_type_fixes_maps_to_the_middle():
    from hcp_bench.encoding import lengths_encoding
    from tests.conftest import nominal_spec

    vector = lengths_encoding(nominal_spec("J"))
    assert vector[1] == 0.5 and vector.shape == (10,)  # l1_1 is fixed at 0.02 m on type J
    np.testing.assert_allclose(lengths_encoding(nominal_spec("I")), 0.5)


@pytest.mark.parametrize("kind", ["learned", "robot_index+dynamics", "dynamics+dynamics"])
def test_unknown_kind(kind):
    with pytest.raises(ValueError, match="kind"):
        _env(kind, split="reacher-E")
