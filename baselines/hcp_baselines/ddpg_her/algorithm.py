"""DDPG+HER as the reference has it (SEED Alg. 3, Table 3; reference section 4).

Per episode (200 steps, one robot of the training pool): act with exploration (uniformly
random actions for the first `warmup_episodes`; then a uniformly random action with
probability `random_action`, else the actor's output plus N(0, `action_noise`)), store the
episode the authors' HER way (`hcp_baselines.common.her`), then (after the warm-up, as the
authors' code does; from the first episode with `learn_during_warmup`) take `gradient_steps` steps:
critic to r + gamma (1 - done) Q'(s', mu'(s')) with success as terminal, actor to maximise
Q(s, mu(s)), targets updated softly with `tau`. The policy's input is the observation's joint
state and desired goal, and the robot's `hardware` vector when the variant has one, as the
authors' (the achieved goal, the POI's position, only with `achieved_goal_input`).

`paper` is Table 3 exactly, with the authors' code for what the table leaves out. `cpu`
(`CPU_CHANGES`) takes the gradient steps from the first episode, decays the critic's biases
too, and takes steps ten times larger (lr 1e-3) with OpenAI's penalty on the actor's squared
output: at the authors' input it
reached 80 % and 90 % of the calibration goals within 3,000 episodes on seeds 0 and 1, where
the paper's step sizes reached 40 % at best on seed 0 (docs/algorithms.md). `smoke` is a
seconds-long run for tests.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, ClassVar

import gymnasium
import numpy as np
import torch

from hcp_baselines.common.embedding import LearnedVectors, RobotEmbedding, pool_robot_ids
from hcp_baselines.common.her import Episode, ReplayBuffer, her_transitions
from hcp_baselines.common.networks import Actor, Critic
from hcp_baselines.ddpg_her import update
from hcp_bench.algorithms import Algorithm, Budget, Progress, UnsupportedEnv
from hcp_bench.algorithms.config import check_fields
from hcp_bench.wrappers import changes_each_step


@dataclass(frozen=True, kw_only=True)
class DdpgHerConfig:
    actor_lr: float = 1e-4
    critic_lr: float = 1e-4
    critic_weight_decay: float = 1e-3
    decay_biases: bool = False
    """Whether the critic's weight decay reaches its biases too. The authors' optimiser spares
    them (CODE `HCP-E/mutils.py`, `add_weight_decay`: no decay for parameters named `bias`);
    `cpu` decays them, as every DDPG+HER figure in docs/algorithms.md was measured."""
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
    learn_during_warmup: bool = False
    """Take the gradient steps after the warm-up's episodes too. The authors' code (CODE
    `HCP-E/ddpg.py`) starts them after the warm-up; `cpu` takes them from the first episode,
    as every figure in docs/algorithms.md was measured."""
    hidden: tuple[int, ...] = (128, 256, 256)
    achieved_goal_input: bool = False
    """Give the networks the achieved goal (the POI's position) too. The authors' networks see
    the joint state and the goal only (CODE `HCP-E/env_base.py`, `get_obs`; SEED C.1: "only
    joint angles and joint velocities as the state"). The POI's position follows from the
    robot's kinematics, so with it a policy without hardware input is told part of what HCP-E
    adds: `ddpg-her` then transfers as well as `hcp-e` (docs/algorithms.md). Every DDPG+HER
    figure measured before 2026-12-17 evening had it on."""
    action_l2: float = 0.0
    """Penalty on the actor's squared output (OpenAI's HER uses 1.0; the reference none)."""
    torch_threads: int = 1
    """Torch threads in this process (the default made training 16x slower on two cores)."""
    overlap: bool = False
    """Play the next episode in a second process while the learner takes this one's gradient
    steps (`hcp_baselines.ddpg_her.collector`): both cores busy, the explorer's weights one
    episode's gradient steps behind. Off in `paper` (the reference's loop is sequential)."""

    FIELDS_ADDED: ClassVar[dict[str, Any]] = {
        "achieved_goal_input": True,
        "learn_during_warmup": True,
        "decay_biases": True,
    }
    """What a config recorded before each of these fields existed ran with (`recorded_config`):
    until 183f3ca the achieved goal was in the networks' input, until 2bc5022 the gradient
    steps began with the first episode, and until `decay_biases` came (2026-12-18) the
    critic's biases were decayed."""

    def __post_init__(self) -> None:
        check_fields(
            self,
            positive=("actor_lr", "critic_lr", "batch_size", "buffer_size", "hidden", "torch_threads"),
            non_negative=("critic_weight_decay", "warmup_episodes", "action_noise", "gradient_steps", "action_l2"),
            fractions=("gamma", "tau", "random_action"),
        )


