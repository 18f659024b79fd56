"""Robots for use outside hcp-bench: a portable URDF and an MJCF file for MuJoCo.

`render_urdf` gives the text that `hcp_bench.sim.load_robot` needs, with a geared rotor link
per actuated joint to emulate armature in PyBullet. Other tools should not see those rotors:

- `portable_urdf(spec, tool)` is the robot alone (its joints are the chain's: `nq` = DOF for a
  manipulator in Pinocchio), each actuated joint with `<dynamics damping=".." friction=".."/>`
  from the spec. URDF has no armature; the values are named in a comment and stay in the
  spec's JSON. Pinocchio reads the damping and friction (`model.damping`, `model.friction`);
  PyBullet ignores them (`load_robot` is what puts them in effect there).
- `mjcf(spec, tool, time_step=...)` is the same robot as MJCF, with MuJoCo's own joint
  `armature`, `damping` and `frictionloss`, a motor per actuated joint (control range = torque
  limit) and the links kept as bodies (MuJoCo merges fixed-joint links only when it compiles a
  URDF), so the `poi` body and site exist.

Both are built from the rendered URDF, so lengths, masses and inertias are the same numbers.
The MJCF's time step is the caller's (`hcp_bench.sim.PhysicsSettings().time_step` is
PyBullet's): this module, like all of `hcp_bench.robots`, knows no simulator.
"""

from __future__ import annotations

import itertools
import math
import xml.etree.ElementTree as ElementTree
from collections.abc import Mapping

import numpy as np

from hcp_bench.robots.spec import RobotSpec
from hcp_bench.robots.urdf import render_urdf

GRAVITY = -9.81


def portable_urdf(spec: RobotSpec, tool: str = "gripper") -> str:
    """URDF text of `spec` without armature rotors, with damping and friction as `<dynamics>`."""
    root = ElementTree.fromstring(render_urdf(spec, tool, armature=False))
    joints = {joint.get("name"): joint for joint in root.iter("joint")}
    for name, damping, friction in zip(spec.actuated_joints, spec.damping, spec.friction):
        ElementTree.SubElement(joints[name], "dynamics", damping=repr(damping), friction=repr(friction))
    armature = "".join(f"\n       {name}: {value!r}" for name, value in zip(spec.actuated_joints, spec.armature))
    root.insert(
        0,
        ElementTree.Comment(
            f" {spec.robot_id} (type {spec.robot_type}), written by hcp-bench without its PyBullet armature rotors.\n"
            "     Joint damping (N m s/rad) and dry friction (N m) are in <dynamics>. URDF has no joint armature\n"
            f"     (reflected rotor inertia); the spec's, in kg m^2 (also in the robot's JSON):{armature} "
        ),
    )
    return _document(root)


def mjcf(spec: RobotSpec, tool: str = "gripper", *, time_step: float) -> str:
    """MJCF text of `spec` for MuJoCo, built from `portable_urdf(spec, tool)` by `urdf_to_mjcf`.

    Joint `armature`, `damping` and `frictionloss` are the spec's, motors' `ctrlrange` its
    torque limits. Time step `time_step` seconds (PyBullet's is `PhysicsSettings().time_step`,
    2 ms), gravity -9.81 m/s^2 along z, integrator `implicitfast`
    (damping integrated implicitly, so high damping on a light joint stays stable). MuJoCo's
    `frictionloss` is a soft constraint (default `solreffriction` 0.02 s): a joint it holds
    creeps, and a turning joint may get less than the full friction.
    """
    armature = dict(zip(spec.actuated_joints, spec.armature))
    return urdf_to_mjcf(portable_urdf(spec, tool), armature, actuated=spec.actuated_joints, time_step=time_step)


