"""DDPG+HER: the authors' HER storage, the reference's networks, and a resume that loses nothing."""

import gymnasium
import numpy as np
import pytest
import torch
from hcp_baselines.common.her import LATER_GOALS, Episode, her_transitions
from hcp_baselines.common.networks import Actor, Critic
from hcp_baselines.ddpg_her import update

import hcp_bench  # noqa: F401  (registers the env ids)
from hcp_bench.algorithms import Budget, get_algorithm
from hcp_bench.envs.goal_env import goal_reward
from hcp_bench.wrappers import HardwareObservation
from tests.conftest import nominal_spec


def _compute_reward(achieved, desired, infos):
    return goal_reward(achieved, desired, np.array([info["action_penalty"] for info in infos]))


def _episode(steps=10):
    rng = np.random.default_rng(0)
    return Episode(
        state=rng.normal(size=(steps, 14)),
        achieved=rng.normal(size=(steps, 3)),
        next_state=rng.normal(size=(steps, 14)),
        next_achieved=rng.normal(size=(steps, 3)),
        goal=np.tile([0.5, 0.0, 0.2], (steps, 1)),
        action=rng.uniform(-1, 1, (steps, 7)),
        penalty=rng.uniform(0, 0.5, steps),
        hardware=np.arange(4.0),
    )


def test_her_stores_each_step_with_its_goal_its_own_achieved_goal_and_three_later_ones():
    episode = _episode()
    batch = her_transitions(episode, _compute_reward, np.random.default_rng(1))
    stored = len(episode.action) - (LATER_GOALS + 1)
    group = 2 + LATER_GOALS
    assert len(batch["reward"]) == stored * group
    for t in range(stored):
        rows = slice(t * group, (t + 1) * group)
        goals = batch["goal"][rows]
        assert np.allclose(batch["state"][rows], episode.state[t])
        assert np.allclose(goals[0], episode.goal[t])  # the real goal
        assert np.allclose(goals[1], episode.next_achieved[t])  # its own achievement: a success
        assert batch["reward"][rows][1] == pytest.approx(1.0 - episode.penalty[t], abs=1e-6)
        assert batch["done"][rows][1] == 1.0
        later = [int(np.flatnonzero(np.all(np.isclose(episode.next_achieved, g), axis=1))[0]) for g in goals[2:]]
        assert len(set(later)) == LATER_GOALS and min(later) > t  # distinct, strictly later steps
    expected = _compute_reward(batch["next_achieved"], batch["goal"], [{"action_penalty": 0.0}] * len(batch["goal"]))
    penalties = np.repeat(episode.penalty[:stored], group)
    assert np.allclose(batch["reward"], expected - penalties, atol=1e-6)  # what the env would pay
    assert np.all(batch["hardware"] == episode.hardware)


def test_her_stores_a_vector_that_changes_each_step_with_its_step_and_the_next_ones():
    episode = _episode()
    steps = len(episode.action)
    episode.hardware = np.arange(steps * 4.0).reshape(steps, 4)
    episode.next_hardware = episode.hardware + 100.0
    batch = her_transitions(episode, _compute_reward, np.random.default_rng(1))
    rows = np.repeat(np.arange(steps - (LATER_GOALS + 1)), 2 + LATER_GOALS)  # as the states are stored
    assert np.array_equal(batch["hardware"], episode.hardware[rows])
    assert np.array_equal(batch["next_hardware"], episode.next_hardware[rows])
    assert "next_hardware" not in her_transitions(_episode(), _compute_reward, np.random.default_rng(1))


def test_paper_spares_the_critics_biases_from_weight_decay_as_the_authors_and_cpu_decays_them_as_measured():
    hcp_e = get_algorithm("hcp-e-static")
    for preset, spared in (("paper", True), ("cpu", False)):
        algorithm = hcp_e(hcp_e.preset(preset), _factory, seed=0)
        decay = {
            id(p): group["weight_decay"] for group in algorithm.critic_optimiser.param_groups for p in group["params"]
        }
        for name, parameter in algorithm.critic.named_parameters():
            assert decay[id(parameter)] == (0.0 if spared and "bias" in name else 1e-3), (preset, name)
        assert len(decay) == len(list(algorithm.critic.parameters()))


