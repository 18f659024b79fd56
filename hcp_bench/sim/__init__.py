"""PyBullet side: loading robots with their dynamics in effect, and stepping them."""

from hcp_bench.sim.loading import LoadedRobot, configure, connect, load_robot
from hcp_bench.sim.model import pinocchio_model
from hcp_bench.sim.settings import PhysicsSettings

__all__ = ["LoadedRobot", "PhysicsSettings", "configure", "connect", "load_robot", "pinocchio_model"]
