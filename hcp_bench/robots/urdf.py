"""Rendering a `RobotSpec` to URDF text through the xacro templates in `robots_urdf/`.

The text is xacro's, byte for byte, but xacro runs once per robot type and tool, with the
numbers traced (`xacro_program`); each robot after that costs about 0.5 ms.
"""

from __future__ import annotations

import functools
import hashlib
import os
import re
import tempfile
from pathlib import Path

from hcp_bench.robots.spec import RobotSpec
from hcp_bench.robots.xacro_program import TemplateRenderer, xacro_text

TOOLS = ("gripper", "peg")
ARMATURE_GEAR_RATIO = 200
"""N of the geared rotors that carry the armature: a rotor of inertia I_a / N^2 geared N:1."""


def templates_dir() -> Path:
    """The folder holding the xacro templates (installed as the `robots_urdf` package data)."""
    import robots_urdf

    return Path(robots_urdf.__file__).parent


def template_arguments(spec: RobotSpec, tool: str = "gripper", armature: bool = True) -> dict[str, str]:
    """The xacro arguments that render `spec` (usable with the `xacro` command too).

    `armature=False` renders no armature rotors (for a model that, like Pinocchio's,
    represents armature itself).
    """
    kind = spec.type
    args = {"name": spec.robot_id, "gear_ratio": str(ARMATURE_GEAR_RATIO), **kind.template_arguments}
    args.update({name: repr(value) for name, value in spec.link_lengths.items()})
    if kind.family == "manipulator":
        if tool not in TOOLS:
            raise ValueError(f"tool: expected one of {list(TOOLS)}, got {tool!r}")
        args["tool"] = tool
        for index, joint in enumerate(("j0", "j1", "j2", "j3", "j4", "j5", "j6")):
            args[f"{joint}_type"] = "revolute" if joint in kind.actuated_joints else "fixed"
            args[f"m{index}"] = repr(spec.mass_scale[f"l{index}"])
        for joint, value in zip(kind.actuated_joints, spec.armature):
            args[f"a{joint[1:]}"] = repr(value if armature else 0.0)
    else:
        for link, scale in spec.mass_scale.items():
            args[f"m_{link}"] = repr(scale)
        for joint, value in zip(kind.actuated_joints, spec.armature):
            args[f"a_{joint.removesuffix('_joint')}"] = repr(value if armature else 0.0)
    return args


def render_urdf(spec: RobotSpec, tool: str = "gripper", armature: bool = True) -> str:
    """URDF text of `spec` with `tool` (`gripper` or `peg`; ignored for the hopper).

    Masses and inertias carry the spec's mass scales. Each actuated joint's armature is a
    link `JOINT_rotor` (inertia I_a / N^2 about the joint axis, N = `ARMATURE_GEAR_RATIO`)
    that `hcp_bench.sim.load_robot` gears to the joint. Joint damping and friction are not in
    the text (PyBullet ignores URDF `<dynamics>`): `load_robot` applies them.
    `armature=False` renders the robot without rotors, for Pinocchio (set `model.armature`):
    the text xacro gives with every armature 0, cut out of the rendered robot instead of
    rendered again (loading a new robot needs both).
    """
    text = _render(spec.type.template, tuple(sorted(template_arguments(spec, tool).items())))
    return text if armature else without_rotors(text)


_ROTOR_ELEMENTS = re.compile(
    r"\n[ \t]*<joint name=\"[^\"]*_rotor\" type=\"continuous\">.*?</joint>"
    r"|\n[ \t]*<link name=\"[^\"]*_rotor\">.*?</link>",
    re.DOTALL,
)


def without_rotors(text: str) -> str:
    """Rendered URDF text less its armature rotors: each `JOINT_rotor` joint and link, which
    `parts.xacro`'s `armature_rotor` writes after the joint it gears to, and only where a
    joint's armature is above 0, so the rest is what xacro writes with every armature 0 (a
    test holds the two equal, byte for byte, on every type)."""
    return _ROTOR_ELEMENTS.sub("", text)


@functools.lru_cache(maxsize=256)
def _render(template: str, arguments: tuple[tuple[str, str], ...]) -> str:
    """The rendered text (kept for the last robots: a load reads it three times)."""
    return _render_text(template, arguments)


def _compiled_text(template: str, arguments: tuple[tuple[str, str], ...]) -> str:
    """xacro's text from the template compiled once per process (`xacro_program`): about
    0.5 ms a robot, a hundredth of xacro's, after one xacro run per type and tool."""
    return _compiled_template(template).render(dict(arguments))


@functools.cache
def _compiled_template(template: str) -> TemplateRenderer:
    return TemplateRenderer(templates_dir() / template, text_arguments=frozenset({"name"}))


def _run_xacro(template: str, arguments: tuple[tuple[str, str], ...]) -> str:
    """xacro's text from xacro itself, about 45 ms a robot: what the compiled templates are held to."""
    return xacro_text(templates_dir() / template, dict(arguments))


_render_text = _compiled_text
"""How `_render` gets text: `_compiled_text` (`benchmarks/reset_speed.py` sets `_run_xacro` for comparison)."""


def write_urdf(spec: RobotSpec, tool: str = "gripper", directory: str | os.PathLike | None = None) -> Path:
    """Writes the rendered URDF to a file named by the robot and a hash of its content.

    PyBullet loads a path only once per client, so a file name that changes with the content
    is what keeps two different robots from sharing one body. The file is written under a
    temporary name and renamed, so concurrent workers may share `directory` (default: a folder
    in the system temp dir). It is not flushed to the disk, which would cost ten times the
    rendering: a file that a crash left incomplete differs from the text, which is compared
    with the file at each call, and is written again.
    """
    data = render_urdf(spec, tool).encode()
    digest = hashlib.sha256(data).hexdigest()[:16]
    folder = Path(directory) if directory is not None else Path(tempfile.gettempdir()) / "hcp_bench_urdf"
    path = folder / f"{_safe(spec.robot_id)}-{tool}-{digest}.urdf"
    try:
        if path.read_bytes() == data:
            return path
    except OSError:
        pass
    folder.mkdir(parents=True, exist_ok=True)
    handle, temporary = tempfile.mkstemp(dir=folder, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(handle, "wb") as file:
            file.write(data)
        os.chmod(temporary, 0o644)  # mkstemp makes it private: others sharing the folder read it too
        os.replace(temporary, path)
    finally:
        if os.path.exists(temporary):
            os.remove(temporary)
    return path


def _safe(name: str) -> str:
    return "".join(c if c.isalnum() or c in "-_." else "_" for c in name)


__all__ = ["ARMATURE_GEAR_RATIO", "TOOLS", "render_urdf", "template_arguments", "templates_dir", "write_urdf"]
