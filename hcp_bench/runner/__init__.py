"""Training runs: build an algorithm's envs from a split, train it within a budget, save it."""

from hcp_bench.runner.train import RunRequest, run_training, training_env_factory

__all__ = ["RunRequest", "run_training", "training_env_factory"]
