"""Robots outside hcp-bench: the portable URDF in Pinocchio and raw PyBullet, the MJCF in MuJoCo."""

import xml.etree.ElementTree as ElementTree

import numpy as np
import pinocchio
import pybullet
import pytest

from hcp_bench.robots import sample_robots
from hcp_bench.robots.export import export_robot, mjcf, portable_urdf, urdf_to_mjcf
from hcp_bench.sim import PhysicsSettings, pinocchio_model
from hcp_bench.sim.model import mass_matrix

TIME_STEP = PhysicsSettings().time_step
TYPES = ("A", "E", "I", "J", "fetch_like", "hopper")
ROOT_JOINTS = {"manipulator": (), "hopper": ("rootx", "rootz", "rooty")}


def _robots():
    for kind in TYPES:
        spec = sample_robots(kind, 1, seed=3)[0]
        for tool in ("gripper", "peg") if spec.family == "manipulator" else ("gripper",):
            yield spec, tool


ROBOTS = list(_robots())
IDS = [f"{spec.robot_id}-{tool}" for spec, tool in ROBOTS]


def _joints(spec) -> tuple[str, ...]:
    """Every moving joint: the hopper's planar root joints, then the actuated ones."""
    return ROOT_JOINTS[spec.family] + spec.actuated_joints


def _random_q(spec, rng) -> dict[str, float]:
    return {name: float(rng.uniform(-1.0, 1.0)) for name in _joints(spec)}


def _pinocchio_q(model, q: dict[str, float]) -> np.ndarray:
    values = pinocchio.neutral(model)
    for name, value in q.items():
        values[model.joints[model.getJointId(name)].idx_q] = value
    return values


def _poi_frame(model, q: np.ndarray) -> pinocchio.SE3:
    data = model.createData()
    pinocchio.framesForwardKinematics(model, data, q)
    return data.oMf[model.getFrameId("poi")]


@pytest.mark.parametrize("spec,tool", ROBOTS, ids=IDS)
def test_portable_urdf_has_no_rotors_and_carries_damping_and_friction(spec, tool):
    text = portable_urdf(spec, tool)
    assert "_rotor" not in text
    model = pinocchio.buildModelFromXML(text)
    assert model.nq == model.nv == spec.dof + len(ROOT_JOINTS[spec.family])
    joints = {joint.get("name"): joint for joint in ElementTree.fromstring(text).iter("joint")}
    for name, damping, friction, armature in zip(spec.actuated_joints, spec.damping, spec.friction, spec.armature):
        assert joints[name].find("dynamics").attrib == {"damping": repr(damping), "friction": repr(friction)}
        index = model.joints[model.getJointId(name)].idx_v
        assert (model.damping[index], model.friction[index]) == (damping, friction)
        assert f"{name}: {armature!r}" in text  # named in the comment


@pytest.mark.parametrize("spec,tool", ROBOTS, ids=IDS)
def test_portable_urdf_loads_in_raw_pybullet(spec, tool, tmp_path):
    path = tmp_path / f"{spec.robot_id}.urdf"
    path.write_text(portable_urdf(spec, tool))
    client = pybullet.connect(pybullet.DIRECT)
    try:
        body = pybullet.loadURDF(str(path), useFixedBase=True, physicsClientId=client)
        count = pybullet.getNumJoints(body, physicsClientId=client)
        infos = [pybullet.getJointInfo(body, j, physicsClientId=client) for j in range(count)]
    finally:
        pybullet.disconnect(client)
    moving = [info[1].decode() for info in infos if info[2] != pybullet.JOINT_FIXED]
    assert moving == list(_joints(spec))
    assert "poi" in {info[12].decode() for info in infos}


@pytest.mark.parametrize("spec,tool", ROBOTS, ids=IDS)
def test_portable_urdf_has_the_kinematics_of_hcp_bench_model(spec, tool):
    portable = pinocchio.buildModelFromXML(portable_urdf(spec, tool))
    ours = pinocchio_model(spec, tool)
    rng = np.random.default_rng(0)
    for _ in range(5):
        q = _random_q(spec, rng)
        expected = _poi_frame(ours, _pinocchio_q(ours, q))
        frame = _poi_frame(portable, _pinocchio_q(portable, q))
        np.testing.assert_allclose(frame.translation, expected.translation, atol=1e-12)
        np.testing.assert_allclose(frame.rotation, expected.rotation, atol=1e-12)


def _mujoco_model(spec, tool):
    mujoco = pytest.importorskip("mujoco")
    return mujoco, mujoco.MjModel.from_xml_string(mjcf(spec, tool, time_step=TIME_STEP))


def _mujoco_data(mujoco, model, q: dict[str, float], qd: dict[str, float] | None = None):
    data = mujoco.MjData(model)
    for name, value in q.items():
        data.qpos[model.joint(name).qposadr[0]] = value
    for name, value in (qd or {}).items():
        data.qvel[model.joint(name).dofadr[0]] = value
    return data


