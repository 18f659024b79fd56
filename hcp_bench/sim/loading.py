"""Loading a `RobotSpec` into PyBullet with every dynamics parameter in effect.

PyBullet ignores URDF `<dynamics>`, reads URDF inertia only with a flag, and integrates
`jointDamping` explicitly (it diverges at our damping values). What works, and what this
module does:

- masses and inertias (with the spec's mass scales) come from the rendered URDF, loaded with
  `URDF_USE_INERTIA_FROM_FILE`, and are checked against PyBullet's view after loading;
- armature: each actuated joint has a rotor link (inertia I_a / N^2 about the joint axis) that
  a JOINT_GEAR constraint turns at N times the joint's speed, so that it resists the joint's
  acceleration with I_a, and only that joint's (see `docs/decisions.md` for the residual);
- damping and dry friction act through a velocity motor with target velocity 0 whose maximum
  force is `friction + damping * |v|`, refreshed before every simulation step. The motor is
  solved implicitly, so it never overshoots: it gives Coulomb friction (it holds the joint
  against any torque below `friction`) plus viscous damping, and stops an overdamped joint.
  It sits on whichever side of the gear carries more inertia: on the joint, or on its rotor
  (with its force divided by N). PyBullet's solver hands momentum across the gear at a rate
  set by the ratio of the two inertias per iteration; a motor on the light side stops that
  side at once and the heavy side's momentum does not follow within the iterations, so the
  armature dropped out whenever friction bit (see `docs/decisions.md#friction-motor`);
- PyBullet's default link damping (0.04) is removed.

The robot therefore owns its stepping: `LoadedRobot.step(torques, substeps)` applies the
torques and refreshes the motors each substep. Stepping the client with a bare
`stepSimulation` leaves the motors at the forces of the last refresh.
"""

from __future__ import annotations

import xml.etree.ElementTree as ElementTree
from dataclasses import dataclass, field

import numpy as np
import pinocchio

from hcp_bench.robots.spec import RobotSpec
from hcp_bench.robots.urdf import ARMATURE_GEAR_RATIO, render_urdf, write_urdf
from hcp_bench.sim.bullet import pybullet
from hcp_bench.sim.model import actuated_indices, mass_matrix, pinocchio_model
from hcp_bench.sim.settings import PhysicsSettings

GRAVITY = -9.81


def connect(settings: PhysicsSettings | None = None) -> int:
    """A new DIRECT PyBullet client with gravity and the integration of `settings`."""
    client_id = pybullet.connect(pybullet.DIRECT)
    configure(client_id, settings)
    return client_id


def configure(client_id: int, settings: PhysicsSettings | None = None) -> None:
    """Gravity, time step and solver sweeps of `settings` (default `PhysicsSettings()`)."""
    settings = settings or PhysicsSettings()
    pybullet.setGravity(0, 0, GRAVITY, physicsClientId=client_id)
    pybullet.setTimeStep(settings.time_step, physicsClientId=client_id)
    pybullet.setPhysicsEngineParameter(
        numSolverIterations=settings.solver_iterations,
        numNonContactInnerIterations=settings.joint_constraint_iterations,
        deterministicOverlappingPairs=1,
        physicsClientId=client_id,
    )


