"""Training runs and their evaluation: build an algorithm's envs from a split, train it within
a budget, save it, and test it with the paper's protocol."""

from hcp_bench.runner.evaluation import PoolResult, TrialResult, evaluate_pool, pools_to_test, trial_robots
from hcp_bench.runner.train import (
    RunPlan,
    RunRequest,
    load_run,
    plan_run,
    resume,
    run_training,
    training_env_factory,
)

__all__ = [
    "PoolResult",
    "RunPlan",
    "RunRequest",
    "TrialResult",
    "evaluate_pool",
    "load_run",
    "plan_run",
    "resume",
    "pools_to_test",
    "run_training",
    "training_env_factory",
    "trial_robots",
]
