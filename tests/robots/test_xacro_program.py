"""Compiled xacro templates: xacro's text for every robot, or xacro itself where tracing cannot follow.

tests/robots/test_urdf.py holds the robot templates to xacro's text on every type; these
tests hold the tracing to it on the constructs it must follow or refuse.
"""

import pytest

from hcp_bench.robots.xacro_program import TemplateRenderer, Untraceable, compile_template, traceable_number, xacro_text

_TEMPLATE = """<?xml version="1.0"?>
<robot xmlns:xacro="http://www.ros.org/wiki/xacro" name="$(arg name)">
  <xacro:arg name="name" default="robot"/>
  <xacro:arg name="length" default="1"/>
  <xacro:arg name="armature" default="0"/>
  <xacro:arg name="kind" default="long"/>
  <xacro:property name="length" value="$(arg length)"/>
  <!-- a comment xacro keeps -->
  <xacro:macro name="segment" params="length r:=0.1">
    <xacro:property name="half" value="${length / 2}"/>
    <origin xyz="${'%r 0 %r' % (-half, length ** 2)}" rpy="0 ${-pi / 2} 0"/>
    <geometry><cylinder radius="${r}" length="${min(length, 1.5)}"/></geometry>
  </xacro:macro>
  <link name="a">
    <xacro:segment length="${length}"/>
    <mass value="${3 * $(arg length) + 1}" text="$(arg length) m"/>
  </link>
  <xacro:if value="${float($(arg armature)) > 0}">
    <link name="rotor"><inertia izz="${float($(arg armature)) / 200 ** 2}"/></link>
  </xacro:if>
  <xacro:if value="${'$(arg kind)' == 'long'}"><link name="long"/></xacro:if>
</robot>
"""


@pytest.fixture
def template(tmp_path):
    path = tmp_path / "robot.urdf.xacro"
    path.write_text(_TEMPLATE)
    return path


def _arguments(**changes):
    return {"name": "R-0", "length": "0.3", "armature": "0.25", "kind": "long", **changes}


@pytest.mark.parametrize(
    "changes",
    [
        {},
        {"length": "0.7", "armature": "1e-05", "name": "R-1"},
        {"length": "2.5"},  # min() takes the other branch
        {"armature": "0.0"},  # no rotor
        {"armature": "3"},  # an int, as xacro reads it
        {"kind": "short"},  # text: another program
        {"length": "0.30"},  # not Python's spelling: not traced, still xacro's text
        {"name": "a&b <c>"},  # a name xacro escapes: not traced
    ],
)
def test_a_renderer_writes_xacros_text(template, changes):
    renderer = TemplateRenderer(template, text_arguments=frozenset({"name"}))
    renderer.render(_arguments())  # the program these robots start from
    assert renderer.render(_arguments(**changes)) == xacro_text(template, _arguments(**changes))


def test_a_program_declines_robots_that_take_another_branch(template):
    traced = frozenset({"length", "armature"})
    program = compile_template(template, _arguments(), traced, frozenset({"name"}))
    assert program.render(_arguments(length="0.9", name="other")) == xacro_text(
        template, _arguments(length="0.9", name="other")
    )
    assert program.render(_arguments(length="2.5")) is None  # min(length, 1.5) turns the other way
    assert program.render(_arguments(armature="0.0")) is None  # the rotor's xacro:if


def test_one_program_serves_every_robot_of_a_kind(template):
    renderer = TemplateRenderer(template, text_arguments=frozenset({"name"}))
    for index in range(5):
        renderer.render(_arguments(name=f"R-{index}", length=repr(0.1 + index / 10)))
    assert renderer.program_count() == 1


def test_a_template_that_tracing_cannot_follow_is_left_to_xacro(tmp_path):
    path = tmp_path / "rounded.urdf.xacro"
    path.write_text(
        '<robot xmlns:xacro="http://www.ros.org/wiki/xacro" name="r"><xacro:arg name="n" default="1"/>'
        '<link name="l${int($(arg n) * 10)}"/></robot>'
    )
    with pytest.raises(Untraceable):
        compile_template(path, {"n": "0.5"}, frozenset({"n"}))
    renderer = TemplateRenderer(path)
    for n in ("0.5", "0.7"):
        assert renderer.render({"n": n}) == xacro_text(path, {"n": n})
    assert renderer.program_count() == 0


def test_bad_arguments_get_xacros_own_error(template):
    import xacro

    renderer = TemplateRenderer(template)
    with pytest.raises(xacro.XacroException, match="unsupported operand type"):
        renderer.render(_arguments(length="long"))
    assert renderer.render(_arguments()) == xacro_text(template, _arguments())  # other robots are still traced
    assert renderer.program_count() == 1


@pytest.mark.parametrize(
    "text, value",
    [("0.3", 0.3), ("3", 3), ("1e-05", 1e-05), ("0.0", 0.0), ("-0.3", None), ("0.30", None), ("+1", None)]
    + [("01", None), ("1_0", None), ("nan", None), ("inf", None), ("robot", None), ("", None)],
)
def test_only_numbers_written_as_python_writes_them_are_traced(text, value):
    assert traceable_number(text) == value and type(traceable_number(text)) is type(value)
