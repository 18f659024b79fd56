"""HCP-E: the explicit kinematic encoding of a serial chain, computed with Pinocchio.

For the actuated joints J_1..J_n in chain order, with F_0 the base frame, F_k the frame of J_k
(z on the joint axis) and F_ee the point-of-interest frame, all at q = 0:

    p_k = R_{k-1}^T (o_k - o_{k-1}),    r_k = euler_xyz(R_{k-1}^T R_k)

(intrinsic X-Y-Z angles, scipy's "XYZ"). The vector is 7 slots of (p_k, r_k), zero-padded
after the last joint, then (p_ee, r_ee) relative to F_n: 48 numbers.

The `kinematic_world` variant is the authors' per-step form: at the current configuration q,
p_k = o_k - o_{k-1} in world coordinates and r_k the same relative rotation. Its offsets add up
to the tool point's position, so it carries the tool's pose; `tool_pose(q)` is that pose alone
(the tool point's world position and euler_xyz of the tool frame's rotation: 6 numbers), the
input of the `ddpg-her-tool` control.
"""

from __future__ import annotations

import os
import warnings
from pathlib import Path

import numpy as np
import pinocchio
from scipy.spatial.transform import Rotation

from hcp_bench.native_output import captured_stderr
from hcp_bench.robots.spec import RobotSpec
from hcp_bench.robots.types import MAX_JOINTS
from hcp_bench.robots.urdf import render_urdf

SLOT = 6
KINEMATIC_DIM = SLOT * (MAX_JOINTS + 1)
VARIANTS = ("kinematic", "kinematic_world")
TOOL_POSE_DIM = 6


def euler_xyz(rotation: np.ndarray) -> np.ndarray:
    """Intrinsic X-Y-Z Euler angles of a rotation matrix (or of a stack of them, one scipy
    call for all: the per-step vector converts eight each step), with -pi written as +pi."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # gimbal lock: scipy picks a valid triple
        angles = Rotation.from_matrix(rotation).as_euler("XYZ")
    angles[np.abs(angles + np.pi) <= 1e-9] = np.pi
    angles[np.abs(angles) < 1e-12] = 0.0
    return angles


def _parse_urdf(urdf_text: str) -> pinocchio.Model:
    """Pinocchio's model of a URDF; a ValueError with urdfdom's own reason for a bad one
    (which urdfdom would otherwise print to stderr ahead of the error)."""
    with captured_stderr() as printed:
        try:
            return pinocchio.buildModelFromXML(urdf_text)
        except ValueError as error:
            failure = error
    reasons = [line.removeprefix("Error:").strip() for line in printed if not line.startswith("at line")]
    raise ValueError(f"not a valid URDF: {reasons[0] if reasons else failure}") from failure


class KinematicEncoder:
    """The chain of one URDF, ready to encode at q = 0 or at any configuration."""

    def __init__(self, urdf_text: str, ee_link: str = "poi") -> None:
        self.model = _parse_urdf(urdf_text)
        self.data = self.model.createData()
        if not self.model.existFrame(ee_link):
            links = [f.name for f in self.model.frames if f.type == pinocchio.FrameType.BODY]
            raise ValueError(f"ee_link: no link named {ee_link!r} in the URDF; its links: {links}")
        self.ee_frame = self.model.getFrameId(ee_link)
        self.joints = self._chain_joints(self.model.frames[self.ee_frame].parentJoint)
        if len(self.joints) > MAX_JOINTS:
            raise ValueError(
                f"the chain to {ee_link!r} has {len(self.joints)} actuated joints; HCP-E encodes at most {MAX_JOINTS}"
            )
        self._alignments = [self._axis_alignment(j) for j in self.joints]

    def _chain_joints(self, joint: int) -> list[int]:
        chain = []
        while joint > 0:
            if self.model.joints[joint].nv != 1:
                raise ValueError(
                    f"joint {self.model.names[joint]!r} has {self.model.joints[joint].nv} degrees of "
                    "freedom; HCP-E encodes serial chains of 1-DOF joints"
                )
            chain.append(joint)
            joint = self.model.parents[joint]
        return chain[::-1]

    def _axis_alignment(self, joint: int) -> np.ndarray:
        """Rotation from the joint's URDF frame to a frame whose z is the joint axis."""
        q = pinocchio.neutral(self.model)
        jacobian = pinocchio.computeJointJacobian(self.model, self.data, q, joint)
        column = jacobian[:, self.model.joints[joint].idx_v]
        axis = column[3:] if np.linalg.norm(column[3:]) > 1e-9 else column[:3]  # prismatic: linear
        axis = axis / np.linalg.norm(axis)
        if np.allclose(axis, [0.0, 0.0, 1.0]):
            return np.eye(3)
        rotation, _ = Rotation.align_vectors([axis], [[0.0, 0.0, 1.0]])
        return rotation.as_matrix()

    def frames(self, q: np.ndarray | None = None) -> list[tuple[np.ndarray, np.ndarray]]:
        """(origin, rotation) of F_0, F_1..F_n and F_ee in the world at configuration q."""
        q = np.zeros(self.model.nq) if q is None else np.asarray(q, dtype=float)
        pinocchio.framesForwardKinematics(self.model, self.data, q)
        result = [(np.zeros(3), np.eye(3))]
        for joint, alignment in zip(self.joints, self._alignments):
            placement = self.data.oMi[joint]
            result.append((placement.translation.copy(), placement.rotation @ alignment))
        ee = self.data.oMf[self.ee_frame]
        result.append((ee.translation.copy(), ee.rotation.copy()))
        return result

    def encode(self, q: np.ndarray | None = None, world: bool = False) -> np.ndarray:
        """The 48-number vector; `world=True` gives the per-step world-frame variant."""
        frames = self.frames(q)
        offsets, rotations = [], []
        for (o_prev, r_prev), (o, r) in zip(frames[:-1], frames[1:]):
            offsets.append(o - o_prev if world else r_prev.T @ (o - o_prev))
            rotations.append(r_prev.T @ r)
        used = [*range(len(frames) - 2), MAX_JOINTS]  # the chain's joints from slot 0, the tool's slot last
        slots = np.zeros((MAX_JOINTS + 1, SLOT))
        slots[used] = np.concatenate([np.asarray(offsets), euler_xyz(np.asarray(rotations))], axis=1)
        slots[np.abs(slots) < 1e-12] = 0.0  # rounding noise of the frame products, and -0.0
        return slots.reshape(-1)

    def tool_pose(self, q: np.ndarray | None = None) -> np.ndarray:
        """The tool point's world position and its frame's rotation (euler_xyz) at q: 6 numbers."""
        origin, rotation = self.frames(q)[-1]
        pose = np.concatenate([origin, euler_xyz(rotation)])
        pose[np.abs(pose) < 1e-12] = 0.0
        return pose


