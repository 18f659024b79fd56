"""How outside users will train on the envs: Stable-Baselines3 with its HER replay buffer."""

import gymnasium
from stable_baselines3 import SAC, HerReplayBuffer

import hcp_bench  # noqa: F401
from hcp_bench.wrappers import HardwareObservation


def test_sac_with_her_trains_on_hardware_conditioned_reacher():
    env = HardwareObservation(gymnasium.make("hcp_bench/Reacher-v0", split="reacher-E"), "kinematic")
    model = SAC(
        "MultiInputPolicy",
        env,
        replay_buffer_class=HerReplayBuffer,
        replay_buffer_kwargs={"n_sampled_goal": 4, "goal_selection_strategy": "future"},
        learning_starts=200,
        batch_size=64,
        policy_kwargs={"net_arch": [32, 32]},
        seed=0,
        device="cpu",
    )
    model.learn(total_timesteps=600)  # three episodes of 200 steps
    assert model.replay_buffer.size() > 0
    observation, _ = env.reset(seed=1)
    action, _ = model.predict(observation, deterministic=True)
    assert env.action_space.contains(action)
