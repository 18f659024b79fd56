"""PyBullet side: loading robots with their dynamics in effect, and stepping them."""

from hcp_bench.sim.loading import LoadedRobot, SimulationSettings, configure, connect, load_robot
from hcp_bench.sim.model import pinocchio_model

__all__ = ["LoadedRobot", "SimulationSettings", "configure", "connect", "load_robot", "pinocchio_model"]
