"""What a record publishes (`published_state`): enough to act and fine-tune, no replay, no
optimiser, a few MB at most; a stage record keeps the optimisers too."""

import numpy as np
import pytest
import torch

from hcp_bench.algorithms import Budget, get_algorithm, registrations
from hcp_bench.algorithms.checkpoint import read_checkpoint, write_checkpoint
from tests.algorithms.test_reference_rows import _factory

LEARNING = sorted(name for name in registrations() if get_algorithm(name).learns)


@pytest.mark.parametrize("name", LEARNING)
def test_a_published_policy_acts_as_the_trained_one_from_a_fresh_algorithm(name, tmp_path):
    algorithm_class = get_algorithm(name)
    factory = _factory(algorithm_class)
    algorithm = algorithm_class(algorithm_class.preset("smoke"), factory, seed=3)
    algorithm.train(Budget(episodes=3))
    published = algorithm.published_state()
    assert not set(published) & {*algorithm_class.replay_keys, *algorithm_class.optimiser_keys}
    path = write_checkpoint(tmp_path / "policy.pt", name, {}, 3, published)
    assert path.stat().st_size < 8e6  # a few MB at most (the paper's networks at float32)
    fresh = algorithm_class(algorithm_class.preset("smoke"), factory, seed=9)
    fresh.load_published_state(read_checkpoint(path, name)["state"])  # weights_only=True
    env = factory()
    for seed in range(3):
        observation, _ = env.reset(seed=seed)
        np.testing.assert_array_equal(fresh.agent(env).act(observation), algorithm.agent(env).act(observation))
    fresh.train(Budget(episodes=1))  # and it trains on, from an empty replay
    env.close()


@pytest.mark.parametrize("name", ["hcp-e", "hcp-i", "ppo"])
def test_a_stage_record_keeps_the_optimisers_and_leaves_the_replay(name):
    algorithm_class = get_algorithm(name)
    algorithm = algorithm_class(algorithm_class.preset("smoke"), _factory(algorithm_class), seed=1)
    algorithm.train(Budget(episodes=3))
    stage = algorithm.published_state(optimisers=True)
    assert set(algorithm_class.optimiser_keys) <= set(stage) and not set(algorithm_class.replay_keys) & set(stage)
    fresh = algorithm_class(algorithm_class.preset("smoke"), _factory(algorithm_class), seed=1)
    fresh.load_published_state(stage)
    for key in algorithm_class.optimiser_keys:  # Adam's moments came back
        moments = [s["exp_avg"] for s in fresh.state_dict()[key]["state"].values()]
        expected = [s["exp_avg"] for s in algorithm.state_dict()[key]["state"].values()]
        assert moments and all(torch.equal(a, b) for a, b in zip(moments, expected, strict=True))
    assert getattr(fresh, "episodes", None) == getattr(algorithm, "episodes", None)