PAPER = DdpgHerConfig()
CPU_CHANGES = dict(learn_during_warmup=True, actor_lr=1e-3, critic_lr=1e-3, action_l2=1.0, decay_biases=True)
"""`cpu`: `paper` with
- the gradient steps taken during the warm-up too (5,000 more on the first 50 episodes'
  random actions), as every DDPG+HER figure was measured;
- the critic's weight decay on its biases too, as every DDPG+HER figure was measured (the
  authors spare them; not measured that way);
- actor and critic lr 1e-3 (Table 3: 1e-4) and a penalty of 1.0 on the actor's squared
  output (Table 3: none; OpenAI's HER uses it), since 2026-12-17: on the calibration robot,
  at the authors' input, seed 0 reached 80 % of the goals at 2,400 episodes (40 % at best
  with lr 1e-4 and no penalty) and seed 1 90 % at 2,600, where the target is 80 % within
  3,000 (docs/algorithms.md, "`cpu` since 2026-12-17"). The issue's calibration before the
  work had found the same setting best (issue 11: 80 % at 3,000 on seed 1, 10 goals).
HCP-I's vectors keep their step size (1e-4, `embedding_lr`); not measured at 1e-3."""
SMOKE = dict(warmup_episodes=1, gradient_steps=5, batch_size=32, buffer_size=20_000, learn_during_warmup=True)
"""What the `smoke` presets change: a seconds-long run for tests."""
EPISODE_STEPS = 200
"""Steps per episode of the manipulator tasks, when the env does not say."""


def decay_groups(network: torch.nn.Module, weight_decay: float, decay_biases: bool) -> list[dict[str, Any]]:
    """Adam's parameter groups for `network` with `weight_decay`: one group, or, where biases
    are spared as the authors' `add_weight_decay` spares them, its weights and then its biases
    without decay."""
    if decay_biases:
        return [{"params": list(network.parameters()), "weight_decay": weight_decay}]
    named = list(network.named_parameters())
    biases = [p for name, p in named if "bias" in name]
    weights = [p for name, p in named if "bias" not in name]
    return [{"params": weights, "weight_decay": weight_decay}, {"params": biases, "weight_decay": 0.0}]


def adam(parameters, **settings) -> torch.optim.Adam:
    """Adam with its fused kernel (one call per step for all parameters; the same update)."""
    return torch.optim.Adam(parameters, fused=True, **settings)