def kinematic_encoder(
    spec_or_urdf: RobotSpec | str | os.PathLike, ee_link: str = "poi", tool: str = "gripper"
) -> KinematicEncoder:
    """A `KinematicEncoder` for a spec, URDF text or URDF file path."""
    return KinematicEncoder(_urdf_text(spec_or_urdf, tool), ee_link)


def kinematic_encoding(
    spec_or_urdf: RobotSpec | str | os.PathLike,
    *,
    variant: str = "kinematic",
    q: np.ndarray | None = None,
    ee_link: str = "poi",
    tool: str = "gripper",
) -> np.ndarray:
    """HCP-E vector of a robot (48 numbers).

    `spec_or_urdf` is a `RobotSpec` (rendered with `tool`), URDF text, or the path of a URDF
    file of any serial chain whose end link is `ee_link`. `variant="kinematic_world"` gives
    the world-frame form at configuration `q` (default q = 0).
    """
    if variant not in VARIANTS:
        raise ValueError(f"variant: expected one of {list(VARIANTS)}, got {variant!r}")
    encoder = kinematic_encoder(spec_or_urdf, ee_link, tool)
    return encoder.encode(q, world=variant == "kinematic_world")


def _urdf_text(spec_or_urdf: RobotSpec | str | os.PathLike, tool: str) -> str:
    if isinstance(spec_or_urdf, RobotSpec):
        return render_urdf(spec_or_urdf, tool, armature=False)  # no rotor joints: q is the chain's
    text = str(spec_or_urdf)
    if isinstance(spec_or_urdf, os.PathLike) or not text.lstrip().startswith("<"):
        path = Path(text)
        if not path.is_file():
            raise FileNotFoundError(f"no URDF file at {path}")
        return path.read_text()
    return text
