import itertools

import numpy as np
import pybullet
import pytest
from scipy.spatial.transform import Rotation

from hcp_bench.encoding import KINEMATIC_DIM, kinematic_encoder, kinematic_encoding
from hcp_bench.robots import ROBOT_TYPES
from hcp_bench.sim import load_robot
from tests.sim.test_kinematics import PLANAR_ARM

MANIPULATORS = [name for name, kind in ROBOT_TYPES.items() if kind.family == "manipulator"]


def _independent_encoding(spec, client):
    """The HCP-E definition computed from PyBullet's link frames (no Pinocchio)."""
    robot = load_robot(spec, client)

    def frame(link):
        state = pybullet.getLinkState(robot.body_id, link, computeForwardKinematics=True, physicsClientId=client)
        return np.array(state[4]), Rotation.from_quat(state[5]).as_matrix()

    frames = [(np.zeros(3), np.eye(3))] + [frame(j) for j in robot.joint_indices] + [frame(robot.poi_link)]
    slots = np.zeros((8, 6))
    for k in range(1, len(frames)):
        (o0, r0), (o1, r1) = frames[k - 1], frames[k]
        slot = k - 1 if k < len(frames) - 1 else 7
        slots[slot, :3] = r0.T @ (o1 - o0)
        slots[slot, 3:] = Rotation.from_matrix(r0.T @ r1).as_euler("XYZ")
    pybullet.removeBody(robot.body_id, physicsClientId=client)
    return slots


def _assert_same_encoding(vector, slots):
    vector = vector.reshape(8, 6)
    np.testing.assert_allclose(vector[:, :3], slots[:, :3], atol=1e-6)
    # angles agree modulo 2 pi (+pi and -pi are the same rotation)
    difference = np.angle(np.exp(1j * (vector[:, 3:] - slots[:, 3:])))
    np.testing.assert_allclose(difference, 0.0, atol=1e-6)


@pytest.mark.filterwarnings("ignore:Gimbal lock")
@pytest.mark.parametrize("kind", MANIPULATORS)
def test_matches_an_independent_computation(kind, bank, client):
    spec = bank.group(f"{kind}/test")[7]
    vector = kinematic_encoding(spec)
    assert vector.shape == (KINEMATIC_DIM,) == (48,)
    _assert_same_encoding(vector, _independent_encoding(spec, client))


@pytest.mark.parametrize("kind,dof", [("A", 5), ("D", 5), ("E", 6), ("H", 6), ("I", 7)])
def test_slots_are_compacted_and_zero_padded(kind, dof, bank):
    slots = kinematic_encoding(bank.group(f"{kind}/train")[0]).reshape(8, 6)
    for k in range(dof):
        assert np.linalg.norm(slots[k, :3]) > 0.05  # a real offset between successive actuated joints
    assert np.all(slots[dof:7] == 0.0)
    assert np.linalg.norm(slots[7, :3]) > 0.05  # the point of interest after the last joint


def test_type_e_slot_order():
    """E lacks j2: its second slot goes from j1 to j3, with the l1 and l2 offsets combined."""
    from tests.conftest import nominal_spec

    e = kinematic_encoding(nominal_spec("E")).reshape(8, 6)
    i = kinematic_encoding(nominal_spec("I")).reshape(8, 6)
    np.testing.assert_allclose(e[0], i[0])
    np.testing.assert_allclose(e[1], i[1])  # j0 -> j1 is the same
    np.testing.assert_allclose(e[3:6], i[4:7])  # j3 -> j4 ... j5 -> j6 are the same, one slot earlier
    np.testing.assert_allclose(e[7], i[7])
    # j1 -> j3 with j2 fixed at 0: the l1 offset (0, -0.140, 0.1336) then l2's (0, -0.042, 0.263) turned by j2's frame
    np.testing.assert_allclose(e[2, :3], [0.0, -0.140 - 0.263, 0.1336 - 0.042], atol=1e-9)


def test_same_robot_same_vector_and_types_differ(bank):
    vectors = {kind: kinematic_encoding(bank.group(f"{kind}/train")[0]) for kind in MANIPULATORS}
    for kind in MANIPULATORS:
        np.testing.assert_array_equal(kinematic_encoding(bank.group(f"{kind}/train")[0]), vectors[kind])
    for a, b in itertools.combinations(MANIPULATORS, 2):
        assert np.abs(vectors[a] - vectors[b]).max() > 1e-3, (a, b)
    # two robots of one type differ through their lengths
    assert np.abs(kinematic_encoding(bank.group("I/train")[1]) - vectors["I"]).max() > 1e-3


def test_any_serial_chain_urdf_with_a_named_end_link(tmp_path):
    urdf = PLANAR_ARM.format(l1=0.7, l2=0.4).replace('<axis xyz="0 0 1"/>', '<axis xyz="0 1 0"/>', 1)
    path = tmp_path / "arm.urdf"
    path.write_text(urdf)
    slots = kinematic_encoding(path, ee_link="tip").reshape(8, 6)
    # the shoulder turns about y: its frame is the base frame turned so that z lies on y
    np.testing.assert_allclose(slots[0, 3:], [-np.pi / 2, 0.0, 0.0], atol=1e-9)
    np.testing.assert_allclose(slots[1, :3], [0.7, 0.0, 0.0], atol=1e-9)  # elbow seen from the shoulder
    assert np.all(slots[2:7] == 0.0)
    np.testing.assert_allclose(slots[7, :3], [0.4, 0.0, 0.0], atol=1e-9)
    with pytest.raises(ValueError, match="no link named 'hand'"):
        kinematic_encoding(urdf, ee_link="hand")
    with pytest.raises(FileNotFoundError):
        kinematic_encoding(tmp_path / "missing.urdf")


def test_world_variant_follows_the_configuration(bank):
    spec = bank.group("I/train")[3]
    encoder = kinematic_encoder(spec)
    local = encoder.encode().reshape(8, 6)
    world = encoder.encode(world=True).reshape(8, 6)
    frames = encoder.frames()
    for k in range(8):
        if k < 7:
            np.testing.assert_allclose(world[k, :3], frames[k][1] @ local[k, :3], atol=1e-12)
    np.testing.assert_allclose(world[:, 3:], local[:, 3:])
    moved = encoder.encode(np.full(7, 0.3), world=True)
    assert np.abs(moved - world.ravel()).max() > 0.01
    np.testing.assert_allclose(kinematic_encoding(spec, variant="kinematic_world"), world.ravel())
    with pytest.raises(ValueError, match="variant"):
        kinematic_encoding(spec, variant="kinematic_body")
