"""The Pinocchio model of a robot: the same URDF as PyBullet's, with armature as Pinocchio has it.

PyBullet gets the armature through geared rotor links; Pinocchio represents armature itself
(`model.armature`, added to the mass matrix by its algorithms), so its model is rendered
without rotors and carries the spec's armatures instead. Its joints are the actuated joints
in chain order (plus, for the hopper, the planar `rootx`, `rootz`, `rooty` before them).
"""

from __future__ import annotations

import json
from collections import OrderedDict

import numpy as np
import pinocchio

from hcp_bench.robots.spec import RobotSpec
from hcp_bench.robots.urdf import render_urdf

MODELS_KEPT = 8
"""Models kept per process, by spec and tool: a reset builds its robot's model twice otherwise
(the loader's link inertias and the env's inverse kinematics)."""
_models: OrderedDict[tuple[str, str], pinocchio.Model] = OrderedDict()


def pinocchio_model(spec: RobotSpec, tool: str = "gripper") -> pinocchio.Model:
    """The robot's model (shared: the last `MODELS_KEPT` are kept; do not change it)."""
    key = (json.dumps(spec.to_dict(), sort_keys=True), tool)
    model = _models.get(key)
    if model is None:
        model = pinocchio.buildModelFromXML(render_urdf(spec, tool, armature=False))
        armature = np.zeros(model.nv)
        armature[actuated_indices(model, spec)] = spec.armature
        model.armature = armature
        _models[key] = model
    _models.move_to_end(key)
    while len(_models) > MODELS_KEPT:
        _models.popitem(last=False)
    return model


def actuated_indices(model: pinocchio.Model, spec: RobotSpec) -> np.ndarray:
    """Where the actuated joints (chain order) sit in the model's configuration and velocity.

    Every joint of these models has one degree of freedom (revolute or prismatic), so a
    joint's index is the same in `q` and in `v`.
    """
    return np.array([model.joints[model.getJointId(joint)].idx_v for joint in spec.actuated_joints])


def mass_matrix(model: pinocchio.Model, q: np.ndarray, data: pinocchio.Data | None = None) -> np.ndarray:
    """The full (symmetric) joint-space inertia matrix, armature included.

    `pinocchio.crba` fills only the upper triangle.
    """
    upper = pinocchio.crba(model, data or model.createData(), q)
    return np.triu(upper) + np.triu(upper, 1).T