@pytest.mark.parametrize("spec,tool", ROBOTS, ids=IDS)
def test_mjcf_has_the_spec_joints_dynamics_motors_and_masses(spec, tool):
    mujoco, model = _mujoco_model(spec, tool)
    assert [model.joint(j).name for j in range(model.njnt)] == list(_joints(spec))
    for name, damping, friction, armature in zip(spec.actuated_joints, spec.damping, spec.friction, spec.armature):
        dof = model.joint(name).dofadr[0]
        assert (model.dof_damping[dof], model.dof_frictionloss[dof], model.dof_armature[dof]) == (
            damping,
            friction,
            armature,
        )
    assert [model.actuator(a).name for a in range(model.nu)] == list(spec.actuated_joints)
    limits = np.asarray(spec.torque_limits)
    np.testing.assert_array_equal(model.actuator_ctrlrange, np.stack([-limits, limits], axis=1))
    urdf = ElementTree.fromstring(portable_urdf(spec, tool))
    urdf_mass = sum(float(mass.get("value")) for mass in urdf.iter("mass"))
    assert model.body_mass.sum() == pytest.approx(urdf_mass, rel=1e-12)
    assert model.site("poi").bodyid[0] == model.body("poi").id
    assert model.opt.timestep == TIME_STEP == 0.002
    np.testing.assert_array_equal(model.opt.gravity, [0, 0, -9.81])


@pytest.mark.parametrize("spec,tool", ROBOTS, ids=IDS)
def test_mjcf_poi_matches_pinocchio(spec, tool):
    mujoco, model = _mujoco_model(spec, tool)
    ours = pinocchio_model(spec, tool)
    rng = np.random.default_rng(1)
    for _ in range(5):
        q = _random_q(spec, rng)
        data = _mujoco_data(mujoco, model, q)
        mujoco.mj_kinematics(model, data)
        expected = _poi_frame(ours, _pinocchio_q(ours, q))
        np.testing.assert_allclose(data.site("poi").xpos, expected.translation, atol=1e-12)
        np.testing.assert_allclose(data.body("poi").xmat.reshape(3, 3), expected.rotation, atol=1e-12)


@pytest.mark.parametrize("spec,tool", ROBOTS, ids=IDS)
def test_mjcf_mass_matrix_and_bias_forces_match_pinocchio(spec, tool):
    """Inertias (turned into each body's frame), armature, Coriolis and gravity, all at once."""
    mujoco, model = _mujoco_model(spec, tool)
    ours = pinocchio_model(spec, tool)
    order = [ours.joints[ours.getJointId(name)].idx_v for name in _joints(spec)]
    rng = np.random.default_rng(2)
    for _ in range(3):
        q, qd = _random_q(spec, rng), _random_q(spec, rng)
        data = _mujoco_data(mujoco, model, q, qd)
        mujoco.mj_forward(model, data)
        full = np.zeros((model.nv, model.nv))
        if hasattr(data, "qM"):  # mujoco 3
            mujoco.mj_fullM(model, full, data.qM)
        else:
            mujoco.mj_fullM(model, data, full)
        q_pin, qd_pin = _pinocchio_q(ours, q), _pinocchio_q(ours, qd)
        expected_mass = mass_matrix(ours, q_pin)[np.ix_(order, order)]
        expected_bias = pinocchio.rnea(ours, ours.createData(), q_pin, qd_pin, np.zeros(ours.nv))[order]
        np.testing.assert_allclose(full, expected_mass, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(data.qfrc_bias, expected_bias, rtol=1e-9, atol=1e-9)


def test_a_massless_link_between_moving_joints_passes_its_joint_on():
    """MuJoCo refuses a moving body without mass: the hopper's sliders become torso joints, as in Gym."""
    spec = sample_robots("hopper", 1, seed=0)[0]
    body = ElementTree.fromstring(mjcf(spec, time_step=TIME_STEP)).find("worldbody/body")
    assert body.get("name") == "torso"
    assert [joint.get("name") for joint in body.findall("joint")] == list(ROOT_JOINTS["hopper"])


def test_export_formats_and_errors():
    spec = sample_robots("E", 1, seed=0)[0]
    assert export_robot(spec, "urdf", time_step=TIME_STEP) == (".urdf", portable_urdf(spec))
    peg = mjcf(spec, "peg", time_step=TIME_STEP)
    assert export_robot(spec, "mjcf", tool="peg", time_step=TIME_STEP) == (".xml", peg)
    with pytest.raises(ValueError, match="format: expected one of \\['urdf', 'mjcf'\\], got 'sdf'"):
        export_robot(spec, "sdf", time_step=TIME_STEP)
    with pytest.raises(ValueError, match="armature: no joints named \\['j9'\\]"):
        urdf_to_mjcf(portable_urdf(spec), {"j9": 1.0}, time_step=TIME_STEP)
    with pytest.raises(ValueError, match="time_step: expected seconds > 0, got 0"):
        mjcf(spec, time_step=0)


def test_the_mjcf_steps_at_the_time_step_it_is_given():
    """The caller's physics settings set it (robots/ knows no simulator): another step, another option."""
    spec = sample_robots("E", 1, seed=0)[0]
    option = ElementTree.fromstring(mjcf(spec, time_step=0.001)).find("option")
    assert option.get("timestep") == "0.001" and option.get("integrator") == "implicitfast"


def test_the_robots_package_imports_no_simulator():
    """`hcp_bench.robots` (export included) stands on nothing of ours: no PyBullet, Pinocchio or sim."""
    import subprocess
    import sys

    code = (
        "import sys, hcp_bench.robots, hcp_bench.robots.export, hcp_bench.robots.urdf\n"
        "loaded = [m for m in ('pybullet', 'pinocchio', 'hcp_bench.sim', 'hcp_bench.encoding') if m in sys.modules]\n"
        "from hcp_bench.robots import sample_robots\n"
        "from hcp_bench.robots.export import mjcf\n"
        "mjcf(sample_robots('E', 1, seed=0)[0], time_step=0.002)\n"
        "loaded += [m for m in ('pybullet', 'pinocchio', 'hcp_bench.sim') if m in sys.modules]\n"
        "print(sorted(set(loaded)))"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert result.stdout.strip() == "[]"
