"""HCP-I: a learned vector per training robot, trained by the critic's gradient, and `adapt`,
which fits fresh vectors to new robots with the networks frozen or trained too."""

import gymnasium
import numpy as np
import pytest
import torch

import hcp_bench  # noqa: F401  (registers the env ids)
from hcp_bench.algorithms import Budget, get_algorithm

HCP_I = get_algorithm("hcp-i")


def _factory(index=0):
    return gymnasium.make("hcp_bench/Reacher-v0", split="reacher-E")


def _trained(seed=0, episodes=2):
    algorithm = HCP_I(HCP_I.preset("smoke"), _factory, seed=seed)
    algorithm.train(Budget(episodes=episodes))
    return algorithm


def _network_parameters(algorithm):
    return [p.detach().clone() for net in (algorithm.actor, algorithm.critic) for p in net.parameters()]


def test_one_vector_per_training_robot_moves_only_for_the_robots_it_trained_on():
    algorithm = HCP_I(HCP_I.preset("smoke"), _factory, seed=0)
    env = algorithm.env.unwrapped
    assert algorithm.embedding.robot_ids == [spec.robot_id for spec in env.pool.robots]
    assert algorithm.embedding.vectors.shape == (len(env.pool), 32)
    before = algorithm.embedding.vectors.detach().clone()
    visited = set()
    original_reset = algorithm.env.reset

    def reset(**kwargs):
        observation, info = original_reset(**kwargs)
        visited.add(algorithm.embedding.row(info["robot_id"]))
        return observation, info

    algorithm.env.reset = reset
    algorithm.train(Budget(episodes=2))
    moved = set(np.flatnonzero((algorithm.embedding.vectors.detach() != before).any(dim=1).numpy()))
    assert moved and moved <= visited


def test_adapting_the_embedding_leaves_the_networks_and_the_training_vectors_as_they_were():
    algorithm = _trained()
    networks, vectors = _network_parameters(algorithm), algorithm.embedding.vectors.detach().clone()
    new_robots = ["E-test-0000", "E-test-0001"]
    assert np.allclose(algorithm.robot_vector(new_robots[0]), vectors.mean(dim=0).numpy())  # before adapt: the mean
    counters = (algorithm.episodes, algorithm.steps)
    algorithm.adapt(new_robots, episodes=1, mode="embedding")
    assert (algorithm.episodes, algorithm.steps) == counters  # adaptation is not training
    assert all(torch.equal(a, b) for a, b in zip(networks, _network_parameters(algorithm)))
    assert torch.equal(vectors, algorithm.embedding.vectors.detach())
    fitted = algorithm.robot_vector(new_robots[0])
    assert not np.allclose(fitted, vectors.mean(dim=0).numpy())
    env = gymnasium.make("hcp_bench/Reacher-v0", split="reacher-E", pool="test:E", mode="eval")
    observation, _ = env.reset(seed=0, options={"robot": new_robots[0]})
    agent = algorithm.agent(env)
    assert np.allclose(agent.act(observation), algorithm._act_with(observation, fitted))
    with pytest.raises(TypeError, match="agent"):
        algorithm.act(observation)


def test_adapting_everything_trains_the_networks_too_and_the_adapted_vectors_are_saved(tmp_path):
    algorithm = _trained()
    networks = _network_parameters(algorithm)
    algorithm.adapt(["E-test-0002"], episodes=1, mode="all")
    assert not all(torch.equal(a, b) for a, b in zip(networks, _network_parameters(algorithm)))
    restored = HCP_I.load(algorithm.save(tmp_path / "hcp-i.pt"), _factory)
    assert np.array_equal(restored.robot_vector("E-test-0002"), algorithm.robot_vector("E-test-0002"))
    assert torch.equal(restored.embedding.vectors, algorithm.embedding.vectors)
    with pytest.raises(ValueError, match="mode"):
        algorithm.adapt(["E-test-0002"], episodes=1, mode="networks")


def test_a_resumed_run_equals_an_uninterrupted_one_vectors_included(tmp_path):
    straight = _trained(seed=5, episodes=3)
    resumed = HCP_I.load(_trained(seed=5, episodes=2).save(tmp_path / "hcp-i.pt"), _factory)
    resumed.train(Budget(episodes=1))
    assert torch.equal(straight.embedding.vectors, resumed.embedding.vectors)  # their Adam state came back too
    assert all(torch.equal(a, b) for a, b in zip(_network_parameters(straight), _network_parameters(resumed)))


def test_adapt_plays_its_episodes_on_each_new_robot_in_turn_from_a_replay_of_theirs_alone():
    algorithm = _trained()
    training_replay = algorithm.buffer.size
    robots, played, replay_sizes, steps = ["E-test-0000", "E-test-0001"], [], [], []
    reset, gradient_step = algorithm.env.reset, algorithm._gradient_step

    def spied_reset(**kwargs):
        observation, info = reset(**kwargs)
        played.append(info["robot_id"])
        replay_sizes.append(algorithm.buffer.size)
        return observation, info

    algorithm.env.reset = spied_reset
    algorithm._gradient_step = lambda **kwargs: steps.append(algorithm.buffer.size) or gradient_step(**kwargs)
    algorithm.adapt(robots, episodes=2, mode="embedding")
    assert played == robots * 2  # round robin, `episodes` each
    per_episode = len(steps) // 4
    assert per_episode == algorithm.config.gradient_steps and replay_sizes[0] == 0  # a fresh replay, theirs only
    assert replay_sizes == [0, *steps[::per_episode][:3]] and algorithm.buffer.size == training_replay
