"""What an algorithm is to hcp-bench: small enough to implement in one file.

An algorithm is built from a config (a frozen dataclass) and an env factory, trains within a
budget, and gives the evaluator an `Agent`, which only needs `act(observation) -> action`.
It depends on the env contract only (Gymnasium spaces; for the manipulators a Dict
observation with `observation`, `achieved_goal`, `desired_goal` and, when the algorithm asks
for one, `hardware`; `info["robot_id"]` at every reset and step, and at every manipulator
step `info["is_success"]` and `info["action_penalty"]`, which `compute_reward` takes to pay a
relabelled goal as the env would; and two attributes of every
hcp-bench env, read through wrappers with `env.get_wrapper_attr`: `pool`, the robots it
draws from, and `robot_spec`, the robot loaded now), never on PyBullet. Learned embeddings use
the last three: a vector per robot of the training pool, and an agent bound to its env
(`agent(env)`) that acts with the vector of the env's robot.

    class MyAlgorithm(Algorithm):
        name = "my-algo"
        conditions_on = "the HCP-E kinematic vector"
        hardware = "kinematic"            # what HardwareObservation adds to its observations
        Config = MyConfig                 # @dataclass(frozen=True, kw_only=True)
        presets = {"smoke": MyConfig(...), "cpu": MyConfig(...), "paper": MyConfig(...)}  # optional

        def train(self, budget, callback=None): ...
        def act(self, observation): ...
        def state_dict(self): ...         # what save() stores and load() restores: tensors, numpy
                                          # arrays, plain Python values, and lists and dicts of them
        def load_state_dict(self, state): ...
        replay_keys = ("buffer",)         # state_dict keys a published policy leaves out
        optimiser_keys = ("optimiser",)   # and those a stage record keeps, a published policy not

An algorithm may keep `episodes` and `steps` (what it has trained so far, across resumes);
`hcp-bench run` records them where they exist, and otherwise counts the budgets it gave
`train`.

Registered under the entry-point group `hcp_bench.algorithms` (see `registry`).
"""

from __future__ import annotations

import dataclasses
from abc import ABC, abstractmethod
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar, Protocol

import gymnasium
import numpy as np

EnvFactory = Callable[[int], gymnasium.Env]
"""Makes the training env of worker `index` (0, 1, ...): already wrapped as the algorithm asks."""

ADAPT_MODES = ("embedding", "all")


class Agent(Protocol):
    """What the evaluator and the leaderboard need: a deterministic action for an observation."""

    def act(self, observation: Any) -> np.ndarray: ...


@dataclass(frozen=True, kw_only=True)
class Budget:
    """How long `train` may run: episodes or environment steps (exactly one)."""

    episodes: int | None = None
    steps: int | None = None

    def __post_init__(self) -> None:
        if (self.episodes is None) == (self.steps is None):
            raise ValueError("budget: give episodes or steps (exactly one)")
        value = self.episodes if self.episodes is not None else self.steps
        if not isinstance(value, int) or value < 0:
            raise ValueError(f"budget: expected a count >= 0, got {value!r}")


@dataclass(frozen=True, kw_only=True)
class Progress:
    """What `train` reports to its callback after each episode (or rollout)."""

    episodes: int
    steps: int
    metrics: Mapping[str, float] = dataclasses.field(default_factory=dict)


Callback = Callable[[Progress], bool | None]
"""Called with the progress; returning True stops training early."""


class UnsupportedEnv(ValueError):
    """Raised by an algorithm's constructor for an env it cannot act on (DDPG+HER without a
    goal), or a device its config cannot run on (DDPG+HER's forked explorer on CUDA):
    `hcp-bench run` reports it in one line before it writes anything. Any other error from
    the constructor is a bug and keeps its traceback."""


class AlgorithmError(RuntimeError):
    """An algorithm's constructor failed with an error that is not `UnsupportedEnv`: a bug in
    the algorithm, raised from the original error (whose traceback it keeps), so that the input
    checks of the command line around a build do not report it as the user's."""


def construct(cls: type[Algorithm], config: Any, env_factory: EnvFactory, *, seed: int = 0, device: str = "cpu"):
    """`cls(config, env_factory, seed=seed, device=device)`, with a ValueError or
    FileNotFoundError other than `UnsupportedEnv` raised as `AlgorithmError`."""
    try:
        return cls(config, env_factory, seed=seed, device=device)
    except UnsupportedEnv:
        raise
    except (ValueError, FileNotFoundError) as error:
        raise AlgorithmError(f"{cls.name}: building it failed ({type(error).__name__}: {error})") from error


