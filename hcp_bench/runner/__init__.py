"""Training runs and their evaluation: build an algorithm's envs from a split, train it within
a budget, save it, and test it with the paper's protocol.

The modules, from the ground up (none imports one above it):
- `evaluation`: the paper's test protocol on one pool (`evaluate_pool`);
- `plan`: what a run is (`RunRequest`, `Protocol`, budgets) and its resolved `RunPlan`;
- `rundir`: what a run directory holds, read and written (`info_of`, `read_progress`,
  `load_run`, the lock, provenance);
- `checkpoints`: counts, checkpoints and the best validation's checkpoint;
- `final_test`: the final test of one pool, kept in the run directory (`tested`);
- `pool_workers`: test pools side by side in worker processes;
- `train`: the training loop (`run_training`, `resume`);
- `finetune` and `sweep`, on top of `train`.

The names below are imported when first used, so that `import hcp_bench.runner.rundir` (the
leaderboard's) loads no trainer.
"""

import importlib

_WHERE = {
    "PoolResult": "evaluation",
    "TrialResult": "evaluation",
    "evaluate_pool": "evaluation",
    "pools_to_test": "evaluation",
    "trial_robots": "evaluation",
    "RunPlan": "plan",
    "RunRequest": "plan",
    "plan_run": "plan",
    "training_env_factory": "plan",
    "load_run": "rundir",
    "resume": "train",
    "run_training": "train",
}
"""Each name this package exports, and the module of it that defines it."""

__all__ = sorted(_WHERE)


def __getattr__(name: str):
    if name not in _WHERE:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f"{__name__}.{_WHERE[name]}"), name)
    globals()[name] = value  # found here from now on
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *_WHERE})
