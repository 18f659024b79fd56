import xml.etree.ElementTree as ElementTree

import numpy as np
import pytest

from hcp_bench.robots import ROBOT_TYPES, render_urdf, sample_robots, write_urdf
from hcp_bench.robots.types import MANIPULATOR_JOINTS
from hcp_bench.robots.urdf import ARMATURE_GEAR_RATIO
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
        assert joints[name].get("type") == "revolute", name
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


def _link(urdf, name):
    return next(link for link in ElementTree.fromstring(urdf).iter("link") if link.get("name") == name)


def _inertial(link):
    return float(link.find("inertial/mass").get("value")), {
        k: float(v) for k, v in link.find("inertial/inertia").attrib.items()
    }


def test_mass_scale_reaches_mass_and_inertia():
    base = nominal_spec("I")
    heavy = nominal_spec("I", mass_scale={**base.mass_scale, "l3": 2.5})
    mass, inertia = _inertial(_link(render_urdf(base), "l3"))
    heavy_mass, heavy_inertia = _inertial(_link(render_urdf(heavy), "l3"))
    assert heavy_mass == pytest.approx(2.5 * mass)
    for key in inertia:
        assert heavy_inertia[key] == pytest.approx(2.5 * inertia[key], abs=1e-15)


def test_each_actuated_joint_gets_a_geared_rotor_with_its_armature():
    spec = nominal_spec("E", armature=(0.01, 0.5, 1.0, 2.0, 3.0, 4.0))
    urdf = render_urdf(spec)
    joints = {j.get("name"): j for j in ElementTree.fromstring(urdf).iter("joint")}
    for joint, armature in zip(spec.actuated_joints, spec.armature):
        rotor = joints[f"{joint}_rotor"]
        # on the joint's parent, at the joint's origin, about the same axis
        assert rotor.find("parent").get("link") == joints[joint].find("parent").get("link")
        assert rotor.find("origin").attrib == joints[joint].find("origin").attrib
        assert rotor.find("axis").get("xyz") == "0 0 1"
        _, inertia = _inertial(_link(urdf, f"{joint}_rotor"))
        assert inertia["izz"] * ARMATURE_GEAR_RATIO**2 == pytest.approx(armature)
    assert "j2_rotor" not in joints  # E has no j2
    assert "_rotor" not in render_urdf(spec, armature=False)


@pytest.mark.parametrize("spec,tool", list(_robots()), ids=lambda v: getattr(v, "robot_id", v))
def test_the_robot_without_rotors_is_what_xacro_renders_with_every_armature_zero(spec, tool):
    """`render_urdf(armature=False)` cuts the rotors out of the rendered robot instead of
    running xacro again: the text must be xacro's own, byte for byte."""
    from hcp_bench.robots.urdf import _run_xacro, template_arguments

    arguments = tuple(sorted(template_arguments(spec, tool, armature=False).items()))
    assert "_rotor" in render_urdf(spec, tool)  # every sampled robot has armature to cut
    assert render_urdf(spec, tool, armature=False) == _run_xacro(spec.type.template, arguments)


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


def test_a_rendered_robot_is_read_back_from_the_disk_cache_without_xacro(tmp_path, monkeypatch):
    from hcp_bench.robots import urdf

    monkeypatch.setenv("HCP_BENCH_CACHE", str(tmp_path))
    spec = sample_robots("C", 1, seed=5)[0]
    urdf._render.cache_clear()
    text = render_urdf(spec, "peg")
    urdf._render.cache_clear()  # as a new process would start

    def no_xacro(*args):
        raise AssertionError("xacro ran for a cached robot")

    monkeypatch.setattr(urdf, "_run_xacro", no_xacro)
    assert render_urdf(spec, "peg") == text
    urdf._render.cache_clear()
    monkeypatch.setattr(urdf, "templates_version", lambda: "edited templates")
    with pytest.raises(AssertionError, match="xacro ran"):
        render_urdf(spec, "peg")  # a changed template is a new key: rendered again


def test_the_template_version_changes_with_any_template(tmp_path, monkeypatch):
    import shutil

    from hcp_bench.robots import urdf

    copy = tmp_path / "templates"
    shutil.copytree(urdf.templates_dir(), copy)
    monkeypatch.setattr(urdf, "templates_dir", lambda: copy)
    urdf.templates_version.cache_clear()
    before = urdf.templates_version()
    (copy / "parts.xacro").write_text((copy / "parts.xacro").read_text() + "\n<!-- edited -->\n")
    urdf.templates_version.cache_clear()
    try:
        assert urdf.templates_version() != before
    finally:
        urdf.templates_version.cache_clear()
