"""hcp-bench: a benchmark for cross-robot transfer in reinforcement learning.

Re-implements *Hardware Conditioned Policies* (Chen, Murali, Gupta, NeurIPS 2018) on PyBullet:
randomised robot families rendered from xacro templates, frozen held-out robot splits and the
hardware encodings that condition a policy on its robot.
"""

__version__ = "0.1.0"

from hcp_bench.envs.registration import register_envs as _register_envs

_register_envs()
