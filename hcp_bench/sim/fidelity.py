"""How closely PyBullet's motion under `LoadedRobot.step` follows the rigid-body model.

The model is Pinocchio's articulated-body algorithm on `pinocchio_model(spec)` (armature
included) with the joint torques `tau - damping * qd - friction * sign(qd)`. A sample starts
from `reset_joint_state(q, qd)` with |q| <= 0.3 rad and every joint moving (0.2 <= |qd| <= 0.5
rad/s), applies random torques within the limits for one simulation step and compares the
joint accelerations `(qd1 - qd0) / dt`. Samples where the model says a joint would stop
within the step are left out: dry friction is set-valued there, and either answer is right.
Starts stay 0.05 rad inside the joint limits. A hopper's planar root starts at rest in the
air, at its standing height.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable

import numpy as np
import pinocchio

from hcp_bench.robots.hopper_geometry import ROOT_JOINTS, standing_height
from hcp_bench.robots.spec import RobotSpec
from hcp_bench.sim.bullet import pybullet
from hcp_bench.sim.loading import connect, load_robot
from hcp_bench.sim.model import actuated_indices, pinocchio_model
from hcp_bench.sim.settings import PhysicsSettings

MAX_START_ANGLE = 0.3
"""rad: the largest |q| of a sample's start."""
LIMIT_MARGIN = 0.05
"""rad: how far inside its joint limits a start stays, so that no limit acts within the step."""
LOW_FRICTION_DAMPING = 0.01
"""Damping of the `without_friction` case, N m s / rad (the family's lowest)."""


def without_friction(spec: RobotSpec) -> RobotSpec:
    """`spec` with no dry friction and the lowest damping: armature and masses only."""
    return dataclasses.replace(spec, friction=(0.0,) * spec.dof, damping=(LOW_FRICTION_DAMPING,) * spec.dof)


def model_acceleration(spec: RobotSpec, model, data, q, qd, tau, root_q=None) -> np.ndarray:
    """Pinocchio's accelerations of the actuated joints with viscous damping and sliding friction.

    `q`, `qd` and `tau` are the actuated joints'; a hopper's root joints (`root_q`, default 0)
    are at rest and unactuated.
    """
    damping, friction = np.asarray(spec.damping), np.asarray(spec.friction)
    actuated = actuated_indices(model, spec)
    q_full, qd_full, tau_full = np.zeros(model.nq), np.zeros(model.nv), np.zeros(model.nv)
    if root_q is not None:
        q_full[np.setdiff1d(np.arange(model.nv), actuated)] = root_q
    q_full[actuated], qd_full[actuated] = q, qd
    tau_full[actuated] = tau - damping * qd - friction * np.sign(qd)
    return pinocchio.aba(model, data, q_full, qd_full, tau_full)[actuated]


def _start_range(spec: RobotSpec, model) -> tuple[np.ndarray, np.ndarray]:
    """|q| <= 0.3 rad, kept 0.05 rad inside the joint limits (the hopper's knee ends at 0)."""
    columns = actuated_indices(model, spec)
    low = np.maximum(-MAX_START_ANGLE, model.lowerPositionLimit[columns] + LIMIT_MARGIN)
    high = np.minimum(MAX_START_ANGLE, model.upperPositionLimit[columns] - LIMIT_MARGIN)
    return low, high


def _root_configuration(spec: RobotSpec, robot) -> np.ndarray | None:
    """Puts a hopper's planar root at rest at its standing height; None for a manipulator."""
    if spec.family != "hopper":
        return None
    root = np.array([0.0, standing_height(spec), 0.0])
    for name, value in zip(ROOT_JOINTS, root):
        pybullet.resetJointState(robot.body_id, robot.joints[name], value, 0.0, physicsClientId=robot.client_id)
    return root


def acceleration_errors(
    specs: Iterable[RobotSpec],
    *,
    states: int = 5,
    seed: int = 0,
    settings: PhysicsSettings | None = None,
) -> np.ndarray:
    """Relative errors `|qdd_pybullet - qdd_model| / |qdd_model|` (vector norms), one per kept sample."""
    settings = settings or PhysicsSettings()
    rng = np.random.default_rng(seed)
    errors = []
    for spec in specs:
        client = connect(settings)
        try:
            robot = load_robot(spec, client)
            model = pinocchio_model(spec)
            data = model.createData()
            low, high = _start_range(spec, model)
            for _ in range(states):
                q = rng.uniform(low, high)
                qd = rng.uniform(0.2, 0.5, spec.dof) * rng.choice([-1.0, 1.0], spec.dof)
                tau = rng.uniform(-1.0, 1.0, spec.dof) * robot.torque_limits
                robot.reset_joint_state(q, qd)
                root_q = _root_configuration(spec, robot)
                robot.step(tau, substeps=1)
                measured = (robot.joint_state()[1] - qd) / settings.time_step
                expected = model_acceleration(spec, model, data, q, qd, tau, root_q)
                if np.any(qd * (qd + expected * settings.time_step) <= 0):
                    continue
                errors.append(np.linalg.norm(measured - expected) / np.linalg.norm(expected))
        finally:
            pybullet.disconnect(client)
    return np.asarray(errors)


def summary(errors: np.ndarray) -> dict[str, float]:
    """Median, 90th percentile and largest error, and the number of samples."""
    return {
        "median": float(np.median(errors)),
        "p90": float(np.percentile(errors, 90)),
        "max": float(np.max(errors)),
        "samples": len(errors),
    }