def test_the_critic_takes_the_action_after_its_first_layer_and_last_layers_start_small():
    actor, critic = Actor(20, 7), Critic(20, 7)
    assert [m.out_features for m in actor.net if isinstance(m, torch.nn.Linear)] == [128, 256, 256, 7]
    assert critic.first[0].in_features == 20 and critic.rest[0].in_features == 128 + 7
    assert actor.net[-2].weight.abs().max() <= 3e-3 and critic.rest[-1].weight.abs().max() <= 3e-3
    assert isinstance(actor.net[1], torch.nn.SELU) and isinstance(actor.net[-1], torch.nn.Tanh)


def _factory(index=0, kind="kinematic"):
    return HardwareObservation(gymnasium.make("hcp_bench/Reacher-v0", robot=nominal_spec("I")), kind)


def _world_factory(index=0):
    return _factory(index, kind="kinematic_world")


def test_hcp_e_stores_and_acts_with_each_steps_vector_of_the_authors_form():
    """The authors' per-step vector (`kinematic_world`): its position offsets add up to the
    tool's position, so each transition carries the vector of its own configuration, and the
    target's input the next one's."""
    import copy

    from hcp_bench.encoding.kinematic import KINEMATIC_DIM

    hcp_e = get_algorithm("hcp-e")
    algorithm = hcp_e(hcp_e.preset("smoke"), _world_factory, seed=0)
    episode, _ = algorithm._collect()
    assert episode.hardware.shape == episode.next_hardware.shape == (len(episode.action), KINEMATIC_DIM)
    offsets = episode.hardware.reshape(len(episode.action), -1, 6)[:, :, :3]  # each slot: position, rotation
    assert np.allclose(offsets.sum(axis=1), episode.achieved, atol=1e-4)  # in sum, where the tool is
    assert np.array_equal(episode.next_hardware[:-1], episode.hardware[1:])
    assert not np.allclose(episode.hardware[0], episode.hardware[-1])  # the arm moved: so did the vector
    algorithm.train(Budget(episodes=1))
    stored = algorithm.buffer.data
    assert algorithm.buffer.size > 0 and stored["next_hardware"].shape[1] == KINEMATIC_DIM
    saved, critics = copy.deepcopy(algorithm.state_dict()), []
    for standing in (False, True):  # the vectors as stored, then as if the arm stood still
        algorithm.load_state_dict(copy.deepcopy(saved))
        if standing:
            stored["next_hardware"][:] = stored["hardware"]
        algorithm._gradient_step()
        critics.append(torch.cat([p.detach().flatten().clone() for p in algorithm.critic.parameters()]))
    assert not torch.equal(*critics)  # the target's input is the next step's vector
    observation, _ = algorithm.env.reset(seed=0)
    moved = dict(observation, hardware=observation["hardware"] + 0.3)
    assert not np.array_equal(algorithm.act(observation), algorithm.act(moved))  # it acts on the step's vector


@pytest.mark.parametrize("with_achieved", [False, True], ids=["as-the-authors", "achieved-goal-input"])
def test_the_policy_sees_the_poi_position_only_when_the_config_says(with_achieved):
    """The authors' networks see the joint state and the goal (CODE `get_obs`): the POI's
    position follows from the robot's kinematics, and would tell a policy without hardware
    input part of what HCP-E adds."""
    import dataclasses

    hcp_e = get_algorithm("hcp-e-static")
    assert hcp_e.preset("paper").achieved_goal_input is False and hcp_e.preset("cpu").achieved_goal_input is False
    config = dataclasses.replace(hcp_e.preset("smoke"), achieved_goal_input=with_achieved)
    algorithm = hcp_e(config, _factory, seed=0)
    assert algorithm.actor.net[0].in_features == 14 + 3 * (1 + with_achieved) + 48
    observation, _ = algorithm.env.reset(seed=0)
    moved = dict(observation, achieved_goal=observation["achieved_goal"] + 0.3)
    assert np.array_equal(algorithm.act(observation), algorithm.act(moved)) != with_achieved


