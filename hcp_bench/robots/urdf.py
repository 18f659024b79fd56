"""Rendering a `RobotSpec` to URDF text through the xacro templates in `robots_urdf/`."""

from __future__ import annotations

import functools
import hashlib
import io
import os
import re
import tempfile
from contextlib import redirect_stderr
from pathlib import Path

from hcp_bench.disk_cache import cached_text
from hcp_bench.files import atomic_path
from hcp_bench.robots.spec import RobotSpec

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
    rendered again (loading a new robot needs both, and xacro is most of a load).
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


RENDER_FORMAT = 2
"""Part of the cache key: 2 since the header names the template from the package, not by its
absolute path (cached text of format 1 named the checkout that rendered it)."""


@functools.lru_cache(maxsize=256)
def _render(template: str, arguments: tuple[tuple[str, str], ...]) -> str:
    """The rendered text, from the disk cache when these templates rendered it before.

    xacro takes about 0.15 s a robot, as long as a 200-step reacher episode's physics.
    """
    key = repr((templates_version(), RENDER_FORMAT, template, arguments))
    return cached_text("urdf", key, lambda: _run_xacro(template, arguments))


def _run_xacro(template: str, arguments: tuple[tuple[str, str], ...]) -> str:
    import xacro

    path = templates_dir() / template
    # xacro warns on stderr about nothing we control; keep the user's terminal clean.
    with redirect_stderr(io.StringIO()):
        document = xacro.process_file(str(path), mappings=dict(arguments))
    # xacro's header names the template's absolute path: name it from the package instead, so
    # that a robot renders to the same text (and file name) in every checkout and machine, and a
    # cache filled from one checkout holds what another would render
    return document.toprettyxml(indent="  ").replace(str(path), f"{path.parent.name}/{template}")


@functools.cache
def templates_version() -> str:
    """A digest of every template file and of xacro's version: what rendered text depends on."""
    from importlib.metadata import version

    digest = hashlib.sha256(version("xacro").encode())
    for path in sorted(templates_dir().glob("*.xacro")):
        digest.update(path.name.encode() + b"\0" + path.read_bytes())
    return digest.hexdigest()


def write_urdf(spec: RobotSpec, tool: str = "gripper", directory: str | os.PathLike | None = None) -> Path:
    """Writes the rendered URDF to a file named by the robot and a hash of its content.

    PyBullet loads a path only once per client, so a file name that changes with the content
    is what keeps two different robots from sharing one body. The write is atomic, so
    concurrent workers may share `directory` (default: a folder in the system temp dir).
    """
    text = render_urdf(spec, tool)
    digest = hashlib.sha256(text.encode()).hexdigest()[:16]
    folder = Path(directory) if directory is not None else Path(tempfile.gettempdir()) / "hcp_bench_urdf"
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{_safe(spec.robot_id)}-{tool}-{digest}.urdf"
    if not path.exists():
        with atomic_path(path) as temporary:
            temporary.write_text(text)
    return path


def _safe(name: str) -> str:
    return "".join(c if c.isalnum() or c in "-_." else "_" for c in name)


__all__ = ["ARMATURE_GEAR_RATIO", "TOOLS", "render_urdf", "template_arguments", "templates_dir", "write_urdf"]
