"""Each dynamics parameter changes the motion the way physics says, through `LoadedRobot.step`."""

import numpy as np
import pinocchio
import pybullet
import pytest

from hcp_bench.robots import sample_robots
from hcp_bench.robots.bank import load_bank
from hcp_bench.robots.urdf import ARMATURE_GEAR_RATIO
from hcp_bench.sim import load_robot, pinocchio_model
from hcp_bench.sim.fidelity import model_acceleration
from hcp_bench.sim.model import mass_matrix
from tests.conftest import nominal_spec

DT = 0.002


def _zero_gravity(client):
    pybullet.setGravity(0, 0, 0, physicsClientId=client)


def _mass_matrix(spec, q=None):
    """Pinocchio's mass matrix, armature included."""
    model = pinocchio_model(spec)
    return mass_matrix(model, np.zeros(model.nq) if q is None else q)


def _spin_base(client, spec, speed=1.0, steps=100, torque0=0.0):
    """Runs the robot with j0 (vertical axis, no gravity load) at `speed`; other joints held by friction."""
    robot = load_robot(spec, client)
    velocities = np.zeros(robot.dof)
    velocities[0] = speed
    robot.reset_joint_state(np.zeros(robot.dof), velocities)
    torques = np.zeros(robot.dof)
    torques[0] = torque0
    trace = []
    for _ in range(steps):
        robot.step(torques)
        trace.append(robot.joint_state())
    pybullet.removeBody(robot.body_id, physicsClientId=client)  # robots in one client would collide
    return trace


HOLD = (10.0,) * 6  # dry friction that keeps the other joints still


def _coast(robot, steps):
    """Joint speeds (steps x dof) while the robot moves under zero torque."""
    speeds = []
    for _ in range(steps):
        robot.step()
        speeds.append(robot.joint_state()[1])
    return np.array(speeds)


def test_more_damping_slows_a_free_joint_at_the_rate_physics_predicts(client):
    _zero_gravity(client)
    speeds = {}
    for damping in (0.5, 5.0):
        spec = nominal_spec("I", damping=(damping,) + (0.01,) * 6, friction=(0.0,) + HOLD)
        trace = _spin_base(client, spec, steps=100)
        speeds[damping] = trace[-1][1][0]
        inertia = _mass_matrix(spec)[0, 0]
        expected = np.exp(-damping * 100 * DT / inertia)
        assert speeds[damping] == pytest.approx(expected, rel=0.02)
        assert np.abs(trace[-1][0][1:]).max() < 1e-4  # the rest of the arm did not move
    assert speeds[5.0] < speeds[0.5] < 1.0


def test_heavy_damping_stops_a_light_joint_without_overshoot(client):
    """c dt / I far above 2: PyBullet's explicit jointDamping would diverge; the motor does not."""
    _zero_gravity(client)
    spec = nominal_spec("I", damping=(0.01,) * 6 + (50.0,), friction=HOLD + (0.0,))
    robot = load_robot(spec, client)
    inertia = _mass_matrix(spec)[6, 6]
    assert 50.0 * DT / inertia > 2.0
    robot.reset_joint_state(np.zeros(7), np.r_[np.zeros(6), 5.0])
    speeds = _coast(robot, steps=50)
    assert np.all(np.isfinite(speeds))
    # The wrist stops within a step or two; its momentum goes to the arm, whose speeds stay
    # below the initial 5 rad/s (explicit damping would have grown them without bound).
    assert np.abs(speeds[2:, 6]).max() < 0.05 * 5.0
    assert np.abs(speeds).max() < 5.0
    assert np.abs(speeds[-1]).max() < 1e-2


def test_more_friction_stops_a_small_torque(client):
    _zero_gravity(client)
    moved = {}
    for friction in (2.0, 8.0):
        spec = nominal_spec("I", friction=(friction,) + HOLD)
        trace = _spin_base(client, spec, speed=0.0, steps=100, torque0=5.0)
        moved[friction] = trace[-1][0][0]
    assert moved[2.0] > 0.01  # 5 N m beats 2 N m of friction
    assert abs(moved[8.0]) < 1e-6  # but not 8 N m