@pytest.mark.parametrize("name", ["hcp-e-static", "hcp-e"])
def test_a_resumed_run_equals_an_uninterrupted_one(name, tmp_path):
    algorithm_class = get_algorithm(name)
    factory = _world_factory if algorithm_class.hardware_per_step else _factory
    config = algorithm_class.preset("smoke")
    straight = algorithm_class(config, factory, seed=5)
    straight.train(Budget(episodes=3))
    first = algorithm_class(config, factory, seed=5)
    first.train(Budget(episodes=2))
    resumed = algorithm_class.load(first.save(tmp_path / f"{name}.pt"), factory)
    resumed.train(Budget(episodes=1))
    assert resumed.episodes == straight.episodes == 3 and resumed.buffer.size == straight.buffer.size
    for name, value in straight.actor.state_dict().items():
        assert torch.equal(value, resumed.actor.state_dict()[name]), name
    for column, values in straight.buffer.data.items():  # the next step's vectors too, for hcp-e
        assert np.array_equal(values, resumed.buffer.data[column]), column


def test_only_a_vector_that_changes_each_step_is_stored_step_by_step():
    from hcp_baselines.ddpg_her.algorithm import DdpgHer

    class WorldAndDynamics(DdpgHer):  # a variant a third party might write
        name, hardware = "test-world-dyn", "kinematic_world+dynamics"

    per_step = ("hcp-e", "hcp-e-dyn", "ddpg-her-tool")
    assert WorldAndDynamics.hardware_per_step and all(get_algorithm(name).hardware_per_step for name in per_step)
    assert not any(get_algorithm(name).hardware_per_step for name in ("ddpg-her", "hcp-e-static", "hcp-i"))


@pytest.mark.parametrize("during_warmup", [False, True], ids=["paper-as-the-authors", "cpu-as-measured"])
def test_the_gradient_steps_start_after_the_warm_up_unless_the_config_says_during_it(during_warmup):
    import dataclasses

    ddpg = get_algorithm("hcp-e-static")  # as ddpg-her, with the kinematic vector this file's envs carry
    assert ddpg.preset("paper").learn_during_warmup is False and ddpg.preset("cpu").learn_during_warmup is True
    config = dataclasses.replace(ddpg.preset("smoke"), warmup_episodes=2, learn_during_warmup=during_warmup)
    algorithm = ddpg(config, _factory, seed=0)
    losses = []
    algorithm.train(Budget(episodes=3), callback=lambda progress: losses.append(progress.metrics["critic_loss"]))
    assert [bool(np.isfinite(loss)) for loss in losses[:3]] == [during_warmup, during_warmup, True]


def test_the_variants_are_one_implementation_configured():
    names = ("ddpg-her", "hcp-e", "hcp-e-static", "ddpg-her-tool", "hcp-e-dyn", "ddpg-her-dyn", "ddpg-her-random")
    names += ("hcp-i",)
    classes = {name: get_algorithm(name) for name in names}
    kinds = {None, "kinematic", "kinematic_world", "tool_pose", "kinematic_world+dynamics", "dynamics", "random"}
    assert {cls.hardware for cls in classes.values()} == kinds
    assert all(cls.train is classes["ddpg-her"].train for cls in classes.values())
    assert classes["hcp-e-static"].preset("paper") == classes["ddpg-her"].preset("paper")