def recorded_config(algorithm_class: type[Algorithm], recorded: Mapping[str, Any], where: str | Path) -> Any:
    """The config that a checkpoint or a `run.json` (`where`) recorded for `algorithm_class`:
    each field added since, at the value its config class's `FIELDS_ADDED` names for records
    without it (else its default), and JSON's lists read back as tuples where the field's
    default is one (layer sizes). A ValueError naming `where` for a field this version does
    not have."""
    config_class = algorithm_class.Config
    added = {name: value for name, value in getattr(config_class, "FIELDS_ADDED", {}).items() if name not in recorded}
    fields = dataclasses.fields(config_class) if dataclasses.is_dataclass(config_class) else ()
    tuples = {field.name for field in fields if isinstance(field.default, tuple)}
    values = {name: tuple(v) if name in tuples and isinstance(v, list) else v for name, v in recorded.items()}
    try:
        return config_class(**added, **values)
    except TypeError as error:  # a field this version of the algorithm does not have, or lacks
        raise ValueError(f"{where}: its config does not fit {algorithm_class.name}'s ({error})") from error


@dataclass(frozen=True, kw_only=True)
class NoConfig:
    """The config of an algorithm that has nothing to configure."""


class Algorithm(ABC):
    """An algorithm hcp-bench can train, save, load, evaluate and, if it learns embeddings, adapt."""

    name: ClassVar[str]
    """The registered name (`hcp-bench run --algo NAME`)."""
    conditions_on: ClassVar[str]
    """One line: what the policy is given about the robot (shown by `hcp-bench algos list`)."""
    hardware: ClassVar[str | None] = None
    """The `HardwareObservation` kind its observations need, or None for none."""
    families: ClassVar[tuple[str, ...]] = ("manipulator", "hopper")
    """The robot families whose tasks it can act on (`hcp_bench.envs.tasks`: the manipulator
    tasks, reacher and peg insertion, and the hopper); a run or evaluation on another is refused
    while its input is checked. An algorithm may also refuse an env when it is built by raising
    `UnsupportedEnv` (DDPG+HER needs a goal env), which `hcp-bench run` reports before it
    writes anything."""
    learns: ClassVar[bool] = True
    """False for the reference rows (oracle, zero-action, random): evaluated without training."""
    repeatable: ClassVar[bool] = False
    """For an algorithm that learns nothing: True if its agent acts the same on the same robots
    and reset seeds whatever it did before (a fresh agent per `agent(env)`), so that a pool's
    test result can be reused by every split that tests the same robots."""
    replay_keys: ClassVar[tuple[str, ...]] = ()
    """The `state_dict` keys that hold experience (a replay buffer): left out of records."""
    optimiser_keys: ClassVar[tuple[str, ...]] = ()
    """The `state_dict` keys that hold optimiser state: kept in a stage record (training goes
    on from it), left out of a published policy (which is for acting and fine-tuning)."""
    Config: ClassVar[type] = NoConfig
    """Its config dataclass. A field added to it in a later version may name, in the class's
    `FIELDS_ADDED` (a dict), the value that keeps a config recorded before the field existed
    as it ran (`recorded_config`); a field it does not name takes its default."""
    presets: ClassVar[Mapping[str, Any]] = {}
    """Named configs: `paper` (the reference's settings), `cpu` (for two cores), `smoke` (seconds).
    Optional: an algorithm without presets runs every preset with its config's defaults
    (`Config()`; `preset_notice` says so), the preset still choosing the run's budget and test."""

    def __init__(self, config: Any, env_factory: EnvFactory, *, seed: int = 0, device: str = "cpu") -> None:
        if not isinstance(config, self.Config):
            raise TypeError(f"{self.name}: config must be a {self.Config.__name__}, got {type(config).__name__}")
        self.config = config
        self.env_factory = env_factory
        self.seed = seed
        self.device = device

    @classmethod
    def preset(cls, name: str) -> Any:
        """The config called `name`, or, for an algorithm without presets, its config's defaults
        (`Config()`) whatever the name; a ValueError listing the presets otherwise."""
        if not cls.presets:
            try:
                return cls.Config()
            except TypeError as error:  # a field without a default
                raise ValueError(
                    f"{cls.name} has no presets, and its config has no defaults to run with ({error}): give it "
                    "presets, or every field a default"
                ) from error
        if name not in cls.presets:
            raise ValueError(f"{cls.name}: no preset {name!r}; presets: {sorted(cls.presets)}")
        return cls.presets[name]

    @classmethod
    def preset_notice(cls, name: str) -> str | None:
        """What a command says when it runs preset `name` of this algorithm and the preset is not
        the algorithm's own (it has none): None where it is."""
        if cls.presets:
            return None
        return f"{cls.name} has no presets: running with its config's defaults ({cls.Config.__name__}())"

    # -- learning ---------------------------------------------------------------------------
    @abstractmethod
    def train(self, budget: Budget, callback: Callback | None = None) -> None:
        """Trains for `budget` more episodes or steps (continuing from where it stopped)."""

    @abstractmethod
    def act(self, observation: Any) -> np.ndarray:
        """The deterministic action for `observation` (what evaluation uses)."""

    def agent(self, env: gymnasium.Env) -> Agent:
        """What acts in `env` during evaluation: the algorithm itself, unless it needs the env
        (the oracle reads the simulator)."""
        return self

    def adapt(self, robots: Sequence[Any], episodes: int, mode: str = "embedding") -> None:
        """Fits the algorithm to new robots (learned embeddings only): a fresh embedding per
        robot, with the networks frozen (`mode="embedding"`) or everything trained (`"all"`)."""
        raise NotImplementedError(f"{self.name} learns no embedding; only embedding algorithms adapt")

    # -- checkpoints ------------------------------------------------------------------------
    def state_dict(self) -> dict[str, Any]:
        """Everything `load` needs to resume (networks, optimisers, replay, counters): tensors,
        numpy arrays and scalars (given back as numpy), None, bool, int, float, str, bytes, and
        lists, tuples and dicts (str or int keys) of them; `save` refuses anything else, naming
        its key (`hcp_bench.algorithms.checkpoint`)."""
        return {}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        if state:
            raise ValueError(f"{self.name}: unexpected state {sorted(state)}")

    def published_state(self, optimisers: bool = False) -> dict[str, Any]:
        """`state_dict` without the replay, and without the optimisers unless `optimisers`:
        what a record publishes (networks and counters, to act and to fine-tune) or, with
        `optimisers`, what a stage record keeps to go on training with an empty replay."""
        left_out = set(self.replay_keys) | (set() if optimisers else set(self.optimiser_keys))
        return {key: value for key, value in self.state_dict().items() if key not in left_out}

    def load_published_state(self, state: dict[str, Any]) -> None:
        """Loads a `published_state` over this algorithm's own: what it leaves out (the replay,
        maybe the optimisers) stays as this algorithm has it (empty, fresh)."""
        self.load_state_dict({**self.state_dict(), **state})

    def save(self, path: str | Path) -> Path:
        """Writes a checkpoint (algorithm name, config, state) with `torch.save`, atomically."""
        from hcp_bench.algorithms.checkpoint import write_checkpoint

        return write_checkpoint(path, self.name, dataclasses.asdict(self.config), self.seed, self.state_dict())

    @classmethod
    def load(cls, path: str | Path, env_factory: EnvFactory, *, device: str = "cpu") -> Algorithm:
        """The algorithm saved at `path`; refuses a checkpoint of another algorithm."""
        from hcp_bench.algorithms.checkpoint import read_checkpoint

        checkpoint = read_checkpoint(path, cls.name)
        config = recorded_config(cls, checkpoint["config"], path)
        algorithm = construct(cls, config, env_factory, seed=checkpoint["seed"], device=device)
        try:
            algorithm.load_state_dict(checkpoint["state"])
        except (KeyError, RuntimeError) as error:  # a state without a part, or of other shapes
            if isinstance(error, RuntimeError) and not str(error).startswith("Error(s) in loading state_dict"):
                raise  # out of memory, a device error: not the file's fault
            lines = [line.strip() for line in str(error).strip().splitlines() if line.strip()]
            why = " ".join(lines[:2])  # torch's heading, and its first mismatch
            raise ValueError(f"{path}: its state does not fit {cls.name} ({type(error).__name__}: {why})") from error
        return algorithm
