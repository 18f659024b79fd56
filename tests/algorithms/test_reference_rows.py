"""Every registered algorithm trains, saves, loads and acts on a tiny budget; the reference rows
do what they say (doing nothing, random actions, the oracle)."""

import gymnasium
import numpy as np
import pytest

import hcp_bench  # noqa: F401  (registers the env ids)
from hcp_bench.algorithms import Budget, get_algorithm, registrations
from hcp_bench.envs.hopper import zero_action_return
from hcp_bench.runner.train import counts_of
from hcp_bench.wrappers import HardwareObservation
from tests.conftest import nominal_spec


def _reacher(index=0, robot=None):
    return gymnasium.make("hcp_bench/Reacher-v0", robot=robot or nominal_spec("I"), mode="eval")


def _factory(algorithm_class):
    """The nominal type-I reacher, with the hardware the algorithm asks for."""

    def make(index=0):
        env = _reacher()
        return HardwareObservation(env, algorithm_class.hardware) if algorithm_class.hardware else env

    return make


def _episode(agent, env, seed=0):
    observation, info = env.reset(seed=seed)
    total, done = 0.0, False
    while not done:
        observation, reward, terminated, truncated, info = env.step(agent.act(observation))
        total, done = total + reward, terminated or truncated
    return total, info


@pytest.mark.parametrize("name", sorted(registrations()))
def test_each_algorithm_trains_saves_loads_and_acts(name, tmp_path):
    algorithm_class = get_algorithm(name)
    factory = _factory(algorithm_class)
    algorithm = algorithm_class(algorithm_class.preset("smoke"), factory, seed=3)
    env = factory()
    observation, _ = env.reset(seed=0)
    untrained = algorithm.agent(env).act(observation)
    for _ in range(3 if algorithm_class.learns else 1):  # a plug-in may wait (SB3's learning_starts: 2 episodes)
        algorithm.train(Budget(episodes=1))
        if not np.array_equal(algorithm.agent(env).act(observation), untrained):
            break
    if algorithm_class.learns:  # it learned something: its policy moved
        assert not np.array_equal(algorithm.agent(env).act(observation), untrained)
    path = algorithm.save(tmp_path / f"{name}.pt")
    restored = algorithm_class.load(path, factory)
    assert restored.seed == 3 and restored.config == algorithm.config
    trained = counts_of(algorithm)  # {} for a plug-in that does not count (sb3-sac-her)
    if algorithm_class.learns:  # the trained policy itself came back, not a fresh one from its config
        assert counts_of(restored) == trained and trained.get("episodes", 1) >= 1
        np.testing.assert_array_equal(restored.agent(env).act(observation), algorithm.agent(env).act(observation))
    restored.train(Budget(episodes=1))  # resumes
    if algorithm_class.learns and trained:
        assert counts_of(restored)["episodes"] > trained["episodes"]
    action = restored.agent(env).act(observation)
    assert env.action_space.contains(np.asarray(action, dtype=np.float32))
    env.close()


def test_a_checkpoint_of_another_algorithm_is_refused(tmp_path):
    zero = get_algorithm("zero-action")
    path = zero(zero.preset("smoke"), _reacher).save(tmp_path / "zero.pt")
    with pytest.raises(ValueError, match="is a checkpoint of 'zero-action', not of 'random'"):
        get_algorithm("random").load(path, _reacher)


def test_zero_action_earns_the_hopper_floor():
    zero = get_algorithm("zero-action")

    def hopper(index=0):
        return gymnasium.make("hcp_bench/Hopper-v0", robot="hopper-test-0003")

    agent, env = zero(zero.preset("smoke"), hopper), hopper()
    total, _ = _episode(agent, env)
    assert total == pytest.approx(zero_action_return("hopper-test-0003").episode_return)
    assert total > 900  # friction holds this one up: about 1 per step for 1000 steps
    env.close()


def test_random_actions_are_reproducible_from_the_seed_and_cover_the_space():
    random = get_algorithm("random")
    first, second = (random(random.preset("smoke"), _reacher, seed=7) for _ in range(2))
    actions = np.array([first.act(None) for _ in range(200)])
    assert np.array_equal(actions, np.array([second.act(None) for _ in range(200)]))
    assert actions.min() < -0.9 and actions.max() > 0.9


def test_the_oracle_acts_through_its_env_and_reaches_the_goal():
    oracle = get_algorithm("oracle")
    algorithm, env = oracle(oracle.preset("smoke"), _reacher), _reacher()
    with pytest.raises(TypeError, match="needs the env"):
        algorithm.act(env.reset(seed=0)[0])
    _, info = _episode(algorithm.agent(env), env)
    assert info["is_success"]
    env.close()