@pytest.mark.parametrize(
    "name, changes",
    [
        ("hcp-e-static", {}),
        ("hcp-e-static", {"action_l2": 0.5}),
        ("hcp-i", {}),
        ("hcp-e-static", {"achieved_goal_input": True}),
        ("hcp-e", {}),
        ("hcp-e-static", {"decay_biases": True}),
    ],
    ids=[
        "hcp-e-static",
        "action-penalty",
        "hcp-i-vectors",
        "achieved-goal-input",
        "hcp-e-next-vectors",
        "biases-decayed",
    ],
)
def test_the_written_out_gradient_step_computes_the_textbook_ddpg_update(name, changes):
    """Passes written out without autograd, Adam's fused kernel called directly and one
    foreach target update change the speed, not the update: replayed step by step with
    autograd and the textbook (for-loop) Adam, HCP-I's vectors included."""
    import copy
    import dataclasses

    cls = get_algorithm(name)
    factory = _world_factory if cls.hardware_per_step else _factory
    algorithm = cls(dataclasses.replace(cls.preset("smoke"), **changes), factory, seed=2)
    algorithm.train(Budget(episodes=1))
    config = algorithm.config
    actor, critic = copy.deepcopy(algorithm.actor), copy.deepcopy(algorithm.critic)
    actor_target, critic_target = copy.deepcopy(algorithm.actor_target), copy.deepcopy(algorithm.critic_target)
    vectors = copy.deepcopy(getattr(algorithm, "embedding", None))
    actor_adam = torch.optim.Adam(actor.parameters(), lr=config.actor_lr, foreach=False)
    decayed = [p for n, p in critic.named_parameters() if config.decay_biases or "bias" not in n]
    spared = [p for n, p in critic.named_parameters() if not config.decay_biases and "bias" in n]  # as the authors'
    groups = [{"params": decayed, "weight_decay": config.critic_weight_decay}]
    critic_adam = torch.optim.Adam(
        groups + ([{"params": spared, "weight_decay": 0.0}] if spared else []), lr=config.critic_lr, foreach=False
    )
    actor_adam.load_state_dict(copy.deepcopy(algorithm.actor_optimiser.state_dict()))
    critic_adam.load_state_dict(copy.deepcopy(algorithm.critic_optimiser.state_dict()))
    if vectors is not None:
        vectors_adam = torch.optim.Adam(vectors.parameters(), lr=config.embedding_lr, foreach=False)
        vectors_adam.load_state_dict(copy.deepcopy(algorithm.embedding_optimiser.state_dict()))
    for _ in range(3):
        state = algorithm.rng.bit_generator.state
        batch = algorithm._batch()
        algorithm.rng.bit_generator.state = state  # the step under test draws the same batch
        algorithm._gradient_step()
        hardware = batch["hardware"] if vectors is None else vectors(batch["hardware"].squeeze(-1))
        with_achieved = changes.get("achieved_goal_input", False)  # the authors' input: joint state, goal, hardware
        achieved, next_achieved = ([batch["achieved"]], [batch["next_achieved"]]) if with_achieved else ([], [])
        inputs = torch.cat([batch["state"], *achieved, batch["goal"], hardware], dim=-1)
        next_hardware = batch["next_hardware"] if cls.hardware_per_step else hardware.detach()
        next_inputs = torch.cat([batch["next_state"], *next_achieved, batch["goal"], next_hardware], dim=-1)
        with torch.no_grad():
            target = batch["reward"] + config.gamma * (1 - batch["done"]) * critic_target(
                next_inputs, actor_target(next_inputs)
            )
        critic_adam.zero_grad()
        torch.nn.functional.mse_loss(critic(inputs, batch["action"]), target).backward()
        critic_adam.step()
        if vectors is not None:
            vectors_adam.step()
            vectors_adam.zero_grad()
        actor_adam.zero_grad()
        action = actor(inputs.detach())
        (-critic(inputs.detach(), action).mean() + config.action_l2 * (action**2).mean()).backward()
        actor_adam.step()
        with torch.no_grad():
            for net, tgt in ((actor, actor_target), (critic, critic_target)):
                for p, q in zip(net.parameters(), tgt.parameters()):
                    q.mul_(1 - config.tau).add_(config.tau * p)
    pairs = [(algorithm.actor, actor), (algorithm.critic, critic), (algorithm.critic_target, critic_target)]
    if vectors is not None:
        pairs.append((algorithm.embedding, vectors))
    for mine, theirs in pairs:
        for a, b in zip(mine.parameters(), theirs.parameters()):
            torch.testing.assert_close(a, b, rtol=1e-5, atol=1e-6)