class DdpgHer(Algorithm):
    """DDPG+HER without hardware input (the reference's `DDPG+HER` row)."""

    name = "ddpg-her"
    conditions_on = "nothing about the robot (state and goal only)"
    hardware = None
    hardware_per_step = False
    """Whether the hardware vector changes with the robot's configuration, so that each
    transition stores its step's vector and the next step's (`kinematic_world`): set from
    `hardware` for each subclass, never by hand."""
    Config = DdpgHerConfig
    replay_keys = ("buffer",)
    optimiser_keys = ("actor_optimiser", "critic_optimiser")
    presets = {
        "paper": PAPER,
        "cpu": dataclasses.replace(PAPER, **CPU_CHANGES),
        "smoke": dataclasses.replace(PAPER, **SMOKE),
    }

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        cls.hardware_per_step = cls.hardware is not None and changes_each_step(cls.hardware)

    def __init__(self, config: DdpgHerConfig, env_factory, *, seed: int = 0, device: str = "cpu") -> None:
        super().__init__(config, env_factory, seed=seed, device=device)
        if config.overlap and torch.device(device).type != "cpu":
            raise UnsupportedEnv(
                f"{self.name}: overlap plays episodes in a forked process, and CUDA cannot be used "
                f"after a fork: run it on --device cpu, or with overlap off on {device}"
            )
        torch.set_num_threads(config.torch_threads)
        torch.manual_seed(seed)
        self.rng = np.random.default_rng(seed)
        self.env = env_factory(0)
        spaces = self.env.observation_space
        if not isinstance(spaces, gymnasium.spaces.Dict) or "desired_goal" not in spaces.spaces:
            self.env.close()
            raise UnsupportedEnv(
                f"{self.name} needs a goal env (a Dict observation with desired_goal), as the "
                "manipulator tasks are; for the hopper use ppo"
            )
        self.state_dim = spaces["observation"].shape[0]
        self.hardware_dim, stored_dim = self._hardware_sizes(spaces)
        self.action_dim = self.env.action_space.shape[0]
        self.episode_steps = getattr(self.env.spec, "max_episode_steps", None) or EPISODE_STEPS
        """Steps per training episode: a `--steps` budget is rounded up to whole episodes."""
        inputs = self.state_dim + 3 * (1 + config.achieved_goal_input) + self.hardware_dim
        self.actor = Actor(inputs, self.action_dim, config.hidden).to(device)
        self.critic = Critic(inputs, self.action_dim, config.hidden).to(device)
        self.actor_target = Actor(inputs, self.action_dim, config.hidden).to(device)
        self.critic_target = Critic(inputs, self.action_dim, config.hidden).to(device)
        self.actor_target.load_state_dict(self.actor.state_dict())
        self.critic_target.load_state_dict(self.critic.state_dict())
        self.actor_optimiser = adam(self.actor.parameters(), lr=config.actor_lr)
        self.critic_optimiser = adam(
            decay_groups(self.critic, config.critic_weight_decay, config.decay_biases), lr=config.critic_lr
        )
        update.check_fused_adam(self.actor_optimiser)
        update.check_fused_adam(self.critic_optimiser)
        self._layers = update.NetworkLayers.of(self.actor, self.critic, self.actor_target, self.critic_target)
        self._online = [*self.actor.parameters(), *self.critic.parameters()]
        self._targets = [*self.actor_target.parameters(), *self.critic_target.parameters()]
        self.buffer = ReplayBuffer(
            config.buffer_size, self.state_dim, stored_dim, self.action_dim, per_step_hardware=self.hardware_per_step
        )
        self.episodes = 0
        self.steps = 0

    # -- what the robot contributes (overridden by HCP-I) ------------------------------------
    def _hardware_sizes(self, spaces) -> tuple[int, int]:
        """The hardware part of the networks' input, and what each stored transition carries."""
        size = spaces["hardware"].shape[0] if self.hardware is not None else 0
        return size, size

    def _episode_hardware(self, observation: dict[str, Any], info: dict[str, Any]) -> tuple[np.ndarray, np.ndarray]:
        """For an episode that starts with `observation`: what its transitions store, and the
        hardware input the policy acts with."""
        vector = np.asarray(observation.get("hardware", np.zeros(0)), dtype=np.float32).reshape(-1)
        return vector, vector

    def _hardware_input(self, stored: torch.Tensor) -> torch.Tensor:
        """The networks' hardware input for a batch of stored hardware columns."""
        return stored

    def _step_embedding(self) -> None:
        """Applies the critic loss's gradient to learned hardware vectors, if there are any."""

    # -- acting -----------------------------------------------------------------------------
    def _inputs(self, state, achieved, goal, hardware) -> np.ndarray:
        parts = [state, *([achieved] if self.config.achieved_goal_input else []), goal]
        parts += [hardware] if self.hardware_dim else []
        return np.concatenate([np.asarray(part, dtype=np.float32).reshape(-1) for part in parts])

    def _policy(self, inputs: np.ndarray) -> np.ndarray:
        """The actor's action for one input (its layers called directly: a module call per
        layer cost as much as the products at one row)."""
        with torch.no_grad():
            observation = torch.as_tensor(inputs, device=self.device)[None]
            return update.actor_forward(self._layers.actor, observation).output.cpu().numpy()[0]

    def act(self, observation: dict[str, Any]) -> np.ndarray:
        hardware = observation.get("hardware", ()) if self.hardware_dim else ()
        return self._act_with(observation, hardware)

    def _act_with(self, observation: dict[str, Any], hardware) -> np.ndarray:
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
        if self.config.overlap and episodes > 1:
            self._train_overlapped(target_episodes, callback)
            return
        while self.episodes < target_episodes:
            if self._learn_from(*self._collect(), callback):
                break

    def _train_overlapped(self, target_episodes: int, callback) -> None:
        """`train` with the episodes played by an `EpisodeProcess`, one ahead of the learner."""
        from hcp_baselines.ddpg_her.collector import EpisodeProcess

        player = EpisodeProcess(self)
        try:
            player.start(self._acting_state(), self.episodes, int(self.rng.integers(2**31)))
            while self.episodes < target_episodes:
                episode, success, steps = player.result()
                self.steps += steps
                if self.episodes + 1 < target_episodes:  # the next one plays while this one trains
                    player.start(self._acting_state(), self.episodes + 1, int(self.rng.integers(2**31)))
                if self._learn_from(episode, success, callback):
                    break
        finally:
            player.close()

    def _learn_from(self, episode: Episode, success: bool, callback) -> bool:
        """Stores a played episode, takes the gradient steps, reports; True if told to stop."""
        self.buffer.add(her_transitions(episode, self.env.get_wrapper_attr("compute_reward"), self.rng))
        learns = self.config.learn_during_warmup or self.episodes >= self.config.warmup_episodes
        losses = [self._gradient_step() for _ in range(self.config.gradient_steps if learns else 0)]
        self.episodes += 1
        if callback is None:
            return False
        critic, actor = np.mean(losses, axis=0) if losses else (np.nan, np.nan)
        metrics = {"success": float(success), "critic_loss": critic, "actor_loss": actor}
        return bool(callback(Progress(episodes=self.episodes, steps=self.steps, metrics=metrics)))

    def _acting_state(self) -> dict[str, Any]:
        """What an `EpisodeProcess` needs to act as this learner does now: copies (numpy, so
        nothing goes through shared memory, and later steps do not change them)."""
        return {"actor": {k: v.detach().cpu().numpy().copy() for k, v in self.actor.state_dict().items()}}

    def _load_acting_state(self, state: dict[str, Any]) -> None:
        self.actor.load_state_dict({k: torch.from_numpy(v) for k, v in state["actor"].items()})

    def _collect(self, robot: Any = None) -> tuple[Episode, bool]:
        """One exploring episode, on the pool's next robot or on `robot` (an id or a spec)."""
        options = None if robot is None else {"robot": robot}
        observation, info = self.env.reset(seed=int(self.rng.integers(2**31)), options=options)
        stored, hardware = self._episode_hardware(observation, info)
        per_step = ("hardware", "next_hardware") if self.hardware_per_step else ()
        rows: dict[str, list] = {
            k: [] for k in ("state", "achieved", "next_state", "next_achieved", "goal", "action", "penalty", *per_step)
        }
        done = False
        while not done:
            if per_step:
                hardware = observation["hardware"]
            inputs = self._inputs(
                observation["observation"],
                observation["achieved_goal"],
                observation["desired_goal"],
                hardware,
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
            if per_step:
                rows["hardware"].append(hardware)
                rows["next_hardware"].append(next_observation["hardware"])
            observation, done = next_observation, terminated or truncated
            self.steps += 1
        arrays = {name: np.asarray(values, dtype=np.float32) for name, values in rows.items()}
        arrays.setdefault("hardware", stored)
        return Episode(**arrays), bool(info["is_success"])

    def _batch(self) -> dict[str, torch.Tensor]:
        sample = self.buffer.sample(self.rng, self.config.batch_size)
        return {name: torch.as_tensor(values, device=self.device) for name, values in sample.items()}

    def _batch_inputs(self, batch: dict[str, torch.Tensor], state: str, achieved: str, hardware: torch.Tensor):
        """The networks' input columns of a batch, as `_inputs` has them for one row."""
        return [batch[state], *([batch[achieved]] if self.config.achieved_goal_input else []), batch["goal"], hardware]

    def _gradient_step(self, train_networks: bool = True) -> tuple[float, float]:
        """One critic and one actor step on a replay batch; with `train_networks` False only
        learned hardware vectors move (HCP-I's adaptation with the networks frozen). The passes
        are written out (`hcp_baselines.ddpg_her.update`); the update is autograd's."""
        if self.buffer.size == 0:
            return (np.nan, np.nan)
        batch = self._batch()
        hardware = self._hardware_input(batch["hardware"])
        next_hardware = batch["next_hardware"] if self.hardware_per_step else hardware
        layers, gamma = self._layers, self.config.gamma
        with torch.no_grad():
            inputs = torch.cat(self._batch_inputs(batch, "state", "achieved", hardware), dim=-1)
            next_inputs = torch.cat(self._batch_inputs(batch, "next_state", "next_achieved", next_hardware), dim=-1)
            next_action = update.actor_forward(layers.actor_target, next_inputs).output
            next_q = update.critic_forward(layers.critic_target, next_inputs, next_action).output
            target = torch.addcmul(batch["reward"], 1.0 - batch["done"], next_q, value=gamma)
            critic_pass = update.critic_forward(layers.critic, inputs, batch["action"])
            error = critic_pass.output - target
            batch_size = len(error)
            critic_loss = error.dot(error) / batch_size  # mean squared error
            _, grad_inputs = update.critic_backward(
                layers.critic, critic_pass, error * (2.0 / batch_size), input_grad=hardware.requires_grad
            )
        if hardware.requires_grad:  # learned vectors: the critic's loss reaches them through autograd
            hardware.backward(grad_inputs[:, -hardware.shape[1] :])
        self._step_embedding()
        if not train_networks:
            return critic_loss.item(), np.nan
        with torch.no_grad():
            update.adam_step(self.critic_optimiser)
            actor_pass = update.actor_forward(layers.actor, inputs)
            action = actor_pass.output
            q_pass = update.critic_forward(layers.critic, inputs, action)  # no weight gradients needed
            grad_action, _ = update.critic_backward(
                layers.critic, q_pass, torch.full_like(q_pass.output, -1.0 / batch_size), weights=False
            )
            actor_loss = -q_pass.output.mean()
            if self.config.action_l2:
                actor_loss += self.config.action_l2 * action.pow(2).mean()
                grad_action = grad_action + action * (2.0 * self.config.action_l2 / action.numel())
            update.actor_backward(layers.actor, actor_pass, grad_action)
            update.adam_step(self.actor_optimiser)
            torch._foreach_lerp_(self._targets, self._online, self.config.tau)  # target += tau (online - target)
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
    """HCP-E as the authors' code computes it, which produced the paper's numbers: DDPG+HER
    given the robot's kinematic vector at the current configuration, in world axes, every step
    (`kinematic_world`; CODE `HCP-E/env_base.py`, `get_xpos_xrot`). Its position offsets add up
    to the tool's position, so it tells the networks where the tool is; `hcp-e-static` and
    `ddpg-her-tool` are the two controls that separate the description from the pose."""

    name = "hcp-e"
    conditions_on = "the authors' per-step HCP-E vector (48 numbers: joint frames now, world axes)"
    hardware = "kinematic_world"


class HcpEStatic(DdpgHer):
    """A control for HCP-E: the kinematic vector at q = 0, once per robot (each offset in the
    previous joint's frame), which describes the robot and not where its tool is."""

    name = "hcp-e-static"
    conditions_on = "the HCP-E kinematic vector at q = 0 (48 numbers, once per robot; a control)"
    hardware = "kinematic"


class DdpgHerTool(DdpgHer):
    """A control for HCP-E: DDPG+HER given the tool point's world position and the tool frame's
    rotation at the simulator's current angles (`tool_pose`, 6 numbers) and no hardware
    vector, what a practitioner would give a policy. Does HCP-E add anything beyond its pose?"""

    name = "ddpg-her-tool"
    conditions_on = "the tool's pose now (world position and frame rotation, 6 numbers; a control)"
    hardware = "tool_pose"


class HcpEDynamics(DdpgHer):
    """HCP-E with the true dynamics too (SEED Fig. 12's HCP-E+dynamics): 48 + 28 numbers."""

    name = "hcp-e-dyn"
    conditions_on = "the authors' per-step HCP-E vector and the true dynamics vector (48 + 28 numbers)"
    hardware = "kinematic_world+dynamics"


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


@dataclass(frozen=True, kw_only=True)
class HcpIConfig(DdpgHerConfig):
    embedding_dim: int = 32
    """Numbers per learned robot vector (SEED Table 4 gives 32 for the hopper)."""
    embedding_lr: float = 1e-4
    """Adam's step size for the vectors (the networks' own in `paper`; `cpu` keeps it)."""

    def __post_init__(self) -> None:
        super().__post_init__()
        check_fields(self, positive=("embedding_dim", "embedding_lr"))


class HcpI(LearnedVectors, DdpgHer):
    """HCP-I: DDPG+HER given a learned vector per training robot (reference section 3).

    The vectors (`RobotEmbedding`, N(0, 1) at the start) enter the networks where HCP-E's
    vector does and are trained by the critic's loss; the actor's loss, which would move a
    robot's vector to wherever Q is high, does not touch them. Transitions store the robot's
    row. A robot outside the training pool acts with the mean vector until `adapt` fits one.
    """

    name = "hcp-i"
    conditions_on = "a learned vector per training robot (HCP-I; new robots need adapt)"
    hardware = None
    Config = HcpIConfig
    optimiser_keys = (*DdpgHer.optimiser_keys, "embedding_optimiser")
    presets = {
        "paper": HcpIConfig(),
        "cpu": HcpIConfig(**CPU_CHANGES),
        "smoke": HcpIConfig(**SMOKE),
    }

    def __init__(self, config: HcpIConfig, env_factory, *, seed: int = 0, device: str = "cpu") -> None:
        super().__init__(config, env_factory, seed=seed, device=device)
        self.embedding = RobotEmbedding(pool_robot_ids(self.env), config.embedding_dim, seed).to(device)
        self.embedding_optimiser = adam(self.embedding.parameters(), lr=config.embedding_lr)
        self.adapted: RobotEmbedding | None = None
        """The vectors `adapt` fitted to new robots."""
        self._use_table(self.embedding, self.embedding_optimiser)

    def _use_table(self, table: RobotEmbedding, optimiser: torch.optim.Optimizer) -> None:
        """Makes `table` the one that episodes and gradient steps use and train."""
        self.table, self.table_optimiser = table, optimiser

    def _hardware_sizes(self, spaces) -> tuple[int, int]:
        return self.config.embedding_dim, 1

    def _episode_hardware(self, observation, info) -> tuple[np.ndarray, np.ndarray]:
        row = self.table.row(info["robot_id"])
        return np.array([row], dtype=np.float32), self.table.vector(info["robot_id"]).cpu().numpy()

    def _hardware_input(self, stored: torch.Tensor) -> torch.Tensor:
        return self.table(stored.squeeze(-1))

    def _step_embedding(self) -> None:
        self.table_optimiser.step()
        self.table_optimiser.zero_grad()

    def _acting_state(self) -> dict[str, Any]:
        return {**super()._acting_state(), "vectors": self.table.vectors.detach().cpu().numpy().copy()}

    def _load_acting_state(self, state: dict[str, Any]) -> None:
        super()._load_acting_state(state)
        self.table.vectors.data.copy_(torch.from_numpy(state["vectors"]))

    def adapt(self, robots, episodes: int, mode: str = "embedding") -> None:
        """A fresh N(0, 1) vector for each of `robots` (ids or specs), then `episodes` exploring
        episodes on each, round robin, each followed by the usual gradient steps on a replay of
        the new robots only: the vectors alone move (`mode="embedding"`) or the networks too
        (`"all"`). The training robots' vectors stay as they were."""
        self._fresh_vectors(robots, mode)
        training_buffer, self.buffer = (
            self.buffer,
            ReplayBuffer(self.config.buffer_size, self.state_dim, 1, self.action_dim),
        )
        self._use_table(self.adapted, adam(self.adapted.parameters(), lr=self.config.embedding_lr))
        counters = (self.episodes, self.steps)  # adaptation is not training: the counters stay
        try:
            for _ in range(episodes):
                for robot in robots:
                    episode, _ = self._collect(robot)
                    self.buffer.add(her_transitions(episode, self.env.get_wrapper_attr("compute_reward"), self.rng))
                    for _ in range(self.config.gradient_steps):
                        self._gradient_step(train_networks=mode == "all")
        finally:
            self.buffer = training_buffer
            self._use_table(self.embedding, self.embedding_optimiser)
            self.episodes, self.steps = counters

    def state_dict(self) -> dict[str, Any]:
        return {
            **super().state_dict(),
            **self._vectors_state(),
            "embedding_optimiser": self.embedding_optimiser.state_dict(),
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        super().load_state_dict(state)
        self._load_vectors_state(state)
        self.embedding_optimiser.load_state_dict(state["embedding_optimiser"])
