"""DDPG+HER as the reference has it (SEED Alg. 3, Table 3; reference section 4).

Per episode (200 steps, one robot of the training pool): act with exploration (uniformly
random actions for the first `warmup_episodes`; then a uniformly random action with
probability `random_action`, else the actor's output plus N(0, `action_noise`)), store the
episode the authors' HER way (`hcp_baselines.common.her`), then take `gradient_steps` steps:
critic to r + gamma (1 - done) Q'(s', mu'(s')) with success as terminal, actor to maximise
Q(s, mu(s)), targets updated softly with `tau`. The policy's input is the observation's joint
state, achieved and desired goal, and the robot's `hardware` vector when the variant has one.

`paper` is Table 3 exactly. `cpu` differs where a measurement justifies it, listed in the
config's fields (none yet: `cpu` equals `paper` until the learning runs of issue 11 measure
the differences). `smoke` is a seconds-long run for tests.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch
from torch import nn

from hcp_baselines.common.her import Episode, ReplayBuffer, her_transitions
from hcp_baselines.common.networks import Actor, Critic
from hcp_bench.algorithms import Algorithm, Budget, Progress


@dataclass(frozen=True, kw_only=True)
class DdpgHerConfig:
    actor_lr: float = 1e-4
    critic_lr: float = 1e-4
    critic_weight_decay: float = 1e-3
    gamma: float = 0.99
    tau: float = 0.01
    batch_size: int = 128
    buffer_size: int = 1_000_000
    warmup_episodes: int = 50
    """Episodes of uniformly random actions before the actor acts."""
    random_action: float = 0.1
    """Probability of a uniformly random action after the warm-up."""
    action_noise: float = 0.1
    """Standard deviation of the Gaussian noise on the actor's action."""
    gradient_steps: int = 100
    """Gradient steps after each episode."""
    hidden: tuple[int, ...] = (128, 256, 256)
    action_l2: float = 0.0
    """Penalty on the actor's squared output (OpenAI's HER uses 1.0; the reference none)."""
    torch_threads: int = 1
    """Torch threads in this process (the default made training 16x slower on two cores)."""


PAPER = DdpgHerConfig()
EPISODE_STEPS = 200
"""Steps per episode of the manipulator tasks, when the env does not say."""


