"""Gymnasium wrappers of the hcp-bench envs."""

from hcp_bench.wrappers.hardware_observation import HardwareObservation, changes_each_step

__all__ = ["HardwareObservation", "changes_each_step"]