@pytest.mark.parametrize("spare_biases", [False, True], ids=["one-group", "biases-spared"])
def test_adam_called_directly_is_the_optimisers_own_step_from_its_first_one(spare_biases):
    first, second = (torch.nn.Linear(5, 3) for _ in range(2))
    second.load_state_dict(first.state_dict())

    def groups(net):
        if not spare_biases:
            return [{"params": list(net.parameters()), "weight_decay": 0.01}]
        return [{"params": [net.weight], "weight_decay": 0.01}, {"params": [net.bias], "weight_decay": 0.0}]

    own, direct = (torch.optim.Adam(groups(net), lr=0.1, fused=True) for net in (first, second))
    for step in range(3):
        x = torch.randn(4, 5, generator=torch.Generator().manual_seed(step))
        for net in (first, second):
            net.zero_grad()
            net(x).square().sum().backward()
        own.step()
        update.adam_step(direct)
    for a, b in zip(first.parameters(), second.parameters()):
        assert torch.equal(a, b)
    assert torch.equal(own.state[first.weight]["step"], direct.state[second.weight]["step"])
    with pytest.raises(ValueError, match="fused=True"):
        update.check_fused_adam(torch.optim.Adam(first.parameters()))


def test_overlapped_episodes_are_played_with_the_weights_from_one_episode_back(monkeypatch):
    """With `overlap`, episode j is played in the second process with the learner's actor as it
    was after j - 1 episodes' gradient steps (episodes 0 and 1 with the initial one), and each
    stored action is what that actor chose (no exploration noise here)."""
    import dataclasses
    import multiprocessing

    from hcp_baselines.ddpg_her import collector

    hcp_e = get_algorithm("hcp-e-static")
    config = dataclasses.replace(
        hcp_e.preset("smoke"), overlap=True, warmup_episodes=0, random_action=0.0, action_noise=0.0
    )
    algorithm = hcp_e(config, _factory, seed=3)
    sent, episodes, after = [], [], [{k: v.clone() for k, v in algorithm.actor.state_dict().items()}]
    start, result = collector.EpisodeProcess.start, collector.EpisodeProcess.result
    monkeypatch.setattr(
        collector.EpisodeProcess, "start", lambda self, state, *a: (sent.append(state), start(self, state, *a))
    )
    monkeypatch.setattr(collector.EpisodeProcess, "result", lambda self: episodes.append(result(self)) or episodes[-1])
    algorithm.train(
        Budget(episodes=4), lambda p: after.append({k: v.clone() for k, v in algorithm.actor.state_dict().items()})
    )
    assert algorithm.episodes == 4 and algorithm.steps == sum(steps for _, _, steps in episodes) == 4 * 200
    assert algorithm.buffer.size > 0 and multiprocessing.active_children() == []
    assert len(sent) == 4
    for j, state in enumerate(sent):
        played_with = after[max(j - 1, 0)]
        assert all(np.array_equal(state["actor"][k], played_with[k].numpy()) for k in played_with), j
    player = hcp_e(config, _factory, seed=3)
    for state, (episode, _, _) in zip(sent, episodes):
        player._load_acting_state(state)
        hardware = np.broadcast_to(episode.hardware, (len(episode.state), len(episode.hardware)))
        inputs = np.concatenate([episode.state, episode.goal, hardware], axis=1)  # the authors' input
        with torch.no_grad():
            chosen = player.actor(torch.as_tensor(inputs)).numpy()
        np.testing.assert_allclose(episode.action, np.clip(chosen, -1, 1), atol=1e-6)
    moved = [k for k in sent[0]["actor"] if not np.array_equal(sent[0]["actor"][k], sent[3]["actor"][k])]
    assert moved  # the learner's steps did reach the process


