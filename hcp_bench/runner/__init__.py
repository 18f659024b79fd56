"""Training runs: build an algorithm's envs from a split, train it within a budget, save it."""

from hcp_bench.runner.train import RunPlan, RunRequest, plan_run, run_training, training_env_factory

__all__ = ["RunPlan", "RunRequest", "plan_run", "run_training", "training_env_factory"]
