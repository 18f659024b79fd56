"""PPO: GAE as written down, time-limit bootstrapping, actors in worker processes, and HCP-I's
vectors trained by PPO's loss and adapted to new robots."""

import dataclasses

import gymnasium
import numpy as np
import pytest
import torch
from hcp_baselines.ppo.rollout import flat_observation

import hcp_bench  # noqa: F401  (registers the env ids)
from hcp_bench.algorithms import Budget, get_algorithm
from hcp_bench.encoding import dynamics_encoding, lengths_encoding
from hcp_bench.wrappers import HardwareObservation
from tests.conftest import nominal_spec

PPO = get_algorithm("ppo")


def _hopper(index=0):
    return gymnasium.make("hcp_bench/Hopper-v0", robot=nominal_spec("hopper"), max_episode_steps=20)


def _pool_hopper(index=0):
    return gymnasium.make("hcp_bench/Hopper-v0", split="hopper", max_episode_steps=20)


def _smoke(**changes):
    return dataclasses.replace(PPO.preset("smoke"), **changes)


def test_acting_samples_what_the_policys_distribution_would_from_the_same_random_state():
    from hcp_baselines.ppo.policy import ActorCritic

    model = ActorCritic(11, 3)
    with torch.no_grad():
        model.log_std.copy_(torch.tensor([-0.7, 0.1, 0.3]))
    inputs = torch.randn(4, 11)
    torch.manual_seed(3)
    action, log_prob, value = model.act(inputs)
    torch.manual_seed(3)
    with torch.no_grad():
        distribution, expected_value = model(inputs)
        expected_action = distribution.sample()
    assert torch.equal(action, expected_action) and torch.equal(value, expected_value)
    assert torch.equal(log_prob, distribution.log_prob(expected_action).sum(-1))
    generator = torch.Generator().manual_seed(3)  # a collector's own generator: the same draw
    assert torch.equal(model.act(inputs, generator)[0], expected_action)


def _noise(algorithm, rollout) -> np.ndarray:
    """The standard normal draws behind a rollout's actions, (steps, actors, action)."""
    model = algorithm.model
    with torch.no_grad():
        mean = model.policy(torch.as_tensor(rollout["inputs"])).numpy()
        return (rollout["actions"] - mean) / model.log_std.exp().numpy()


def test_actors_in_different_processes_and_a_resumed_run_draw_new_noise(tmp_path):
    """Forked workers inherit torch's global generator: each collector draws from its own,
    seeded apart, and a resumed run does not replay its first rollout's noise."""
    algorithm = PPO(_smoke(actors=2, workers=2), _hopper, seed=0)
    first = _noise(
        algorithm, algorithm._actor_pool().collect(algorithm.model, algorithm.model_args, None, {}, None, 8, 0.9)
    )
    assert len(algorithm._actors.processes) == 2
    assert not np.allclose(first[:, 0], first[:, 1], atol=1e-3)  # one actor in each process
    path = algorithm.save(tmp_path / "ppo.pt")
    algorithm.close()
    restored = PPO.load(path, _hopper)
    again = _noise(
        restored, restored._actor_pool().collect(restored.model, restored.model_args, None, {}, None, 8, 0.9)
    )
    restored.close()
    assert not np.allclose(again, first, atol=1e-3)


def test_advantages_are_gae_with_episode_ends_cutting_the_sums():
    algorithm = PPO(_smoke(gamma=0.9, gae_lambda=0.8), _hopper, seed=0)
    rewards = np.array([[1.0], [2.0], [3.0]], dtype=np.float32)
    values = np.array([[0.5], [1.0], [1.5]], dtype=np.float32)
    dones = np.array([[0.0], [1.0], [0.0]], dtype=np.float32)
    rollout = {"rewards": rewards, "values": values, "dones": dones, "last_values": np.array([2.0], dtype=np.float32)}
    advantages, targets = algorithm._advantages(rollout)
    delta2 = 3.0 + 0.9 * 2.0 - 1.5
    delta1 = 2.0 - 1.0  # the episode ended: no bootstrap, and no sum across the end
    delta0 = 1.0 + 0.9 * 1.0 - 0.5
    expected = [delta0 + 0.9 * 0.8 * delta1, delta1, delta2]
    np.testing.assert_allclose(advantages[:, 0], expected, rtol=1e-6)
    np.testing.assert_allclose(targets, advantages + values)


