"""Gymnasium wrappers of the hcp-bench envs."""

from hcp_bench.wrappers.hardware_observation import HardwareObservation

__all__ = ["HardwareObservation"]