@dataclass
class LoadedRobot:
    """A robot in a PyBullet client. Joint quantities are in chain order of the actuated joints."""

    spec: RobotSpec
    client_id: int
    body_id: int
    joint_indices: tuple[int, ...]
    """PyBullet joint indices of the actuated joints, in chain order."""
    torque_limits: np.ndarray
    """N m per actuated joint."""
    poi_link: int
    """PyBullet link index of the point of interest (`poi`)."""
    tool: str
    urdf_path: str
    rotor_indices: tuple[int, ...] = ()
    """PyBullet joint indices of the armature rotors, one per actuated joint."""
    motor_on_rotor: tuple[bool, ...] = ()
    """Per actuated joint, whether its friction and damping motor sits on the rotor (the side
    of the gear with more inertia) instead of the joint."""
    joints: dict[str, int] = field(default_factory=dict)
    """Every joint's PyBullet index by name (fixed ones and the hopper's root joints too)."""
    links: dict[str, int] = field(default_factory=dict)
    """Every link's PyBullet index by name (the base link is -1 and not listed)."""

    def __post_init__(self) -> None:
        # plain lists: refresh_joint_motors runs every substep, where numpy's per-call cost shows
        on_rotor = self.motor_on_rotor or (False,) * self.dof
        # a torque on the rotor reaches the joint N times larger
        scales = [1.0 / ARMATURE_GEAR_RATIO if rotor else 1.0 for rotor in on_rotor]
        self._motor_terms = [
            (float(friction) * scale, float(damping) * scale)
            for friction, damping, scale in zip(self.spec.friction, self.spec.damping, scales)
        ]
        self._motor_joints = [
            rotor if on else joint for joint, rotor, on in zip(self.joint_indices, self.rotor_indices, on_rotor)
        ]
        self._zeros = [0.0] * len(self.joint_indices)
        self.refresh_joint_motors()

    @property
    def dof(self) -> int:
        return len(self.joint_indices)

    def joint_state(self) -> tuple[np.ndarray, np.ndarray]:
        """Positions (rad) and velocities (rad/s) of the actuated joints."""
        states = pybullet.getJointStates(self.body_id, self.joint_indices, physicsClientId=self.client_id)
        return np.array([s[0] for s in states]), np.array([s[1] for s in states])

    def reset_joint_state(self, positions, velocities=None) -> None:
        """Teleports the actuated joints (no dynamics) and refreshes the friction motors."""
        velocities = np.zeros(self.dof) if velocities is None else velocities
        for index, q, qd in zip(self.joint_indices, positions, velocities):
            pybullet.resetJointState(self.body_id, index, float(q), float(qd), physicsClientId=self.client_id)
        for index, q, qd in zip(self.rotor_indices, positions, velocities):
            # the rotor turns with its gear: a rotor at rest would take the joint's momentum
            ratio = -ARMATURE_GEAR_RATIO
            pybullet.resetJointState(
                self.body_id, index, float(ratio * q), float(ratio * qd), physicsClientId=self.client_id
            )
        self.refresh_joint_motors()

    def refresh_joint_motors(self) -> None:
        """Sets each joint's friction motor to `friction + damping * |v|` for the next step.

        `v` is the joint's speed; a motor on the rotor gets the force divided by N.
        """
        states = pybullet.getJointStates(self.body_id, self.joint_indices, physicsClientId=self.client_id)
        forces = [friction + damping * abs(state[1]) for (friction, damping), state in zip(self._motor_terms, states)]
        pybullet.setJointMotorControlArray(
            self.body_id,
            self._motor_joints,
            pybullet.VELOCITY_CONTROL,
            targetVelocities=self._zeros,
            forces=forces,
            physicsClientId=self.client_id,
        )

    def step(self, torques=None, substeps: int = 1) -> None:
        """Applies `torques` (N m, clipped to the limits) for `substeps` simulation steps."""
        torques = np.zeros(self.dof) if torques is None else np.asarray(torques, dtype=float)
        if torques.shape != (self.dof,):
            raise ValueError(f"torques: expected shape ({self.dof},), got {torques.shape}")
        torques = np.clip(torques, -self.torque_limits, self.torque_limits).tolist()
        for _ in range(substeps):
            self.refresh_joint_motors()
            pybullet.setJointMotorControlArray(
                self.body_id,
                self.joint_indices,
                pybullet.TORQUE_CONTROL,
                forces=torques,
                physicsClientId=self.client_id,
            )
            pybullet.stepSimulation(physicsClientId=self.client_id)

    def poi_position(self) -> np.ndarray:
        """World position of the point of interest (end effector, peg bottom or foot)."""
        state = pybullet.getLinkState(
            self.body_id, self.poi_link, computeForwardKinematics=True, physicsClientId=self.client_id
        )
        return np.array(state[4])

    def link_masses(self) -> dict[str, float]:
        """PyBullet's masses of the named links, as loaded."""
        return {
            name: pybullet.getDynamicsInfo(self.body_id, index, physicsClientId=self.client_id)[0]
            for name, index in self.links.items()
        }