def test_an_episode_cut_by_the_time_limit_is_bootstrapped_with_its_last_value():
    algorithm = PPO(_smoke(actors=1, rollout_steps=20, gamma=0.5), _hopper, seed=0)
    with torch.no_grad():  # a hopper that stands up for 20 steps, and a value of exactly 7
        algorithm.model.policy[-1].weight.zero_()
        algorithm.model.policy[-1].bias.zero_()
        algorithm.model.log_std.fill_(-20.0)
        algorithm.model.value[-1].weight.zero_()
        algorithm.model.value[-1].bias.fill_(7.0)
    rollout = algorithm._actor_pool().collect(algorithm.model, algorithm.model_args, None, {}, None, 20, 0.5)
    algorithm.close()
    assert rollout["episode_lengths"] == [20] and rollout["dones"][-1, 0] == 1.0
    last_reward = rollout["rewards"][-1, 0]
    assert 7 * 0.5 + 0.9 < last_reward < 7 * 0.5 + 1.1  # about 1 (alive) + gamma * V(last)
    assert np.all(rollout["rewards"][:-1, 0] < 1.1)


def test_actors_in_two_worker_processes_give_whole_rollouts_and_training_resumes(tmp_path):
    algorithm = PPO(_smoke(actors=4, workers=2, rollout_steps=16), _pool_hopper, seed=1)
    seen = []
    algorithm.train(Budget(steps=64), callback=seen.append)
    assert algorithm.steps == 64 and algorithm.updates == 1 and seen[0].steps == 64
    assert np.isfinite(seen[0].metrics["value_loss"]) and seen[0].episodes == algorithm.episodes > 0
    assert len(algorithm._actors.processes) == 2
    restored = PPO.load(algorithm.save(tmp_path / "ppo.pt"), _pool_hopper)
    algorithm.close()
    for name, value in algorithm.model.state_dict().items():
        assert torch.equal(value, restored.model.state_dict()[name]), name
    moments, again = algorithm.optimiser.state_dict()["state"], restored.optimiser.state_dict()["state"]
    assert moments and moments.keys() == again.keys()  # Adam's moments, for a resumed run's next update
    assert all(torch.equal(moments[i][key], again[i][key]) for i in moments for key in moments[i])
    restored.train(Budget(steps=1))  # rounds up to one whole rollout
    assert restored.steps == 128 and restored.updates == 2
    restored.close()


def test_ppo_dyn_sees_the_true_lengths_and_dynamics():
    ppo_dyn = get_algorithm("ppo-dyn")

    def factory(index=0):
        return HardwareObservation(_pool_hopper(), ppo_dyn.hardware)

    algorithm = ppo_dyn(ppo_dyn.preset("smoke"), factory, seed=0)
    assert algorithm.input_dim == 11 + 10 + 28
    algorithm.train(Budget(steps=1))
    algorithm.close()
    spec = nominal_spec("hopper")
    env = HardwareObservation(_hopper(), ppo_dyn.hardware)
    observation, _ = env.reset(seed=0)
    inputs = flat_observation(observation)  # what the policy reads
    true = np.concatenate([lengths_encoding(spec), dynamics_encoding(spec)])
    np.testing.assert_allclose(inputs[11:], true, rtol=1e-6)
    other = {**observation, "hardware": observation["hardware"] * 1.5}
    assert not np.allclose(algorithm.act(observation), algorithm.act(other))  # and acts on them
    env.close()