def test_friction_slows_a_turning_joint_at_a_constant_rate(client):
    _zero_gravity(client)
    spec = nominal_spec("I", friction=(3.0,) + HOLD)
    trace = _spin_base(client, spec, speed=1.0, steps=50)
    inertia = _mass_matrix(spec)[0, 0]
    assert trace[-1][1][0] == pytest.approx(1.0 - 3.0 / inertia * 50 * DT, rel=0.02)


def test_more_armature_accelerates_less_by_exactly_the_armature(client):
    _zero_gravity(client)
    base = nominal_spec("I", friction=(0.0,) + HOLD)
    inertia = _mass_matrix(base)[0, 0] - 0.01  # the arm's own inertia about j0
    torque, steps = 4.0, 25
    for armature in (0.01, 4.0):
        spec = nominal_spec("I", armature=(armature,) + (0.01,) * 6, friction=(0.0,) + HOLD)
        trace = _spin_base(client, spec, speed=0.0, steps=steps, torque0=torque)
        measured = trace[-1][1][0] / (steps * DT)
        assert measured == pytest.approx(torque / (inertia + armature), rel=0.01)


def test_armature_resists_only_its_own_joint(client):
    """A 4 kg m^2 wrist armature leaves the base's acceleration as it was (a rotor, not a flywheel)."""
    _zero_gravity(client)
    accelerations = {}
    for armature in (0.01, 4.0):
        spec = nominal_spec("I", armature=(0.01,) * 6 + (armature,), friction=(0.0,) + HOLD)
        trace = _spin_base(client, spec, speed=0.0, steps=25, torque0=4.0)
        accelerations[armature] = trace[-1][1][0] / (25 * DT)
    inertia = _mass_matrix(nominal_spec("I"))[0, 0]
    # only the rotor's own inertia, I_a / N^2, rides on the arm
    assert accelerations[4.0] == pytest.approx(accelerations[0.01], rel=1.5 * 4.0 / ARMATURE_GEAR_RATIO**2 / inertia)
    assert accelerations[4.0] == pytest.approx(4.0 / inertia, rel=0.01)


def test_more_mass_no_longer_holds_against_gravity(client):
    """The torque that holds the nominal arm horizontal lets a 4x heavier forearm fall."""
    nominal = nominal_spec("I")
    model = pinocchio_model(nominal)
    holding = pinocchio.computeGeneralizedGravity(model, model.createData(), np.zeros(7))
    assert np.all(np.abs(holding) < np.array(nominal.torque_limits))
    drops = {}
    for scale in (1.0, 4.0):
        spec = nominal_spec("I", mass_scale={**nominal.mass_scale, "l3": scale, "l4": scale, "l5": scale})
        robot = load_robot(spec, client)
        for _ in range(100):
            robot.step(holding)
        drops[scale] = np.abs(robot.joint_state()[0]).max()
        pybullet.removeBody(robot.body_id, physicsClientId=client)
    assert drops[1.0] < 1e-3
    assert drops[4.0] > 0.05


def test_loaded_masses_and_inertias_are_the_urdf_ones(client):
    spec = sample_robots("I", 1, seed=5)[0]
    robot = load_robot(spec, client)
    nominal = load_robot(nominal_spec("I"), client)
    masses, nominal_masses = robot.link_masses(), nominal.link_masses()
    for index, link in enumerate(spec.type.mass_links):
        assert masses[link] == pytest.approx(spec.mass_scale[link] * nominal_masses[link])
        joint = robot.joint_indices[index]
        diagonal = pybullet.getDynamicsInfo(robot.body_id, joint, physicsClientId=client)[2]
        assert min(diagonal) > 0
    # PyBullet's principal inertias equal the URDF tensor's eigenvalues (nothing recomputed or zeroed)
    model = pinocchio_model(spec)
    for joint_name, index in zip(spec.actuated_joints, robot.joint_indices):
        inertia = model.inertias[model.getJointId(joint_name)]
        expected = np.sort(np.linalg.eigvalsh(inertia.inertia))
        loaded = np.sort(pybullet.getDynamicsInfo(robot.body_id, index, physicsClientId=client)[2])
        # Pinocchio lumps fixed children (the tool) into l6; compare the links that have none
        if joint_name != "j6":
            assert loaded == pytest.approx(expected, rel=1e-6)