def load_robot(
    spec: RobotSpec,
    client_id: int,
    tool: str = "gripper",
    *,
    base_position=(0.0, 0.0, 0.0),
    urdf_directory=None,
    visual: bool = True,
) -> LoadedRobot:
    """Loads `spec` into the client; its dynamics are in effect under `LoadedRobot.step`.
    `visual=False` leaves out the visual shapes (an env that never renders: a third of the
    load's time), which change nothing of the physics."""
    path = write_urdf(spec, tool, urdf_directory)
    flags = pybullet.URDF_USE_INERTIA_FROM_FILE | (0 if visual else pybullet.URDF_IGNORE_VISUAL_SHAPES)
    body_id = pybullet.loadURDF(
        str(path),
        basePosition=list(base_position),
        useFixedBase=True,
        flags=flags,
        physicsClientId=client_id,
    )
    infos = [
        pybullet.getJointInfo(body_id, j, physicsClientId=client_id)
        for j in range(pybullet.getNumJoints(body_id, physicsClientId=client_id))
    ]
    names = {info[1].decode(): info[0] for info in infos}
    links = {info[12].decode(): info[0] for info in infos}
    for link in range(-1, len(infos)):
        pybullet.changeDynamics(
            body_id, link, linearDamping=0.0, angularDamping=0.0, jointDamping=0.0, physicsClientId=client_id
        )
    # Free every joint of its default velocity motor (the hopper's root joints included).
    pybullet.setJointMotorControlArray(
        body_id,
        list(names.values()),
        pybullet.VELOCITY_CONTROL,
        forces=[0.0] * len(names),
        physicsClientId=client_id,
    )
    _check_inertia(spec, tool, body_id, links, client_id)
    for joint in spec.actuated_joints:
        _gear_rotor(body_id, names[joint], links[f"{joint}_rotor"], client_id)
    link_inertias = joint_link_inertias(spec, tool)
    return LoadedRobot(
        spec=spec,
        client_id=client_id,
        body_id=body_id,
        joint_indices=tuple(names[j] for j in spec.actuated_joints),
        torque_limits=np.asarray(spec.torque_limits, dtype=float),
        poi_link=links["poi"],
        tool=tool,
        urdf_path=str(path),
        rotor_indices=tuple(names[f"{j}_rotor"] for j in spec.actuated_joints),
        motor_on_rotor=tuple(bool(a > i) for a, i in zip(spec.armature, link_inertias)),
        joints=names,
        links=links,
    )


def joint_link_inertias(spec: RobotSpec, tool: str = "gripper") -> np.ndarray:
    """Per actuated joint, the inertia its own link shows about it, armature left out.

    That is 1 / (M^-1)_jj at q = 0: the inertia the solver sees when it pushes that joint alone
    with the rest of the robot free, as it does with the joint's motor row. Compared with the
    armature, it says which side of the gear is heavier.
    """
    model = pinocchio_model(spec, tool)
    inverse = np.linalg.inv(mass_matrix(model, pinocchio.neutral(model)) - np.diag(model.armature))
    columns = actuated_indices(model, spec)
    return 1.0 / inverse[columns, columns]


def _gear_rotor(body_id: int, joint_link: int, rotor_link: int, client_id: int) -> None:
    """Makes the rotor turn at -N times the joint's speed (N = ARMATURE_GEAR_RATIO).

    The constraint acts on velocities only (erp 0), so the rotor's angle does not matter.
    """
    pybullet.changeDynamics(body_id, rotor_link, maxJointVelocity=1e5, physicsClientId=client_id)
    constraint = pybullet.createConstraint(
        body_id,
        joint_link,
        body_id,
        rotor_link,
        pybullet.JOINT_GEAR,
        jointAxis=[0, 0, 1],
        parentFramePosition=[0, 0, 0],
        childFramePosition=[0, 0, 0],
        physicsClientId=client_id,
    )
    pybullet.changeConstraint(
        constraint, gearRatio=1.0 / ARMATURE_GEAR_RATIO, maxForce=1e6, erp=0.0, physicsClientId=client_id
    )


def _check_inertia(spec: RobotSpec, tool: str, body_id: int, links: dict[str, int], client_id: int) -> None:
    """Fails loudly where PyBullet did not take the URDF's mass or zeroed an inertia tensor."""
    inertials = {}
    for link in ElementTree.fromstring(render_urdf(spec, tool)).iter("link"):
        inertial = link.find("inertial")
        if inertial is not None:
            inertials[link.get("name")] = float(inertial.find("mass").get("value"))
    for name, index in links.items():
        mass, _, diagonal = pybullet.getDynamicsInfo(body_id, index, physicsClientId=client_id)[:3]
        expected = inertials.get(name, 0.0)
        if not abs(mass - expected) <= 1e-9 + 1e-6 * abs(expected):  # np.isclose's test, at a 30th of its cost
            raise RuntimeError(f"{spec.robot_id}: PyBullet loaded link {name!r} with mass {mass}, URDF says {expected}")
        if expected > 0 and min(diagonal) <= 0:
            raise RuntimeError(
                f"{spec.robot_id}: PyBullet zeroed the inertia of link {name!r} ({diagonal}); "
                "the tensor breaks the triangle inequality"
            )
