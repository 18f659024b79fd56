"""Training speed against Stable-Baselines3 and the machine's matrix rate, measured side by side.

    python benchmarks/train_speed.py [--only step,episode,ppo] [--repeats 3] [--overlap-episodes 20]

One torch thread everywhere; ours and SB3's take turns `--repeats` times and each keeps its
best, so both see the same machine load (this machine's speed changes by a third from one
minute to the next).

- `step`: one DDPG+HER gradient step at the paper's sizes (batch 128, 128-256-256 SELU, the
  HCP-E input with the achieved goal, 68 numbers, as SB3's input of the env's every key has
  it; `achieved_goal_input`): `hcp-e` against SB3's DDPG with the same layer sizes,
  activation and batch (its critic takes the action at the input, which costs 0.3 % more
  multiply-adds). The floor is the step's multiply-adds at the matrix rate measured here on
  the step's largest layer shape, 128 x 256 x 256.
- `episode`: one training episode on the nominal type-I reacher, 200 env steps with the
  actor acting plus 100 gradient steps: `hcp-e` against SB3 DDPG with its `HerReplayBuffer`
  (4 goals per transition, `future`), the same networks, input (68 numbers) and batch.
  Then the same with `overlap` (the next episode played in a second process while the
  learner steps), timed over `--overlap-episodes` episodes of one `train` call, the first of
  which cannot overlap and which pays for starting the process. A run's `train` calls are
  500 episodes long (one per validation), so 20 is closer to a run than the 6 used before.
- `ppo`: env steps per second while training on the nominal hopper, 8 actors, 256 steps per
  actor and rollout (Table 4 has 2048; shorter keeps the benchmark short, and both sides get
  the same), 5 epochs of minibatches of 512: `ppo` (its actors in 2 worker processes, its
  default; and again in one process, `workers=1`, the resources SB3 has) against SB3 PPO with 8
  envs in a `DummyVecEnv`.

It prints each measurement and the ratio SB3 / ours (above 1: ours is faster).
"""

from __future__ import annotations

import argparse
import dataclasses
import functools
import time

import gymnasium
import numpy as np
import torch
from torch import nn

import hcp_bench  # noqa: F401  (registers the env ids)
from hcp_bench.algorithms import Budget, get_algorithm
from hcp_bench.robots.sampling import uniform_robot
from hcp_bench.robots.spec import RobotSpec
from hcp_bench.wrappers import HardwareObservation

BATCH = 128
HIDDEN = (128, 256, 256)


def nominal(kind: str) -> RobotSpec:
    """The benchmark's robot of `kind`: nominal lengths, light damping, no friction."""
    return uniform_robot(
        kind, f"benchmark-{kind}", damping=0.01, friction=0.0, armature=0.1 if kind == "hopper" else 0.01
    )


def reacher(index: int = 0):
    return HardwareObservation(gymnasium.make("hcp_bench/Reacher-v0", robot=nominal("I")), "kinematic")


def hopper(index: int = 0):
    return gymnasium.make("hcp_bench/Hopper-v0", robot=nominal("hopper"))


def alternated(functions, repeats: int, keep=min) -> list[float]:
    """Each function's best result (`keep`) over `repeats` rounds, the functions taking turns
    within each round, so that a change in the machine's speed reaches all of them."""
    rounds = [[function() for function in functions] for _ in range(repeats)]
    return [keep(results) for results in zip(*rounds)]


# -- the floor ------------------------------------------------------------------------------
def step_multiply_adds(inputs: int = 68, actions: int = 7) -> int:
    """Multiply-adds of one DDPG step on a batch: target actor and critic forward; critic
    forward and backward (a backward pass costs two forwards); actor forward, critic forward,
    both backward."""
    widths = (inputs, *HIDDEN)
    actor = sum(a * b for a, b in zip(widths, (*HIDDEN, actions)))
    critic = inputs * HIDDEN[0] + (HIDDEN[0] + actions) * HIDDEN[1] + HIDDEN[1] * HIDDEN[2] + HIDDEN[2]
    return BATCH * ((actor + critic) + 3 * critic + 3 * (actor + critic))


