"""A robot's Pinocchio model for the tasks: kinematics of `poi`, gravity, inverse kinematics.

The envs use it for reacher starts, the oracle controller for its control law; it is the same
robot as PyBullet's (same URDF; armature as `model.armature`).
"""

from __future__ import annotations

import numpy as np
import pinocchio

from hcp_bench.robots.spec import RobotSpec
from hcp_bench.sim.model import pinocchio_model

WORLD_ALIGNED = pinocchio.ReferenceFrame.LOCAL_WORLD_ALIGNED


class RobotModel:
    """Kinematics and dynamics of one manipulator (`q` in chain order of the actuated joints)."""

    def __init__(self, spec: RobotSpec, tool: str = "gripper") -> None:
        if spec.family != "manipulator":
            raise ValueError(f"RobotModel is for manipulators; {spec.robot_id!r} is a {spec.family}")
        self.spec = spec
        self.model = pinocchio_model(spec, tool)
        self.data = self.model.createData()
        self.poi = self.model.getFrameId("poi")
        self.lower = self.model.lowerPositionLimit.copy()
        self.upper = self.model.upperPositionLimit.copy()
        self.damping = np.asarray(spec.damping)
        self.friction = np.asarray(spec.friction)

    @property
    def dof(self) -> int:
        return self.model.nq

    def poi_pose(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """World position and rotation of `poi`."""
        pinocchio.framesForwardKinematics(self.model, self.data, q)
        pose = self.data.oMf[self.poi]
        return pose.translation.copy(), pose.rotation.copy()

    def poi_position(self, q: np.ndarray) -> np.ndarray:
        return self.poi_pose(q)[0]

    def poi_jacobian(self, q: np.ndarray) -> np.ndarray:
        """6 x n Jacobian of `poi` (linear rows first) in world-aligned axes."""
        return pinocchio.computeFrameJacobian(self.model, self.data, q, self.poi, WORLD_ALIGNED)

    def gravity(self, q: np.ndarray) -> np.ndarray:
        return pinocchio.computeGeneralizedGravity(self.model, self.data, q)

    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        upper = pinocchio.crba(self.model, self.data, q)
        return np.triu(upper) + np.triu(upper, 1).T

    def nonlinear_effects(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """Coriolis, centrifugal and gravity torques."""
        return pinocchio.nonLinearEffects(self.model, self.data, q, qd)

    def inverse_kinematics(
        self,
        target: np.ndarray,
        rng: np.random.Generator,
        *,
        initial: np.ndarray | None = None,
        attempts: int = 6,
        tolerance: float = 1e-4,
        iterations: int = 150,
    ) -> np.ndarray | None:
        """A configuration within the joint limits that puts `poi` at `target`, or None.

        Damped least squares from `initial` (default q = 0), then from random configurations.
        """
        starts = [np.zeros(self.dof) if initial is None else np.asarray(initial, dtype=float)]
        starts += [rng.uniform(0.5 * self.lower, 0.5 * self.upper) for _ in range(attempts - 1)]
        for q in starts:
            q = np.clip(q, self.lower, self.upper)
            for _ in range(iterations):
                error = target - self.poi_position(q)
                if np.linalg.norm(error) < tolerance:
                    return q
                jacobian = self.poi_jacobian(q)[:3]
                step = jacobian.T @ np.linalg.solve(jacobian @ jacobian.T + 1e-4 * np.eye(3), error)
                q = np.clip(q + step, self.lower, self.upper)
        return None