def test_hcp_i_plays_overlapped_episodes_with_its_learned_vectors(monkeypatch):
    """Episode j is played with the vectors as the learner had them after j - 1 episodes, as
    the actor's weights are (above), and those vectors move with the learning."""
    import dataclasses

    from hcp_baselines.ddpg_her import collector

    hcp_i = get_algorithm("hcp-i")
    config = dataclasses.replace(hcp_i.preset("smoke"), overlap=True, warmup_episodes=0)
    algorithm = hcp_i(config, _factory, seed=1)
    sent, after = [], [algorithm.embedding.vectors.detach().clone().numpy()]
    start = collector.EpisodeProcess.start
    monkeypatch.setattr(
        collector.EpisodeProcess, "start", lambda self, state, *a: (sent.append(state), start(self, state, *a))
    )
    algorithm.train(Budget(episodes=4), lambda p: after.append(algorithm.embedding.vectors.detach().clone().numpy()))
    assert algorithm.episodes == 4 and algorithm.buffer.size > 0 and len(sent) == 4
    for j, state in enumerate(sent):
        np.testing.assert_array_equal(state["vectors"], after[max(j - 1, 0)], err_msg=f"episode {j}")
    assert not np.array_equal(sent[0]["vectors"], sent[3]["vectors"])  # the learned vectors reached the process


def test_hcp_e_plays_overlapped_episodes_storing_each_steps_vector():
    import dataclasses

    hcp_e = get_algorithm("hcp-e")
    algorithm = hcp_e(dataclasses.replace(hcp_e.preset("smoke"), overlap=True), _world_factory, seed=1)
    algorithm.train(Budget(episodes=3))
    size, stored = algorithm.buffer.size, algorithm.buffer.data
    assert algorithm.episodes == 3 and size > 0
    for vectors, tool in (("hardware", "achieved"), ("next_hardware", "next_achieved")):
        offsets = stored[vectors][:size].reshape(size, -1, 6)[:, :, :3]  # each transition's own configuration
        assert np.allclose(offsets.sum(axis=1), stored[tool][:size], atol=1e-4), vectors


def test_a_failure_in_the_episode_process_reaches_the_learner_with_its_traceback(monkeypatch):
    import dataclasses

    hcp_e = get_algorithm("hcp-e-static")
    algorithm = hcp_e(dataclasses.replace(hcp_e.preset("smoke"), overlap=True), _factory)

    def broken(self, robot=None):
        raise ValueError("the env broke")

    monkeypatch.setattr(type(algorithm), "_collect", broken)  # the forked process inherits it
    with pytest.raises(RuntimeError, match="(?s)episode process failed.*the env broke"):
        algorithm.train(Budget(episodes=2))


def test_exploration_is_uniform_in_the_warm_up_then_uniform_with_p_else_the_policy_plus_its_noise():
    """Reference section 4: 50 warm-up episodes of uniform random actions; afterwards a
    uniformly random action with p = 0.1, else the policy's output plus N(0, 0.1)."""
    import dataclasses

    ddpg = get_algorithm("hcp-e-static")
    algorithm = ddpg(dataclasses.replace(ddpg.preset("smoke"), warmup_episodes=1), _factory, seed=0)
    assert (algorithm.config.random_action, algorithm.config.action_noise) == (0.1, 0.1)
    algorithm._policy = lambda inputs: np.full(algorithm.action_dim, 0.3, dtype=np.float32)

    def far_from_the_policy(actions):  # a uniform row has every entry within 0.45 of 0.3 once in 270
        return np.abs(actions - 0.3).max(axis=1) > 0.45  # a N(0.3, 0.1) row, once in 20,000

    warm_up = np.array([algorithm._explore(None) for _ in range(2000)])
    assert far_from_the_policy(warm_up).mean() > 0.98 and abs(warm_up.std() - 1 / np.sqrt(3)) < 0.02
    algorithm.episodes = 1  # the warm-up is over
    after = np.array([algorithm._explore(None) for _ in range(5000)])
    uniform = far_from_the_policy(after)
    assert 0.08 < uniform.mean() < 0.12
    noisy = after[~uniform]
    assert abs(noisy.mean() - 0.3) < 0.005 and abs(noisy.std() - 0.1) < 0.005