def matrix_rate(seconds: float = 1.0) -> float:
    """FLOP/s of a 128 x 256 by 256 x 256 product (the step's largest layer), one thread."""
    a, b = torch.randn(BATCH, 256), torch.randn(256, 256)
    for _ in range(50):
        a @ b
    count, started = 0, time.perf_counter()
    while time.perf_counter() - started < seconds:
        for _ in range(100):
            a @ b
        count += 100
    return 2 * BATCH * 256 * 256 * count / (time.perf_counter() - started)


# -- one gradient step ----------------------------------------------------------------------
def ours_gradient_step(steps: int = 200) -> float:
    hcp_e = get_algorithm("hcp-e")
    config = dataclasses.replace(hcp_e.preset("paper"), gradient_steps=0, achieved_goal_input=True)
    algorithm = hcp_e(config, reacher, seed=0)
    algorithm.train(Budget(episodes=2))  # fills the replay
    for _ in range(20):
        algorithm._gradient_step()
    started = time.perf_counter()
    for _ in range(steps):
        algorithm._gradient_step()
    return (time.perf_counter() - started) / steps


def _sb3_ddpg(env, her: bool, gradient_steps: int, learning_starts: int):
    from stable_baselines3 import DDPG, HerReplayBuffer
    from stable_baselines3.common.noise import NormalActionNoise

    actions = env.action_space.shape[0]
    kwargs = {}
    if her:
        kwargs = dict(
            replay_buffer_class=HerReplayBuffer,
            replay_buffer_kwargs=dict(n_sampled_goal=4, goal_selection_strategy="future", copy_info_dict=True),
        )
    return DDPG(
        "MultiInputPolicy",
        env,
        learning_rate=1e-4,
        buffer_size=1_000_000,
        learning_starts=learning_starts,
        batch_size=BATCH,
        tau=0.01,
        gamma=0.99,
        train_freq=(1, "episode"),
        gradient_steps=gradient_steps,
        action_noise=NormalActionNoise(np.zeros(actions), 0.1 * np.ones(actions)),
        policy_kwargs=dict(net_arch=list(HIDDEN), activation_fn=nn.SELU),
        device="cpu",
        seed=0,
        **kwargs,
    )


def sb3_gradient_step(steps: int = 200) -> float:
    model = _sb3_ddpg(reacher(), her=False, gradient_steps=0, learning_starts=0)
    model.learn(total_timesteps=400)  # two episodes into the replay
    model.train(gradient_steps=20, batch_size=BATCH)
    started = time.perf_counter()
    model.train(gradient_steps=steps, batch_size=BATCH)
    return (time.perf_counter() - started) / steps


# -- one training episode -------------------------------------------------------------------
def ours_episode(episodes: int = 3, overlap: bool = False) -> float:
    hcp_e = get_algorithm("hcp-e")
    config = dataclasses.replace(hcp_e.preset("paper"), warmup_episodes=1, overlap=overlap, achieved_goal_input=True)
    algorithm = hcp_e(config, reacher, seed=0)
    algorithm.train(Budget(episodes=2))
    started = time.perf_counter()
    algorithm.train(Budget(episodes=episodes))
    return (time.perf_counter() - started) / episodes


def sb3_episode(episodes: int = 3) -> float:
    env = reacher()
    model = _sb3_ddpg(env, her=True, gradient_steps=100, learning_starts=200)
    model.learn(total_timesteps=400)
    started = time.perf_counter()
    model.learn(total_timesteps=200 * episodes, reset_num_timesteps=False)
    return (time.perf_counter() - started) / episodes


# -- PPO on the hopper ----------------------------------------------------------------------
PPO_ROLLOUT = 256


