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


@pytest.mark.parametrize("device", ["cuda", "cuda:0"])
def test_the_forked_explorer_is_refused_on_cuda_before_anything_is_built(device):
    import dataclasses

    from hcp_bench.algorithms import UnsupportedEnv

    algorithm_class = get_algorithm("hcp-e")
    config = dataclasses.replace(algorithm_class.preset("smoke"), overlap=True)
    factory = training_env_factory(algorithm_class, "reacher-E", "reacher")
    with pytest.raises(UnsupportedEnv, match="overlap plays episodes in a forked process"):
        algorithm_class(config, factory, seed=0, device=device)


def test_forked_workers_set_their_own_thread_count(tmp_path):
    """PPO's actor processes and DDPG+HER's overlap explorer set their thread count themselves,
    before they build their envs, whatever the process that forked them had."""
    from hcp_baselines.ddpg_her.collector import EpisodeProcess
    from hcp_baselines.ppo.rollout import ActorPool

    def recording(factory, path):
        def make(index: int = 0):
            with path.open("a") as stream:  # the thread count of the process that builds the env
                stream.write(f"{torch.get_num_threads()}\n")
            return factory(index)

        return make

    before = torch.get_num_threads()
    try:
        ddpg = get_algorithm("ddpg-her")
        algorithm = ddpg(ddpg.preset("smoke"), training_env_factory(ddpg, "reacher-E", "reacher"), seed=0)
        algorithm.env_factory = recording(algorithm.env_factory, tmp_path / "explorer")
        torch.set_num_threads(2)  # the learner's, which a forked process would inherit
        explorer = EpisodeProcess(algorithm)
        explorer.close()
        assert (tmp_path / "explorer").read_text() == f"{algorithm.config.torch_threads}\n" == "1\n"

        ppo = get_algorithm("ppo")
        factory = recording(training_env_factory(ppo, "hopper", "hopper"), tmp_path / "actors")
        pool = ActorPool(factory, actors=2, workers=2, seed=0, threads=1)
        pool.close()
        assert torch.get_num_threads() == 2
        assert (tmp_path / "actors").read_text() == "1\n1\n"
    finally:
        torch.set_num_threads(before)
