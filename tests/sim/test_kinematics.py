"""Pinocchio and PyBullet agree on the rendered robots, and a planar arm matches the closed form."""

import numpy as np
import pinocchio
import pybullet
import pytest

from hcp_bench.encoding import KinematicEncoder, kinematic_encoder
from hcp_bench.robots import ROBOT_TYPES
from hcp_bench.sim import load_robot, pinocchio_model


@pytest.mark.parametrize("kind", list(ROBOT_TYPES))
@pytest.mark.parametrize("tool", ["gripper", "peg"])
def test_poi_from_pinocchio_equals_pybullet(kind, tool, bank, client):
    if kind == "hopper" and tool == "peg":
        pytest.skip("the hopper has no tool")
    rng = np.random.default_rng(0)
    for spec in bank.group(f"{kind}/test")[:3]:
        robot = load_robot(spec, client, tool)
        model = pinocchio_model(spec, tool)
        data = model.createData()
        poi = model.getFrameId("poi")
        # Pinocchio's joints are the actuated ones (plus the hopper's three planar ones)
        assert model.nq == spec.dof + (3 if spec.family == "hopper" else 0)
        all_joints = [model.names[i] for i in range(1, model.njoints)]
        name_to_index = {
            pybullet.getJointInfo(robot.body_id, j, physicsClientId=client)[1].decode(): j
            for j in range(pybullet.getNumJoints(robot.body_id, physicsClientId=client))
        }
        for _ in range(5):
            q = rng.uniform(-1.5, 1.5, model.nq)
            for name, value in zip(all_joints, q):
                pybullet.resetJointState(robot.body_id, name_to_index[name], value, physicsClientId=client)
            pinocchio.framesForwardKinematics(model, data, q)
            np.testing.assert_allclose(robot.poi_position(), data.oMf[poi].translation, atol=1e-6)
        pybullet.removeBody(robot.body_id, physicsClientId=client)


PLANAR_ARM = """<?xml version="1.0"?>
<robot name="planar">
  <link name="base"/>
  <joint name="shoulder" type="revolute">
    <parent link="base"/><child link="upper"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="10" velocity="10"/>
  </joint>
  <link name="upper">
    <inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="elbow" type="revolute">
    <parent link="upper"/><child link="lower"/>
    <origin xyz="{l1} 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="10" velocity="10"/>
  </joint>
  <link name="lower">
    <inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="tip_mount" type="fixed">
    <parent link="lower"/><child link="tip"/><origin xyz="{l2} 0 0" rpy="0 0 0"/>
  </joint>
  <link name="tip"/>
</robot>
"""


def test_two_link_planar_arm_matches_the_closed_form(tmp_path, client):
    l1, l2 = 0.7, 0.4
    urdf = PLANAR_ARM.format(l1=l1, l2=l2)
    encoder = KinematicEncoder(urdf, ee_link="tip")
    path = tmp_path / "planar.urdf"
    path.write_text(urdf)
    body = pybullet.loadURDF(str(path), useFixedBase=True, physicsClientId=client)
    for q1, q2 in np.random.default_rng(1).uniform(-3, 3, (10, 2)):
        expected = [l1 * np.cos(q1) + l2 * np.cos(q1 + q2), l1 * np.sin(q1) + l2 * np.sin(q1 + q2), 0.0]
        np.testing.assert_allclose(encoder.frames(np.array([q1, q2]))[-1][0], expected, atol=1e-12)
        pybullet.resetJointState(body, 0, q1, physicsClientId=client)
        pybullet.resetJointState(body, 1, q2, physicsClientId=client)
        tip = pybullet.getLinkState(body, 2, computeForwardKinematics=True, physicsClientId=client)[4]
        np.testing.assert_allclose(tip, expected, atol=1e-6)


def test_arm_points_along_x_at_q_zero_and_peg_hangs_down(bank):
    spec = bank.group("I/train")[0]
    gripper = kinematic_encoder(spec, tool="gripper").frames()
    origins = np.array([origin for origin, _ in gripper])
    shoulder_height = origins[2][2]
    assert np.allclose(origins[2:-1, 2], shoulder_height)  # j1 .. j6 all at shoulder height
    assert origins[-1][2] == pytest.approx(shoulder_height + 0.003)  # the gripper's reference point
    assert np.all(np.diff(origins[2:, 0]) > 0)  # each joint further along +x
    peg = kinematic_encoder(spec, tool="peg").frames()[-1][0]
    assert peg[2] == pytest.approx(shoulder_height - 0.12, abs=1e-9)  # the peg's bottom below the wrist