def test_hcp_i_ppo_trains_its_vectors_with_the_loss_and_adapts_new_robots_alone():
    hcp_i = get_algorithm("hcp-i-ppo")
    algorithm = hcp_i(hcp_i.preset("smoke"), _pool_hopper, seed=0)
    assert algorithm.embedding.vectors.shape == (1000, 32) and algorithm.input_dim + 32 == algorithm.model_args[0]
    before = algorithm.embedding.vectors.detach().clone()
    algorithm.train(Budget(steps=1))
    changed = (algorithm.embedding.vectors.detach() != before).any(dim=1)
    assert 0 < int(changed.sum()) < 1000  # the robots of the rollout, not the others
    networks = [p.detach().clone() for p in algorithm.model.parameters()]
    trained_vectors, counters = algorithm.embedding.vectors.detach().clone(), (algorithm.steps, algorithm.updates)
    new = ["hopper-test-0000", "hopper-test-0001"]
    algorithm.adapt(new, episodes=2, mode="embedding")
    assert all(torch.equal(a, b) for a, b in zip(networks, algorithm.model.parameters()))
    assert torch.equal(trained_vectors, algorithm.embedding.vectors.detach())
    assert (algorithm.steps, algorithm.updates) == counters
    assert not np.allclose(algorithm.robot_vector(new[0]), trained_vectors.mean(dim=0).numpy())
    algorithm.adapt(new, episodes=1, mode="all")
    assert not all(torch.equal(a, b) for a, b in zip(networks, algorithm.model.parameters()))
    with pytest.raises(ValueError, match="mode"):
        algorithm.adapt(new, episodes=1, mode="nothing")
    algorithm.close()


def test_hcp_i_ppo_updates_a_robot_without_a_vector_with_the_mean_it_acted_with():
    from hcp_baselines.ppo.rollout import _with_vectors

    hcp_i = get_algorithm("hcp-i-ppo")
    algorithm = hcp_i(hcp_i.preset("smoke"), _pool_hopper, seed=0)
    inputs, rows = np.zeros((3, algorithm.input_dim), dtype=np.float32), np.array([4, -1, 999])
    acted = _with_vectors(inputs, algorithm._table()[0], rows)  # what the actors appended
    updated = algorithm._inputs(torch.as_tensor(inputs), torch.as_tensor(rows))
    assert torch.allclose(updated.detach(), acted)  # row -1 took the last robot's (row 999) before
    vectors, width = algorithm.embedding.vectors.detach(), algorithm.input_dim
    assert torch.equal(updated[0, width:].detach(), vectors[4]) and torch.equal(
        updated[2, width:].detach(), vectors[999]
    )
    assert torch.allclose(updated[1, width:].detach(), vectors.mean(dim=0))  # no vector: the mean of all
    assert not updated[:, :width].detach().any()
    updated[1].sum().backward()
    assert algorithm.embedding.vectors.grad is None or not algorithm.embedding.vectors.grad.any()
    algorithm.close()


def test_an_error_in_an_actor_process_reaches_the_learner_with_its_traceback():
    def broken(index=0):
        env = _hopper()
        if index == 1:  # the second worker's env fails at its first step
            env.step = lambda action: (_ for _ in ()).throw(ValueError("broken actor"))
        return env

    algorithm = PPO(_smoke(actors=2, workers=2), broken, seed=0)
    with pytest.raises(RuntimeError, match="broken actor"):
        algorithm.train(Budget(steps=1))
    algorithm.close()


def test_a_callback_that_returns_true_stops_training_after_that_rollout():
    algorithm = PPO(_smoke(), _hopper, seed=0)
    seen = []
    algorithm.train(Budget(steps=10 * 8 * 16), callback=lambda progress: seen.append(progress.steps) or len(seen) == 2)
    rollout = algorithm.config.actors * algorithm.config.rollout_steps
    assert seen == [rollout, 2 * rollout] and algorithm.steps == 2 * rollout and algorithm.updates == 2
