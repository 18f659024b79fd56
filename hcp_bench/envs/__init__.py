"""The tasks as Gymnasium envs: `hcp_bench/Reacher-v0`, `hcp_bench/PegInsertion-v0`, `hcp_bench/Hopper-v0`.

Importing `hcp_bench` registers the ids; the env classes load lazily (PyBullet is imported
only when an env is made).
"""

from __future__ import annotations

import importlib

_CLASSES = {
    "ReacherEnv": "hcp_bench.envs.reacher",
    "PegInsertionEnv": "hcp_bench.envs.peg_insertion",
    "HopperEnv": "hcp_bench.envs.hopper",
    "PhysicsSettings": "hcp_bench.sim.settings",
}


def __getattr__(name: str):
    if name in _CLASSES:
        return getattr(importlib.import_module(_CLASSES[name]), name)
    raise AttributeError(f"module 'hcp_bench.envs' has no attribute {name!r}")


__all__ = list(_CLASSES)
