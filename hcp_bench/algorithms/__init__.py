"""The algorithm protocol and the registry of plug-ins (`hcp_bench.algorithms` entry points).

Nothing here imports torch or PyBullet: checkpoints import torch when they are written or read.
"""

from hcp_bench.algorithms.protocol import (
    ADAPT_MODES,
    Agent,
    Algorithm,
    AlgorithmError,
    Budget,
    NoConfig,
    Progress,
    UnsupportedEnv,
    construct,
)
from hcp_bench.algorithms.registry import (
    GROUP,
    BrokenAlgorithm,
    algorithm_table,
    get_algorithm,
    register,
    registrations,
    supported_tasks,
    unregister,
)

__all__ = [
    "ADAPT_MODES",
    "GROUP",
    "Agent",
    "Algorithm",
    "AlgorithmError",
    "BrokenAlgorithm",
    "Budget",
    "NoConfig",
    "Progress",
    "UnsupportedEnv",
    "construct",
    "algorithm_table",
    "get_algorithm",
    "register",
    "registrations",
    "supported_tasks",
    "unregister",
]
