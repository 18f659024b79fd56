"""Each training process sets its own torch thread count (one here: torch's default made
training 16x slower on the 2-core machine), and `--device auto` picks CUDA only where torch
sees a GPU."""

import pytest
import torch

from hcp_bench.algorithms import get_algorithm
from hcp_bench.runner.train import resolve_device, split_task, training_env_factory


@pytest.mark.parametrize("name, split", [("ddpg-her", "reacher-E"), ("ppo", "hopper")])
def test_building_an_algorithm_sets_its_thread_count(name, split):
    algorithm_class = get_algorithm(name)
    config = algorithm_class.preset("cpu")
    before = torch.get_num_threads()
    torch.set_num_threads(2)
    try:
        factory = training_env_factory(algorithm_class, split, split_task(split, None))
        algorithm = algorithm_class(algorithm_class.preset("smoke"), factory, seed=0)
        assert config.torch_threads == 1
        assert torch.get_num_threads() == algorithm.config.torch_threads == 1
        if hasattr(algorithm, "close"):
            algorithm.close()
    finally:
        torch.set_num_threads(before)


@pytest.mark.parametrize("gpu, expected", [(True, "cuda"), (False, "cpu")])
def test_auto_uses_cuda_only_where_torch_sees_it(gpu, expected, monkeypatch):
    monkeypatch.setattr(torch.cuda, "is_available", lambda: gpu)
    assert resolve_device("auto") == expected
    assert resolve_device("cpu") == "cpu"  # a device named is kept