def urdf_to_mjcf(
    urdf_text: str,
    armature: Mapping[str, float] | None = None,
    actuated: tuple[str, ...] | None = None,
    *,
    time_step: float,
) -> str:
    """MJCF text of a URDF made of cylinders, spheres and boxes (meshes are not supported),
    simulated at `time_step` seconds a step.

    Each link becomes a body, placed by its joint's origin; a fixed joint gives a body without
    a joint, a revolute one a hinge with its range, a continuous one an unlimited hinge, a
    prismatic one a slide. A massless link without shapes between two moving joints (the
    hopper's sliders) is no body: MuJoCo refuses a moving body without mass, so its joint
    moves into the next body, as in Gym's hopper. A root link named `world` is MuJoCo's world
    body. `<dynamics damping friction>` become `damping` and `frictionloss`, `armature` (joint
    name -> kg m^2) MuJoCo's joint armature. Inertials are explicit (`inertiafromgeom="false"`,
    `fullinertia` in the body frame); `poi` gets a site. The joints named in `actuated`
    (default: every moving joint with a positive effort limit) get a motor whose control range
    is the effort limit. Visual geoms are group 2, collision geoms group 3; the robot's geoms
    collide with world geoms of contype 1 but not with each other, as in PyBullet by default.
    """
    armature = dict(armature or {})
    urdf = ElementTree.fromstring(urdf_text)
    links = {link.get("name"): link for link in urdf.findall("link")}
    children: dict[str, list[ElementTree.Element]] = {name: [] for name in links}
    parents = set()
    for joint in urdf.findall("joint"):
        children[joint.find("parent").get("link")].append(joint)
        parents.add(joint.find("child").get("link"))
    roots = [name for name in links if name not in parents]
    if len(roots) != 1:
        raise ValueError(f"URDF: expected one root link, got {roots}")
    materials = _materials(urdf)
    unknown = set(armature) - {joint.get("name") for joint in urdf.findall("joint")}
    if unknown:
        raise ValueError(f"armature: no joints named {sorted(unknown)} in the URDF")

    model = ElementTree.Element("mujoco", model=urdf.get("name", "robot"))
    model.append(
        ElementTree.Comment(
            " Written by hcp-bench from the URDF. Every link is a body (`poi` also a site), but a massless link\n"
            "     between two moving joints, whose joint moves into the next body. The robot's geoms do not collide\n"
            "     with each other, only with world geoms of contype 1. frictionloss is MuJoCo's soft dry friction:\n"
            "     a joint that it holds creeps slowly instead of sticking. "
        )
    )
    ElementTree.SubElement(model, "compiler", angle="radian", inertiafromgeom="false", autolimits="true")
    if not time_step > 0:
        raise ValueError(f"time_step: expected seconds > 0, got {time_step!r}")
    ElementTree.SubElement(
        model, "option", timestep=repr(time_step), gravity=f"0 0 {GRAVITY!r}", integrator="implicitfast"
    )
    defaults = ElementTree.SubElement(model, "default")
    visual = ElementTree.SubElement(defaults, "default", attrib={"class": "visual"})
    ElementTree.SubElement(visual, "geom", contype="0", conaffinity="0", group="2")
    collision = ElementTree.SubElement(defaults, "default", attrib={"class": "collision"})
    # contype 2 & conaffinity 1: the robot's geoms touch the world's (contype 1) but not each other
    ElementTree.SubElement(collision, "geom", contype="2", conaffinity="1", group="3", rgba="0.5 0.5 0.5 0.3")
    world = ElementTree.SubElement(model, "worldbody")
    motors: list[tuple[str, float]] = []

    def foldable(name: str) -> bool:
        """A massless, shapeless link between two moving joints (the hopper's sliders)."""
        link = links[name]
        return (
            name != "poi"
            and _mass(link) <= 0
            and link.find("visual") is None
            and link.find("collision") is None
            and len(children[name]) == 1
            and children[name][0].get("type") != "fixed"
        )

    def add_link(parent: ElementTree.Element, name: str, chain: list[ElementTree.Element]) -> None:
        """Adds link `name`, reached from `parent`'s frame through the URDF joints `chain`."""
        if chain and chain[-1].get("type") != "fixed" and foldable(name):
            # MuJoCo refuses a massless moving body: its joint moves into the next body instead
            child = children[name][0]
            add_link(parent, child.find("child").get("link"), [*chain, child])
            return
        if not chain and name == "world":
            body = parent
        else:
            body = ElementTree.SubElement(parent, "body", name=name)
            frames = list(itertools.accumulate((_transform(j.find("origin")) for j in chain), np.matmul))
            _set_pose(body, frames[-1] if frames else np.eye(4))
            for joint, frame in zip(chain, frames):
                motor = _add_joint(body, joint, np.linalg.inv(frames[-1]) @ frame, armature.get(joint.get("name"), 0.0))
                if motor is not None:
                    motors.append(motor)
        _add_inertial(body, links[name].find("inertial"))
        for kind in ("visual", "collision"):
            for element in links[name].findall(kind):
                _add_geom(body, element, kind, materials)
        if name == "poi":
            ElementTree.SubElement(body, "site", name="poi", size="0.005", rgba="0 0.8 0 1")
        for child in children[name]:
            add_link(body, child.find("child").get("link"), [child])

    add_link(world, roots[0], [])
    if actuated is not None:
        limits = dict(motors)
        missing = [name for name in actuated if name not in limits]
        if missing:
            raise ValueError(f"actuated: no movable joints {missing} with an effort limit in the URDF")
        motors = [(name, limits[name]) for name in actuated]
    else:
        motors = [(name, limit) for name, limit in motors if limit > 0]
    if motors:
        actuators = ElementTree.SubElement(model, "actuator")
        for name, limit in motors:
            ElementTree.SubElement(
                actuators, "motor", name=name, joint=name, gear="1", ctrlrange=f"{-limit!r} {limit!r}"
            )
    return _document(model)


