"""Robot specs, types, sampling, URDF rendering and the frozen robot bank (no simulator here)."""

from hcp_bench.robots.ranges import Range
from hcp_bench.robots.sampling import sample_robots, uniform_robot
from hcp_bench.robots.spec import RobotSpec
from hcp_bench.robots.types import MAX_JOINTS, ROBOT_TYPES, RobotType, robot_type
from hcp_bench.robots.urdf import TOOLS, render_urdf, template_arguments, write_urdf

__all__ = [
    "MAX_JOINTS",
    "ROBOT_TYPES",
    "Range",
    "RobotSpec",
    "RobotType",
    "TOOLS",
    "render_urdf",
    "robot_type",
    "sample_robots",
    "template_arguments",
    "uniform_robot",
    "write_urdf",
]