def ours_ppo(rollouts: int = 2, workers: int = 2) -> float:
    ppo = get_algorithm("ppo")
    config = dataclasses.replace(ppo.preset("paper"), rollout_steps=PPO_ROLLOUT, workers=workers)
    algorithm = ppo(config, hopper, seed=0)
    algorithm.train(Budget(steps=1))  # starts the actors
    started = time.perf_counter()
    algorithm.train(Budget(steps=rollouts * 8 * PPO_ROLLOUT))
    elapsed = time.perf_counter() - started
    algorithm.close()
    return rollouts * 8 * PPO_ROLLOUT / elapsed


def sb3_ppo(rollouts: int = 2) -> float:
    from stable_baselines3 import PPO
    from stable_baselines3.common.env_util import make_vec_env

    env = make_vec_env(hopper, n_envs=8, seed=0)
    model = PPO(
        "MlpPolicy",
        env,
        learning_rate=1e-4,
        n_steps=PPO_ROLLOUT,
        batch_size=512,
        n_epochs=5,
        gamma=0.99,
        gae_lambda=0.95,
        clip_range=0.2,
        ent_coef=0.015,
        vf_coef=0.5,
        max_grad_norm=1.0,
        policy_kwargs=dict(net_arch=dict(pi=[128, 128], vf=[128, 128]), activation_fn=nn.SELU),
        device="cpu",
        seed=0,
    )
    model.learn(total_timesteps=8 * PPO_ROLLOUT)
    started = time.perf_counter()
    model.learn(total_timesteps=rollouts * 8 * PPO_ROLLOUT, reset_num_timesteps=False)
    return rollouts * 8 * PPO_ROLLOUT / (time.perf_counter() - started)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", default="step,episode,ppo")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--overlap-episodes", type=int, default=20)
    args = parser.parse_args()
    torch.set_num_threads(1)
    parts = set(args.only.split(","))
    import platform

    import stable_baselines3

    from hcp_bench.runner.train import _machine, git_commit

    print(f"{_machine('cpu')}; Python {platform.python_version()}, torch {torch.__version__} (one thread), ", end="")
    print(f"Stable-Baselines3 {stable_baselines3.__version__}; hcp-bench at {git_commit()}")
    if "step" in parts:
        rate = matrix_rate()
        floor = 2 * step_multiply_adds() / rate
        ours, sb3 = alternated([ours_gradient_step, sb3_gradient_step], args.repeats)
        print(f"matrix rate {rate / 1e9:.1f} GFLOP/s; a step is {2 * step_multiply_adds() / 1e6:.0f} MFLOP")
        print(f"gradient step: floor {floor * 1e3:.2f} ms, ours {ours * 1e3:.2f} ms, SB3 DDPG {sb3 * 1e3:.2f} ms")
        print(f"  SB3 / ours {sb3 / ours:.2f}; ours / floor {ours / floor:.2f}")
    if "episode" in parts:
        overlap = functools.partial(ours_episode, episodes=args.overlap_episodes, overlap=True)
        ours, overlapped, sb3 = alternated([ours_episode, overlap, sb3_episode], args.repeats)
        print(f"training episode: ours {ours:.2f} s, SB3 DDPG + HER {sb3:.2f} s; SB3 / ours {sb3 / ours:.2f}")
        print(
            f"  with overlap: {overlapped:.2f} s ({overlapped / ours:.2f} of the sequential episode); "
            f"SB3 / ours {sb3 / overlapped:.2f}"
        )
    if "ppo" in parts:
        in_process = functools.partial(ours_ppo, workers=1)
        ours, alone, sb3 = alternated([ours_ppo, in_process, sb3_ppo], args.repeats, keep=max)
        print(f"PPO env steps/s while training: ours {ours:.0f}, SB3 {sb3:.0f}; ours / SB3 {ours / sb3:.2f}")
        print(f"  ours in one process, as SB3's DummyVecEnv: {alone:.0f}; ours / SB3 {alone / sb3:.2f}")


if __name__ == "__main__":
    main()