EXPORT_FORMATS: Mapping[str, str] = {"urdf": ".urdf", "mjcf": ".xml"}
"""Format name -> file suffix, as `hcp-bench robots sample --format`."""


def export_robot(spec: RobotSpec, format: str = "urdf", tool: str = "gripper", *, time_step: float) -> tuple[str, str]:
    """(file suffix, text) of `spec` in `format`: `portable_urdf`, or `mjcf` at `time_step`."""
    if format not in EXPORT_FORMATS:
        raise ValueError(f"format: expected one of {list(EXPORT_FORMATS)}, got {format!r}")
    text = portable_urdf(spec, tool) if format == "urdf" else mjcf(spec, tool, time_step=time_step)
    return EXPORT_FORMATS[format], text


def _add_joint(
    body: ElementTree.Element, joint: ElementTree.Element, frame: np.ndarray, armature: float
) -> tuple[str, float] | None:
    """Adds URDF `joint`, whose frame in `body`'s is `frame`; (name, effort limit) if it moves."""
    name, kind = joint.get("name"), joint.get("type")
    if kind == "fixed":
        if armature:
            raise ValueError(f"armature: joint {name!r} is fixed")
        return None
    if kind not in ("revolute", "continuous", "prismatic"):
        raise ValueError(
            f"URDF joint {name!r}: type {kind!r} is not supported (fixed, revolute, continuous, prismatic)"
        )
    axis = joint.find("axis")
    axis = np.array([float(v) for v in (axis.get("xyz", "1 0 0") if axis is not None else "1 0 0").split()])
    attributes = {"name": name, "type": "slide" if kind == "prismatic" else "hinge"}
    if np.any(np.abs(frame[:3, 3]) > 1e-15):
        attributes["pos"] = _vector(frame[:3, 3])
    attributes["axis"] = _vector(_clean(frame[:3, :3] @ axis))
    limit = joint.find("limit")
    if kind != "continuous" and limit is not None:
        attributes["range"] = f"{float(limit.get('lower', 0))!r} {float(limit.get('upper', 0))!r}"
    dynamics = joint.find("dynamics")
    if dynamics is not None:
        attributes["damping"] = repr(float(dynamics.get("damping", 0)))
        attributes["frictionloss"] = repr(float(dynamics.get("friction", 0)))
    attributes["armature"] = repr(float(armature))
    ElementTree.SubElement(body, "joint", attributes)
    return name, float(limit.get("effort", 0)) if limit is not None else 0.0


def _mass(link: ElementTree.Element) -> float:
    mass = link.find("inertial/mass")
    return float(mass.get("value")) if mass is not None else 0.0


