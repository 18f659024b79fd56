import xml.etree.ElementTree as ElementTree

import numpy as np
import pytest

from hcp_bench.robots import ROBOT_TYPES, render_urdf, sample_robots, write_urdf
from hcp_bench.robots.types import MANIPULATOR_JOINTS
from tests.conftest import nominal_spec


def _robots():
    for name in ROBOT_TYPES:
        for spec in sample_robots(name, 2, seed=11):
            for tool in ("gripper", "peg") if spec.family == "manipulator" else ("gripper",):
                yield spec, tool


@pytest.mark.parametrize("spec,tool", list(_robots()), ids=lambda v: getattr(v, "robot_id", v))
def test_rendered_urdf_follows_the_conventions(spec, tool):
    root = ElementTree.fromstring(render_urdf(spec, tool))
    shapes = {child.tag for geometry in root.iter("geometry") for child in geometry}
    assert shapes <= {"cylinder", "sphere", "box"}
    joints = {j.get("name"): j for j in root.iter("joint")}
    for name in spec.actuated_joints:
        assert joints[name].get("type") == "revolute"
        assert joints[name].find("axis").get("xyz") == "0 0 1"
    if spec.family == "manipulator":
        for name in MANIPULATOR_JOINTS:
            expected = "revolute" if name in spec.actuated_joints else "fixed"
            assert joints[name].get("type") == expected
    assert "poi" in {link.get("name") for link in root.iter("link")}


@pytest.mark.parametrize("spec,tool", list(_robots()), ids=lambda v: getattr(v, "robot_id", v))
def test_every_inertia_tensor_is_physical(spec, tool):
    """PyBullet zeroes tensors that break the triangle inequality; ours never do."""
    for link in ElementTree.fromstring(render_urdf(spec, tool)).iter("link"):
        inertia = link.find("inertial/inertia")
        if float(link.find("inertial/mass").get("value")) == 0:
            continue
        a = {k: float(v) for k, v in inertia.attrib.items()}
        tensor = np.array(
            [[a["ixx"], a["ixy"], a["ixz"]], [a["ixy"], a["iyy"], a["iyz"]], [a["ixz"], a["iyz"], a["izz"]]]
        )
        principal = np.linalg.eigvalsh(tensor)
        assert principal.min() > 0
        assert principal.sum() >= 2 * principal.max() - 1e-12, link.get("name")


def test_mass_scale_and_armature_reach_the_urdf():
    def inertial(spec, link_name):
        root = ElementTree.fromstring(render_urdf(spec))
        link = next(link for link in root.iter("link") if link.get("name") == link_name)
        return float(link.find("inertial/mass").get("value")), {
            k: float(v) for k, v in link.find("inertial/inertia").attrib.items()
        }

    base = nominal_spec("I")
    heavy = nominal_spec("I", mass_scale={**base.mass_scale, "l3": 2.5})
    mass, inertia = inertial(base, "l3")
    heavy_mass, heavy_inertia = inertial(heavy, "l3")
    assert heavy_mass == pytest.approx(2.5 * mass)
    armature_part = 0.01 / 2  # the armature disc does not scale with mass
    assert heavy_inertia["ixx"] - armature_part == pytest.approx(2.5 * (inertia["ixx"] - armature_part))
    geared = nominal_spec("I", armature=(0.01, 0.01, 0.01, 3.01, 0.01, 0.01, 0.01))
    _, geared_inertia = inertial(geared, "l3")
    assert geared_inertia["izz"] - inertia["izz"] == pytest.approx(3.0)
    assert geared_inertia["ixx"] - inertia["ixx"] == pytest.approx(1.5)


def test_rendering_is_deterministic_and_files_are_named_by_content(tmp_path):
    a, b = sample_robots("E", 2, seed=0)
    assert render_urdf(a) == render_urdf(a)
    assert render_urdf(a) != render_urdf(a, "peg")
    path_a = write_urdf(a, "gripper", tmp_path)
    assert write_urdf(a, "gripper", tmp_path) == path_a
    assert write_urdf(b, "gripper", tmp_path) != path_a
    assert path_a.read_text() == render_urdf(a)


def test_unknown_tool():
    with pytest.raises(ValueError, match="tool"):
        render_urdf(nominal_spec("I"), "hammer")
