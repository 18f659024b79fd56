"""A robot's Pinocchio model for the tasks: kinematics of `poi`, gravity, inverse kinematics.

The envs use it for reacher starts, the oracle controller for its control law; it is the same
robot as PyBullet's (same URDF; armature as `model.armature`).
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio

from hcp_bench.robots.spec import RobotSpec
from hcp_bench.sim.model import mass_matrix, pinocchio_model

WORLD_ALIGNED = pinocchio.ReferenceFrame.LOCAL_WORLD_ALIGNED
MAX_STEP = 0.1  # rad per inverse-kinematics iteration
TILT_WEIGHT = 0.05  # m per unit of sin(tilt) when ranking best-effort configurations
STALL_ITERATIONS = 30  # iterations without STALL_GAIN (m) of progress that end an attempt
STALL_GAIN = 1e-6
AXIS_PROGRESS = 1e-3  # least gain in sin(tilt) per iteration that keeps the axis task going
TILT_DAMPING = 0.02  # damped least squares for the axis task: where the free motion turns it little, it moves little
TILT_DAMPING_3 = TILT_DAMPING * np.eye(3)

try:  # numpy's own kernels for np.linalg.inv and .solve, without their per-call checks and error
    # state (a third of the inverse kinematics' time; the same results, bit for bit). The damped
    # matrices here are never singular, which is all that those checks catch.
    from numpy.linalg._umath_linalg import inv as _inverse_kernel
    from numpy.linalg._umath_linalg import solve1 as _solve_kernel

    def _inverse(matrix: np.ndarray) -> np.ndarray:
        return _inverse_kernel(matrix, signature="d->d")

    def _solve(matrix: np.ndarray, vector: np.ndarray) -> np.ndarray:
        return _solve_kernel(matrix, vector, signature="dd->d")

except ImportError:  # pragma: no cover - a numpy without them
    _inverse, _solve = np.linalg.inv, np.linalg.solve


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
        self.joints = [self.model.getJointId(name) for name in spec.actuated_joints]
        self.friction = np.asarray(spec.friction)
        self._identity = np.eye(self.dof)
        self._ik_damping = [1e-4 * np.eye(rows) for rows in range(3 + self.dof + 1)]
        """Damping of the position rows by their number (3, plus one per joint held above a floor)."""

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
        """6 x n Jacobian of `poi` (linear rows first) in world-aligned axes.

        It computes every joint's Jacobian too, which `pinocchio.getJointJacobian` reads after
        it (`computeFrameJacobian` alone leaves them unset, and those read as zero).
        """
        pinocchio.computeJointJacobians(self.model, self.data, q)
        pinocchio.updateFramePlacements(self.model, self.data)
        return pinocchio.getFrameJacobian(self.model, self.data, self.poi, WORLD_ALIGNED)

    def _pose_and_jacobian(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """`poi_pose(q)` and `poi_jacobian(q)` from one kinematics pass (the Jacobians' pass
        places the joints as forward kinematics does, to the last bit), joint placements left
        in `data.oMi`."""
        jacobian = self.poi_jacobian(q)
        pose = self.data.oMf[self.poi]
        return pose.translation.copy(), pose.rotation.copy(), jacobian

    def gravity(self, q: np.ndarray) -> np.ndarray:
        return pinocchio.computeGeneralizedGravity(self.model, self.data, q)

    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        return mass_matrix(self.model, q, self.data)

    def nonlinear_effects(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """Coriolis, centrifugal and gravity torques."""
        return pinocchio.nonLinearEffects(self.model, self.data, q, qd)

    def inverse_kinematics(
        self,
        target: np.ndarray,
        rng: np.random.Generator,
        *,
        initial: np.ndarray | None = None,
        axis: np.ndarray | None = None,
        axis_tolerance: float = 0.0,
        weights: np.ndarray | None = None,
        floor: float | None = None,
        attempts: int = 6,
        tolerance: float = 1e-4,
        iterations: int = 300,
        best_effort: bool = False,
    ) -> np.ndarray | None:
        """A configuration within the joint limits that puts `poi` at `target`, or None.

        With `axis`, `poi`'s z axis should also point along it, within `axis_tolerance` rad
        (turning about it is free), as far as the motion left after the position allows (a
        secondary task).
        `weights` (per joint, >= 0) share the motion out: a joint of weight 0 stays where it
        starts. With `floor`, the origins of the joints after the first and before the last two
        stay above that height (a table under the arm; the wrist may go lower). Damped least
        squares in short steps from `initial` (default q = 0), then from random configurations.
        `best_effort=True` returns the closest configuration found instead of None when no
        attempt reaches `tolerance`.
        """
        weights = np.ones(self.dof) if weights is None else np.asarray(weights, dtype=float)
        axis = None if axis is None else np.asarray(axis, dtype=float)
        starts = [np.zeros(self.dof) if initial is None else np.asarray(initial, dtype=float)]
        starts += [
            np.where(weights > 0, rng.uniform(0.5 * self.lower, 0.5 * self.upper), starts[0])
            for _ in range(attempts - 1)
        ]
        best, best_error = None, np.inf
        for q in starts:
            q = np.clip(q, self.lower, self.upper)
            last_tilt, start_best, stale = np.inf, np.inf, 0
            for _ in range(iterations):
                position, rotation, jacobian = self._pose_and_jacobian(q)
                error = target - position
                rows = jacobian[:3]
                if floor is not None:
                    for joint in self.joints[1:-2]:
                        height = self.data.oMi[joint].translation[2]
                        if height < floor:
                            lift = pinocchio.getJointJacobian(self.model, self.data, joint, WORLD_ALIGNED)[2]
                            error = np.concatenate((error, (floor - height,)))
                            rows = np.concatenate((rows, lift[np.newaxis]))
                tilt = _tilt(rotation[:, 2], axis, axis_tolerance) if axis is not None else np.zeros(3)
                miss, lean = math.sqrt(error @ error), math.sqrt(tilt @ tilt)
                score = miss + TILT_WEIGHT * lean
                if score < best_error:
                    best, best_error = q, score
                if math.hypot(miss, lean) < tolerance:
                    return q
                if miss < tolerance and last_tilt - lean < AXIS_PROGRESS:
                    break  # the axis gains no more: going on would only wander along the position's null space
                stale = 0 if score < start_best - STALL_GAIN else stale + 1
                if stale > STALL_ITERATIONS:
                    break  # no progress from this start (a point out of reach)
                last_tilt, start_best = lean, min(start_best, score)
                # the position (and the floor) first; the axis with what motion is left
                weighted = rows * weights
                gain = weighted.T @ _inverse(weighted @ rows.T + self._ik_damping[len(rows)])
                step = gain @ error
                if axis is not None:
                    free = (self._identity - gain @ rows) * weights
                    turning = jacobian[3:]
                    step += (
                        free @ turning.T @ _solve(turning @ free @ turning.T + TILT_DAMPING_3, tilt - turning @ step)
                    )
                # short steps follow the error down to a solution near the start
                step *= min(1.0, MAX_STEP / (max(map(abs, step.tolist())) + 1e-12))  # np.abs(step).max()
                q = np.minimum(np.maximum(q + step, self.lower), self.upper)  # np.clip, without its overhead
        return best if best_effort else None


def _tilt(direction: np.ndarray, axis: np.ndarray, tolerance: float) -> np.ndarray:
    """Rotation (axis times sine) that turns `direction` to within `tolerance` rad of `axis`."""
    (a, b, c), (x, y, z) = direction.tolist(), axis.tolist()  # floats: numpy's scalars are slower
    turn = np.array([b * z - c * y, c * x - a * z, a * y - b * x])  # np.cross costs 10x more on 3-vectors
    sine = math.sqrt(turn @ turn)
    allowed = math.sin(tolerance)
    cosine = direction @ axis
    if cosine > 0 and sine <= allowed:
        return np.zeros(3)
    if cosine <= 0 or sine < 1e-12:
        return turn
    return turn * (1.0 - allowed / sine)