class DdpgHer(Algorithm):
    """DDPG+HER without hardware input (the reference's `DDPG+HER` row)."""

    name = "ddpg-her"
    conditions_on = "nothing about the robot (state and goal only)"
    hardware = None
    Config = DdpgHerConfig
    presets = {
        "paper": PAPER,
        "cpu": PAPER,
        "smoke": dataclasses.replace(PAPER, warmup_episodes=1, gradient_steps=5, batch_size=32, buffer_size=20_000),
    }

    def __init__(self, config: DdpgHerConfig, env_factory, *, seed: int = 0, device: str = "cpu") -> None:
        super().__init__(config, env_factory, seed=seed, device=device)
        torch.set_num_threads(config.torch_threads)
        torch.manual_seed(seed)
        self.rng = np.random.default_rng(seed)
        self.env = env_factory(0)
        spaces = self.env.observation_space
        self.state_dim = spaces["observation"].shape[0]
        self.hardware_dim = spaces["hardware"].shape[0] if self.hardware is not None else 0
        self.action_dim = self.env.action_space.shape[0]
        self.episode_steps = getattr(self.env.spec, "max_episode_steps", None) or EPISODE_STEPS
        """Steps per training episode: a `--steps` budget is rounded up to whole episodes."""
        inputs = self.state_dim + 6 + self.hardware_dim
        self.actor = Actor(inputs, self.action_dim, config.hidden).to(device)
        self.critic = Critic(inputs, self.action_dim, config.hidden).to(device)
        self.actor_target = Actor(inputs, self.action_dim, config.hidden).to(device)
        self.critic_target = Critic(inputs, self.action_dim, config.hidden).to(device)
        self.actor_target.load_state_dict(self.actor.state_dict())
        self.critic_target.load_state_dict(self.critic.state_dict())
        self.actor_optimiser = torch.optim.Adam(self.actor.parameters(), lr=config.actor_lr)
        self.critic_optimiser = torch.optim.Adam(
            self.critic.parameters(), lr=config.critic_lr, weight_decay=config.critic_weight_decay
        )
        self.buffer = ReplayBuffer(config.buffer_size, self.state_dim, self.hardware_dim, self.action_dim)
        self.episodes = 0
        self.steps = 0

    # -- acting -----------------------------------------------------------------------------
    def _inputs(self, state, achieved, goal, hardware) -> np.ndarray:
        parts = [state, achieved, goal] + ([hardware] if self.hardware_dim else [])
        return np.concatenate([np.asarray(part, dtype=np.float32).reshape(-1) for part in parts])

    def _policy(self, inputs: np.ndarray) -> np.ndarray:
        with torch.no_grad():
            return self.actor(torch.as_tensor(inputs, device=self.device)[None]).cpu().numpy()[0]

    def act(self, observation: dict[str, Any]) -> np.ndarray:
        hardware = observation.get("hardware", ()) if self.hardware_dim else ()
        inputs = self._inputs(
            observation["observation"], observation["achieved_goal"], observation["desired_goal"], hardware
        )
        return self._policy(inputs).astype(np.float32)

    def _explore(self, inputs: np.ndarray) -> np.ndarray:
        low, high = self.env.action_space.low, self.env.action_space.high
        if self.episodes < self.config.warmup_episodes or self.rng.random() < self.config.random_action:
            return self.rng.uniform(low, high).astype(np.float32)
        noisy = self._policy(inputs) + self.rng.normal(0.0, self.config.action_noise, self.action_dim)
        return np.clip(noisy, low, high).astype(np.float32)

    # -- learning ---------------------------------------------------------------------------
    def train(self, budget: Budget, callback=None) -> None:
        episodes = budget.episodes if budget.episodes is not None else -(-budget.steps // self.episode_steps)
        target_episodes = self.episodes + episodes
        while self.episodes < target_episodes:
            episode, success = self._collect()
            self.buffer.add(her_transitions(episode, self.env.get_wrapper_attr("compute_reward"), self.rng))
            losses = [self._gradient_step() for _ in range(self.config.gradient_steps)]
            self.episodes += 1
            if callback is not None:
                critic, actor = np.mean(losses, axis=0) if losses else (np.nan, np.nan)
                stop = callback(
                    Progress(
                        episodes=self.episodes,
                        steps=self.steps,
                        metrics={"success": float(success), "critic_loss": critic, "actor_loss": actor},
                    )
                )
                if stop:
                    break

    def _collect(self) -> tuple[Episode, bool]:
        observation, info = self.env.reset(seed=int(self.rng.integers(2**31)))
        hardware = np.asarray(observation.get("hardware", np.zeros(0)), dtype=np.float32).reshape(-1)
        rows: dict[str, list] = {
            k: [] for k in ("state", "achieved", "next_state", "next_achieved", "goal", "action", "penalty")
        }
        done = False
        while not done:
            inputs = self._inputs(
                observation["observation"],
                observation["achieved_goal"],
                observation["desired_goal"],
                hardware[: self.hardware_dim],
            )
            action = self._explore(inputs)
            next_observation, _, terminated, truncated, info = self.env.step(action)
            rows["state"].append(observation["observation"])
            rows["achieved"].append(observation["achieved_goal"])
            rows["goal"].append(observation["desired_goal"])
            rows["action"].append(action)
            rows["penalty"].append(info["action_penalty"])
            rows["next_state"].append(next_observation["observation"])
            rows["next_achieved"].append(next_observation["achieved_goal"])
            observation, done = next_observation, terminated or truncated
            self.steps += 1
        arrays = {name: np.asarray(values, dtype=np.float32) for name, values in rows.items()}
        return Episode(hardware=hardware[: self.hardware_dim], **arrays), bool(info["is_success"])

    def _batch(self) -> dict[str, torch.Tensor]:
        sample = self.buffer.sample(self.rng, self.config.batch_size)
        return {name: torch.as_tensor(values, device=self.device) for name, values in sample.items()}

    def _gradient_step(self) -> tuple[float, float]:
        if self.buffer.size == 0:
            return (np.nan, np.nan)
        batch = self._batch()
        hardware = [batch["hardware"]] if self.hardware_dim else []
        inputs = torch.cat([batch["state"], batch["achieved"], batch["goal"], *hardware], dim=-1)
        next_inputs = torch.cat([batch["next_state"], batch["next_achieved"], batch["goal"], *hardware], dim=-1)
        with torch.no_grad():
            target = batch["reward"] + self.config.gamma * (1.0 - batch["done"]) * self.critic_target(
                next_inputs, self.actor_target(next_inputs)
            )
        critic_loss = nn.functional.mse_loss(self.critic(inputs, batch["action"]), target)
        self.critic_optimiser.zero_grad()
        critic_loss.backward()
        self.critic_optimiser.step()
        action = self.actor(inputs)
        actor_loss = -self.critic(inputs, action).mean() + self.config.action_l2 * (action**2).mean()
        self.actor_optimiser.zero_grad()
        actor_loss.backward()
        self.actor_optimiser.step()
        with torch.no_grad():
            for network, target_network in ((self.actor, self.actor_target), (self.critic, self.critic_target)):
                for parameter, target_parameter in zip(network.parameters(), target_network.parameters()):
                    target_parameter.mul_(1.0 - self.config.tau).add_(self.config.tau * parameter)
        return critic_loss.item(), actor_loss.item()

    # -- checkpoints ------------------------------------------------------------------------
    def state_dict(self) -> dict[str, Any]:
        buffer = {
            k: torch.as_tensor(v) if isinstance(v, np.ndarray) else v for k, v in self.buffer.state_dict().items()
        }
        return {
            "actor": self.actor.state_dict(),
            "critic": self.critic.state_dict(),
            "actor_target": self.actor_target.state_dict(),
            "critic_target": self.critic_target.state_dict(),
            "actor_optimiser": self.actor_optimiser.state_dict(),
            "critic_optimiser": self.critic_optimiser.state_dict(),
            "buffer": buffer,
            "episodes": self.episodes,
            "steps": self.steps,
            "rng": self.rng.bit_generator.state,
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        for name in ("actor", "critic", "actor_target", "critic_target", "actor_optimiser", "critic_optimiser"):
            getattr(self, name).load_state_dict(state[name])
        self.buffer.load_state_dict(
            {k: v.numpy() if isinstance(v, torch.Tensor) else v for k, v in state["buffer"].items()}
        )
        self.episodes, self.steps = int(state["episodes"]), int(state["steps"])
        self.rng.bit_generator.state = state["rng"]


class HcpE(DdpgHer):
    """HCP-E: DDPG+HER given the robot's kinematic vector (joint frames from Pinocchio)."""

    name = "hcp-e"
    conditions_on = "the HCP-E kinematic vector (48 numbers: joint frames at q = 0)"
    hardware = "kinematic"


class DdpgHerDynamics(DdpgHer):
    """DDPG+HER given the true dynamics (damping, friction, armature, mass scales)."""

    name = "ddpg-her-dyn"
    conditions_on = "the true dynamics vector (damping, friction, armature, mass scale)"
    hardware = "dynamics"


class DdpgHerRandom(DdpgHer):
    """DDPG+HER given a random vector fixed per robot (is it the information or the width?)."""

    name = "ddpg-her-random"
    conditions_on = "a random vector fixed per robot (a control for HCP-E)"
    hardware = "random"