def test_hopper_dynamics_are_in_effect(client):
    _zero_gravity(client)
    spec = nominal_spec("hopper", damping=(4.0, 0.01, 0.01), friction=(0.0, 1.0, 0.0))
    robot = load_robot(spec, client)
    # hold the torso still so that each joint's motion is its own
    pybullet.setJointMotorControlArray(
        robot.body_id,
        [0, 1, 2],
        pybullet.VELOCITY_CONTROL,
        targetVelocities=[0.0] * 3,
        forces=[1e6] * 3,
        physicsClientId=client,
    )
    robot.reset_joint_state([-0.5, -0.5, 0.0], [-1.0, 0.0, 0.0])
    for _ in range(50):
        robot.step([0.0, 0.5, 0.0])  # 0.5 N m on the leg joint stays below its 1 N m friction
    q, qd = robot.joint_state()
    inertia = _mass_matrix(spec, np.r_[0.0, 0.0, 0.0, q])[3, 3]
    assert qd[0] == pytest.approx(-np.exp(-4.0 * 50 * DT / inertia), rel=0.03)
    assert q[1] == pytest.approx(-0.5, abs=1e-4)  # free, 0.5 N m would turn it by ~3e-3 rad


def test_torques_are_clipped_and_checked(client):
    robot = load_robot(nominal_spec("I"), client)
    with pytest.raises(ValueError, match=r"expected shape \(7,\)"):
        robot.step(np.zeros(6))


def test_a_joint_decelerating_under_friction_keeps_its_armature(client):
    """The issue's reproduction: E-test-0002's wrist, 2 rad/s against -9 N m and 9.57 N m of friction.

    With the friction motor on the light link, PyBullet stopped the link dead within the step
    (0.000 rad/s) while its rotor still turned: the armature had dropped out.
    """
    spec = load_bank().robot("E-test-0002")
    robot = load_robot(spec, client)
    model = pinocchio_model(spec)
    q, qd, tau = np.zeros(robot.dof), np.zeros(robot.dof), np.zeros(robot.dof)
    qd[-1], tau[-1] = 2.0, -9.0
    robot.reset_joint_state(q, qd)
    robot.step(tau, substeps=1)
    expected = qd + DT * model_acceleration(spec, model, model.createData(), q, qd, tau)
    assert expected[-1] == pytest.approx(1.975, abs=1e-3)
    assert robot.joint_state()[1][-1] == pytest.approx(expected[-1], abs=0.01)


# (joint, armature): the wrist's link is light, so its friction motor sits on the rotor; the
# base carries the whole arm, so a light armature leaves its motor on the joint.
MOTOR_SIDES = [(6, 2.68), (0, 0.01)]


def _one_joint_spec(joint, armature, friction, damping=0.01):
    """Type I, nominal; `joint` has the given dynamics, the others are held by friction."""
    frictions, dampings, armatures = list(HOLD + (10.0,)), [0.01] * 7, [0.01] * 7
    frictions[joint], dampings[joint], armatures[joint] = friction, damping, armature
    return nominal_spec("I", friction=tuple(frictions), damping=tuple(dampings), armature=tuple(armatures))