@pytest.mark.parametrize("overlap", [False, True], ids=["sequential", "overlap"])
def test_each_episode_after_the_warm_up_is_followed_by_the_configs_gradient_steps(overlap):
    import dataclasses

    ddpg = get_algorithm("hcp-e-static")
    config = dataclasses.replace(ddpg.preset("smoke"), warmup_episodes=2, gradient_steps=7, overlap=overlap)
    algorithm = ddpg(dataclasses.replace(config, learn_during_warmup=False), _factory, seed=0)
    steps_after, gradient_step = [], algorithm._gradient_step
    algorithm._gradient_step = lambda: steps_after.append(algorithm.episodes) or gradient_step()
    algorithm.train(Budget(episodes=4))
    assert steps_after == [2] * 7 + [3] * 7  # after the third and fourth episodes, none before


@pytest.mark.parametrize("overlap", [False, True], ids=["sequential", "overlap"])
def test_a_callback_that_returns_true_stops_training_after_that_episode(overlap):
    import dataclasses

    ddpg = get_algorithm("hcp-e-static")
    algorithm = ddpg(dataclasses.replace(ddpg.preset("smoke"), overlap=overlap), _factory, seed=0)
    seen = []
    algorithm.train(Budget(episodes=5), callback=lambda progress: seen.append(progress.episodes) or len(seen) == 2)
    assert seen == [1, 2] and algorithm.episodes == 2 and algorithm.steps == 400


def test_every_stored_transition_has_the_envs_reward_and_is_terminal_exactly_where_it_reaches_its_goal():
    """After real episodes, each row of the replay (real and relabelled goals alike) carries
    what the env's `compute_reward` pays for its goal, with its action's penalty, and is
    terminal where, and only where, its next position is within the success distance."""
    import dataclasses

    from hcp_bench.envs.goal_env import ACTION_PENALTY, SUCCESS_DISTANCE

    ddpg = get_algorithm("hcp-e-static")
    algorithm = ddpg(dataclasses.replace(ddpg.preset("smoke"), warmup_episodes=1), _factory, seed=0)
    algorithm.train(Budget(episodes=2))
    rows = {name: values[: algorithm.buffer.size] for name, values in algorithm.buffer.data.items()}
    assert len(rows["reward"]) == 2 * (200 - LATER_GOALS - 1) * (2 + LATER_GOALS)
    penalties = ACTION_PENALTY * np.sum(rows["action"].astype(float) ** 2, axis=1)  # 7 joints: the whole action
    infos = [{"action_penalty": penalty} for penalty in penalties]
    paid = algorithm.env.unwrapped.compute_reward(rows["next_achieved"], rows["goal"], infos)
    np.testing.assert_allclose(rows["reward"], paid, atol=1e-5)
    reached = np.linalg.norm(rows["next_achieved"] - rows["goal"], axis=1) < SUCCESS_DISTANCE
    assert reached.any() and not reached.all()
    np.testing.assert_array_equal(rows["done"], reached.astype(np.float32))
    observation, _ = algorithm.env.reset(seed=0)  # one robot: its HCP-E vector in every row
    assert np.allclose(rows["hardware"], observation["hardware"]) and observation["hardware"].any()
