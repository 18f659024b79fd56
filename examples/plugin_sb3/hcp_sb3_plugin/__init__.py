"""Stable-Baselines3's SAC with its `HerReplayBuffer`, registered as the hcp-bench algorithm `sb3-sac-her`.

An example of a third-party plug-in: this package's `setup.cfg` registers the class under the
entry-point group `hcp_bench.algorithms`, and hcp-bench finds it by name. The policy sees the
manipulator tasks' goal observation plus the HCP-E kinematic vector (`hardware = "kinematic"`),
so it is SAC+HER conditioned like HCP-E.

HER samples finished episodes only, so `learning_starts` is at least one 200-step episode, and
`copy_info_dict=True` hands each transition's `info` to `compute_reward`, so relabelled rewards
keep the action penalty. The checkpoint holds SB3's saved model (networks, optimisers,
counters); SB3 does not save its replay buffer with the model, so a resumed run starts with an
empty buffer. It is read without unpickling anything (`load_state_dict`).
"""

from __future__ import annotations

import io
import json
import zipfile
from dataclasses import dataclass

import numpy as np
import torch
from stable_baselines3 import SAC, HerReplayBuffer
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.save_util import load_from_zip_file, recursive_setattr

from hcp_bench.algorithms import Algorithm, Budget, Progress
from hcp_bench.algorithms.config import check_fields

EPISODE_STEPS = 200
"""Steps per training episode of the manipulator tasks, when the env does not say."""

COUNTERS = ("num_timesteps", "_n_updates", "_episode_num")
"""What a resumed SAC takes from its saved model's `data` besides the tensors."""


@dataclass(frozen=True, kw_only=True)
class SacHerConfig:
    learning_rate: float = 3e-4
    """Adam's step size (SB3's default)."""
    buffer_size: int = 1_000_000
    """Replay transitions."""
    batch_size: int = 256
    learning_starts: int = 400
    """Env steps before the first gradient step: more than one episode, which HER needs."""
    gamma: float = 0.95
    """Discount (OpenAI HER's for 50-step goals is 0.98; 0.95 here for 200-step episodes)."""
    n_sampled_goal: int = 4
    """Relabelled goals per real transition ("future" strategy)."""
    torch_threads: int = 1
    """Torch threads in this process (one per process: the default made SB3 16x slower on two cores)."""

    def __post_init__(self) -> None:
        check_fields(
            self,
            positive=("learning_rate", "buffer_size", "batch_size", "n_sampled_goal", "torch_threads"),
            non_negative=("learning_starts",),
            fractions=("gamma",),
        )


class SacHer(Algorithm):
    name = "sb3-sac-her"
    conditions_on = "the HCP-E kinematic vector (Stable-Baselines3 SAC with its HerReplayBuffer)"
    hardware = "kinematic"
    families = ("manipulator",)  # HER relabels goals: the hopper has none
    Config = SacHerConfig
    presets = {
        "smoke": SacHerConfig(buffer_size=20_000, batch_size=64),
        "cpu": SacHerConfig(),
    }

    def __init__(self, config: SacHerConfig, env_factory, *, seed: int = 0, device: str = "cpu") -> None:
        super().__init__(config, env_factory, seed=seed, device=device)
        torch.set_num_threads(config.torch_threads)
        self.env = env_factory(0)
        spec = getattr(self.env, "spec", None)
        self.episode_steps = getattr(spec, "max_episode_steps", None) or EPISODE_STEPS
        self.model = self._new_model()

    def _new_model(self) -> SAC:
        config = self.config
        return SAC(
            "MultiInputPolicy",
            self.env,
            learning_rate=config.learning_rate,
            buffer_size=config.buffer_size,
            batch_size=config.batch_size,
            learning_starts=config.learning_starts,
            gamma=config.gamma,
            replay_buffer_class=HerReplayBuffer,
            replay_buffer_kwargs={
                "n_sampled_goal": config.n_sampled_goal,
                "goal_selection_strategy": "future",
                "copy_info_dict": True,
            },
            seed=self.seed,
            device=self.device,
            verbose=0,
        )

    def train(self, budget: Budget, callback=None) -> None:
        """Trains for the budget, calling `callback` after each episode with its success (as
        the protocol asks: the runner's bar shows the recent success), and once more at the
        end; a callback that returns True stops training."""
        steps = budget.steps if budget.steps is not None else budget.episodes * self.episode_steps
        if steps:
            each = _EachEpisode(self._progress, callback) if callback is not None else None
            self.model.learn(total_timesteps=steps, reset_num_timesteps=False, callback=each)
        if callback is not None:
            callback(self._progress())

    def _progress(self, metrics=None) -> Progress:
        done = self.model.num_timesteps
        return Progress(episodes=done // self.episode_steps, steps=done, metrics=metrics or {})

    def act(self, observation) -> np.ndarray:
        action, _ = self.model.predict(observation, deterministic=True)
        return action

    def state_dict(self) -> dict:
        buffer = io.BytesIO()
        self.model.save(buffer)
        return {"sb3_model_zip": torch.frombuffer(bytearray(buffer.getvalue()), dtype=torch.uint8)}

    def load_state_dict(self, state: dict) -> None:
        """SB3's saved model, without its replay (SB3 saves that apart): the resumed run waits
        `learning_starts` fresh steps before its next gradient step, as a new run does, since
        HER cannot sample an empty buffer.

        Not through `SAC.load`, which unpickles the zip's serialised entries (spaces, schedules,
        classes) with cloudpickle, so that a crafted checkpoint would run code, whatever
        hcp-bench's `weights_only=True` refuses around it. The model is built again from the
        config and env, as `SAC.load` would build it from those entries, and takes from the zip
        only its tensors (read by SB3 with `weights_only=True`) and its counters (plain JSON).
        """
        data = io.BytesIO(state["sb3_model_zip"].numpy().tobytes())
        _, parameters, variables = load_from_zip_file(data, device=self.device, load_data=False)
        model = self._new_model()
        model.set_parameters(parameters, exact_match=True, device=self.device)
        for name, tensor in (variables or {}).items():  # SAC's entropy coefficient, `log_ent_coef`
            recursive_setattr(model, f"{name}.data", tensor.data)
        for name, count in _counters(data).items():
            setattr(model, name, count)
        model.learning_starts = model.num_timesteps + self.config.learning_starts
        self.model = model


def _counters(zip_file: io.BytesIO) -> dict[str, int]:
    """The `COUNTERS` of an SB3 saved model, read as JSON (nothing unpickled)."""
    with zipfile.ZipFile(zip_file) as archive:
        data = json.loads(archive.read("data"))
    counters = {name: data.get(name) for name in COUNTERS}
    if not all(isinstance(count, int) and count >= 0 for count in counters.values()):
        raise ValueError(f"the saved SAC model's counters are not counts: {counters}")
    return counters


class _EachEpisode(BaseCallback):
    """An SB3 callback that reports each finished episode to hcp-bench's callback."""

    def __init__(self, progress, report) -> None:
        super().__init__()
        self.progress, self.report = progress, report

    def _on_step(self) -> bool:
        for done, info in zip(self.locals["dones"], self.locals["infos"]):
            if done and self.report(self.progress({"success": float(info.get("is_success", 0.0))})):
                return False  # SB3 stops learn() when a callback says False
        return True