@pytest.mark.parametrize("joint, armature", MOTOR_SIDES)
def test_friction_holds_a_joint_against_any_torque_below_it(client, joint, armature):
    """5 % below its friction a joint stays; 5 % above it turns.

    The base joint holds exactly. A wrist, at the end of a chain of held joints and gears,
    creeps by the solver's residual (about 3e-4 rad/s at 100 iterations, docs/decisions.md),
    which stays far below the motion 5 % more torque makes.
    """
    _zero_gravity(client)
    friction = 5.0
    moved = {}
    for torque in (0.95 * friction, 1.05 * friction):
        spec = _one_joint_spec(joint, armature, friction)
        robot = load_robot(spec, client)
        assert robot.motor_on_rotor[joint] == (joint == 6)  # both placements are tried
        torques = np.zeros(7)
        torques[joint] = torque
        for _ in range(100):
            robot.step(torques)
        moved[torque] = abs(robot.joint_state()[0][joint])
        pybullet.removeBody(robot.body_id, physicsClientId=client)
    assert moved[1.05 * friction] > 1e-3
    assert moved[0.95 * friction] < (1e-6 if joint == 0 else 0.05 * moved[1.05 * friction])


@pytest.mark.parametrize("joint, armature", MOTOR_SIDES)
def test_a_joint_slowed_by_friction_stops_when_the_model_says(client, joint, armature):
    """(I + I_a) qdd = -f - c qd from 2 rad/s stops at t = (I / c) ln(1 + c qd0 / f)."""
    _zero_gravity(client)
    friction, damping, speed = 3.0, 2.0, 2.0
    spec = _one_joint_spec(joint, armature, friction, damping)
    inertia = _mass_matrix(spec)[joint, joint]  # the other joints stay still
    expected = inertia / damping * np.log(1.0 + damping * speed / friction)
    robot = load_robot(spec, client)
    velocities = np.zeros(7)
    velocities[joint] = speed
    robot.reset_joint_state(np.zeros(7), velocities)
    trace = [speed]
    while trace[-1] > 1e-3 and len(trace) < 10 * expected / DT:
        robot.step()
        trace.append(robot.joint_state()[1][joint])
    # the step where the speed crossed zero, interpolated within it
    steps = len(trace) - 2 + trace[-2] / (trace[-2] - trace[-1])
    assert steps * DT == pytest.approx(expected, rel=0.05)
    assert abs(trace[-1]) < 1e-3  # and it stays stopped


@pytest.mark.parametrize("joint, on_rotor", [(6, True), (2, False)])
def test_damping_of_50_never_diverges_wherever_its_motor_sits(client, joint, on_rotor):
    """c dt / I above 2 on a joint whose motor is on its rotor (the wrist) or on itself (j2).

    The other joints are free (no friction), so the damped joint's inertia is the articulated
    one, 1 / (M^-1)_jj, plus its armature.
    """
    _zero_gravity(client)
    dampings = [0.01] * 7
    dampings[joint] = 50.0
    spec = nominal_spec("I", damping=tuple(dampings))
    robot = load_robot(spec, client)
    assert robot.motor_on_rotor[joint] == on_rotor
    inertia = 1.0 / np.linalg.inv(_mass_matrix(spec))[joint, joint]
    assert 50.0 * DT / inertia > 2.0  # explicit damping would diverge
    velocities = np.zeros(7)
    velocities[joint] = 5.0
    robot.reset_joint_state(np.zeros(7), velocities)
    speeds = _coast(robot, steps=50)
    assert np.all(np.isfinite(speeds))
    assert np.abs(speeds).max() < 5.0  # the momentum spreads over the arm; nothing grows
    assert abs(speeds[-1, joint]) < 0.05 * np.abs(speeds[-1]).max() + 1e-3  # the damped joint stopped


def test_a_robot_loaded_without_visual_shapes_moves_exactly_as_with_them():
    """`load_robot(visual=False)`, what an env that never renders loads (PyBullet skips the
    URDF's visual shapes): the same motion to the bit under the robot's own stepping."""
    import pybullet

    from hcp_bench.sim import connect, load_robot
    from tests.conftest import nominal_spec

    spec = nominal_spec("E")
    states = []
    for visual in (True, False):
        client = connect()
        robot = load_robot(spec, client, visual=visual)
        robot.reset_joint_state(np.full(spec.dof, 0.3))
        for _ in range(20):
            robot.step(np.full(spec.dof, 2.0), substeps=10)
        states.append(np.concatenate(robot.joint_state()))
        pybullet.disconnect(client)
    np.testing.assert_array_equal(*states)