def _add_inertial(body: ElementTree.Element, inertial: ElementTree.Element | None) -> None:
    """The link's inertial, its tensor turned into the body frame (a massless link gets none)."""
    if inertial is None or float(inertial.find("mass").get("value")) <= 0:
        return
    a = {key: float(inertial.find("inertia").get(key, 0)) for key in ("ixx", "iyy", "izz", "ixy", "ixz", "iyz")}
    tensor = np.array([[a["ixx"], a["ixy"], a["ixz"]], [a["ixy"], a["iyy"], a["iyz"]], [a["ixz"], a["iyz"], a["izz"]]])
    transform = _transform(inertial.find("origin"))
    rotation = transform[:3, :3]
    tensor = rotation @ tensor @ rotation.T
    ElementTree.SubElement(
        body,
        "inertial",
        pos=_vector(transform[:3, 3]),
        mass=repr(float(inertial.find("mass").get("value"))),
        fullinertia=_vector([tensor[0, 0], tensor[1, 1], tensor[2, 2], tensor[0, 1], tensor[0, 2], tensor[1, 2]]),
    )


def _add_geom(body: ElementTree.Element, element: ElementTree.Element, kind: str, materials: dict[str, str]) -> None:
    shape = element.find("geometry")[0]
    if shape.tag == "cylinder":
        size = [float(shape.get("radius")), float(shape.get("length")) / 2]
    elif shape.tag == "sphere":
        size = [float(shape.get("radius"))]
    elif shape.tag == "box":
        size = [float(v) / 2 for v in shape.get("size").split()]
    else:
        raise ValueError(f"URDF geometry {shape.tag!r} is not supported (cylinder, sphere, box)")
    geom = ElementTree.SubElement(body, "geom", attrib={"class": kind, "type": shape.tag, "size": _vector(size)})
    _set_pose(geom, _transform(element.find("origin")))
    material = element.find("material")
    if kind == "visual" and material is not None:
        color = material.find("color")
        rgba = color.get("rgba") if color is not None else materials.get(material.get("name"))
        if rgba:
            geom.set("rgba", rgba)


def _materials(urdf: ElementTree.Element) -> dict[str, str]:
    """Material name -> rgba, from every material that defines a colour."""
    return {
        material.get("name"): material.find("color").get("rgba")
        for material in urdf.iter("material")
        if material.find("color") is not None
    }


def _transform(origin: ElementTree.Element | None) -> np.ndarray:
    """The 4 x 4 transform of a URDF `<origin xyz rpy>` (R = Rz(yaw) Ry(pitch) Rx(roll))."""
    transform = np.eye(4)
    if origin is None:
        return transform
    (cr, sr), (cp, sp), (cy, sy) = ((math.cos(a), math.sin(a)) for a in map(float, origin.get("rpy", "0 0 0").split()))
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    transform[:3, :3] = rz @ ry @ rx
    transform[:3, 3] = [float(v) for v in origin.get("xyz", "0 0 0").split()]
    return transform


def _set_pose(element: ElementTree.Element, transform: np.ndarray) -> None:
    if np.any(np.abs(transform[:3, 3]) > 1e-15):
        element.set("pos", _vector(transform[:3, 3]))
    if not np.allclose(transform[:3, :3], np.eye(3), rtol=0, atol=1e-15):
        element.set("quat", _vector(_quaternion(transform[:3, :3])))


def _quaternion(rotation: np.ndarray) -> np.ndarray:
    """(w, x, y, z) of a rotation matrix, w >= 0."""
    m = rotation
    trace = np.trace(m)
    if trace > 0:
        s = 2 * math.sqrt(1 + trace)
        q = [s / 4, (m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s]
    else:
        i = int(np.argmax(np.diag(m)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2 * math.sqrt(1 + m[i, i] - m[j, j] - m[k, k])
        q = [0.0] * 4
        q[0] = (m[k, j] - m[j, k]) / s
        q[1 + i] = s / 4
        q[1 + j] = (m[j, i] + m[i, j]) / s
        q[1 + k] = (m[k, i] + m[i, k]) / s
    q = np.array(q)
    return _clean(q if q[0] >= 0 else -q)


def _clean(vector: np.ndarray) -> np.ndarray:
    """Rounding noise (below 1e-15) set to exactly 0, so the text stays readable."""
    return np.where(np.abs(vector) < 1e-15, 0.0, vector)


def _vector(values) -> str:
    return " ".join(repr(float(v)) for v in values)


def _document(root: ElementTree.Element) -> str:
    ElementTree.indent(root, space="  ")
    return '<?xml version="1.0"?>\n' + ElementTree.tostring(root, encoding="unicode") + "\n"


__all__ = ["EXPORT_FORMATS", "export_robot", "mjcf", "portable_urdf", "urdf_to_mjcf"]
