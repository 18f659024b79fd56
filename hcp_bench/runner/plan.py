"""What a run is before anything is written: its request (`RunRequest`), the protocol it is
validated and tested by (`Protocol`, `PROTOCOLS`), its budget (`PRESET_BUDGETS`), and the plan
that resolves them once (`plan_run` -> `RunPlan`: the algorithm's class and config, the loaded
split, its task and test pools, the budget), which the trainer, the final test and the
sweep take as they are.

It imports no trainer: the leaderboard reads `PROTOCOLS` from here (`reproducing_command`),
and the run directory's reader (`hcp_bench.runner.rundir`) reads `Protocol` and `RunRequest`.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from hcp_bench.algorithms import Algorithm, Budget, get_algorithm
from hcp_bench.algorithms.config import with_overrides
from hcp_bench.algorithms.protocol import EnvFactory
from hcp_bench.envs.tasks import UNCHECKED, get_task
from hcp_bench.robots.splits import Split, load_split
from hcp_bench.runner.evaluation import split_test_pools, trial_robots

PRESETS = ("smoke", "cpu", "paper")
PRESET_BUDGETS: dict[str, dict[str, Budget]] = {
    "smoke": {"manipulator": Budget(episodes=10), "hopper": Budget(episodes=10)},
    "cpu": {"manipulator": Budget(episodes=4_000), "hopper": Budget(steps=1_000_000)},
    "paper": {},
}
"""What `run` trains for when neither --episodes nor --steps is given, by preset and robot
family. `smoke`: a minute. `cpu`: hours on one core of the 2-core machine, about 3 on the
reacher, one on the hopper, more on the peg, whose final test alone is 3-4 h for a policy
that never succeeds (README; docs/algorithms.md: on reacher-E, today's `hcp-e`, the authors'
per-step vector, reached 84 % validation success by 10,000 episodes, and the q = 0 vector,
`hcp-e-static`, 2-16 % to 6,000 episodes; PPO
reached a return of 1,500 on the nominal hopper within 150 k steps, and 1 M steps is issue
11's budget). `paper`: none; the
paper gives no training length and the authors' code trains until it is stopped (its
`--num_iters` defaults to 500,000 episodes, or PPO rollouts), so a
`paper` run names its budget."""

REFERENCE_BUDGET = Budget(episodes=10)
"""The budget an algorithm that does not learn (`oracle`, `zero-action`, `random`) records: it
trains nothing (its leaderboard rows say `trained_episodes` 0). It is the default every run had
before presets had budgets, so that reference rows keep one leaderboard key across commits."""


class CannotRun(ValueError):
    """The algorithm cannot be built on the task's env (raised before anything is written)."""


TEST_POLICIES = ("last", "best-val")
"""`Protocol.test_policy`'s choices."""

DEFAULT_TEST_POLICY = TEST_POLICIES[0]
"""The policy a run tests unless told otherwise, and the one a run recorded before
`test_policy` existed tested: the last."""

PROGRESS_FIELDS = ("episodes", "steps", "wall_seconds", "val_score", "val_metric", "val_distance")
"""The columns of every `progress.csv` (`Protocol.progress_fields` adds the zero-shot pools').
`val_distance`: the validation's mean final distance to the goal (m), or distance travelled
on the hopper; blank in rows that versions before it wrote."""


@dataclass(frozen=True, kw_only=True)
class Protocol:
    """How often and on how many robots a run is validated, and how it is tested at the end."""

    every_episodes: int
    every_steps: int
    val_robots: int
    test_trials: int
    test_robots: int
    zero_shot_pools: tuple[str, ...] = ()
    """Test pools scored beside `val` at every row (on `val_robots` robots each): the paper's
    zero-shot curves. Held out still: a curve to report, not a signal to tune or stop on."""
    test_policy: str = DEFAULT_TEST_POLICY
    """Which policy the final test tests (`TEST_POLICIES`): `last`, the one at the end of the
    budget, or `best-val`, the checkpoint of the best validation row (`best_row`), as the
    authors test their `model_best.pth`. Chosen on `val` (the training types' unseen robots),
    never on a test pool."""

    def __post_init__(self) -> None:
        object.__setattr__(self, "zero_shot_pools", tuple(self.zero_shot_pools))  # a list from run.json
        if self.test_policy not in TEST_POLICIES:
            raise ValueError(f"test policy {self.test_policy!r}: expected one of {list(TEST_POLICIES)}")

    def with_changes(self, **changes: Any) -> Protocol:
        """This protocol with the fields given (not None) replaced."""
        return dataclasses.replace(self, **{k: v for k, v in changes.items() if v is not None})

    def progress_fields(self) -> tuple[str, ...]:
        """The columns of `progress.csv` under this protocol."""
        return PROGRESS_FIELDS + tuple(zero_shot_column(pool) for pool in self.zero_shot_pools)


def zero_shot_column(pool: str) -> str:
    """The `progress.csv` column of a zero-shot pool's score (`test:E` -> `test:E_score`)."""
    return f"{pool}_score"


PROTOCOLS = {
    "smoke": Protocol(every_episodes=5, every_steps=2_048, val_robots=2, test_trials=1, test_robots=2),
    "cpu": Protocol(every_episodes=500, every_steps=98_304, val_robots=50, test_trials=10, test_robots=100),
    "paper": Protocol(every_episodes=500, every_steps=98_304, val_robots=50, test_trials=10, test_robots=100),
}
"""Per preset; `cpu` and `paper` test with the paper's 10 trials of 100 robots. Validating 50
robots every 500 episodes costs a manipulator run at most 10 % more env steps; on the hopper
(validation episodes of up to 1000 steps every 98,304 steps) up to half as many again."""
VALIDATION_HOPPER_STEPS = 1000
"""A validation episode on the hopper is as long as a training one; the final test's are 2048."""
VALIDATION_SEED = 1_000_000
"""First reset seed of a validation (the final test starts at 0)."""

HELD_OUT = "held-out"
"""Names the split's first test pool, its held-out type's (`test:E` in reacher-E), in
`--zero-shot`: one word for every split of a sweep."""


def _loaded(split: Split | str) -> Split:
    return load_split(split) if isinstance(split, str) else split


def test_pools_named(split: Split | str, names: Sequence[str]) -> tuple[str, ...]:
    """`names` with `held-out` replaced by the split's held-out test pool, and each as the split
    spells it (`test:e` is `test:E`); a ValueError for a name that is not one of the split's
    test pools (`--zero-shot`, `finetune --pool`). `split`: the split, or its name."""
    split = _loaded(split)
    tests = list(split_test_pools(split))
    return tuple(
        dict.fromkeys(
            tests[0] if name == HELD_OUT else split.pool_named(name, among=tests, kind="test pool") for name in names
        )
    )


@dataclass(frozen=True, kw_only=True)
class RunRequest:
    """One `hcp-bench run`: which algorithm, on which split, for how long, where."""

    algorithm: str
    split: str
    preset: str = "smoke"
    budget: Budget | None = None
    """None: `default_budget` (the preset's budget for the task, `PRESET_BUDGETS`)."""
    seed: int = 0
    out: Path = Path("runs")
    task: str | None = None
    """The split's task; needed only for splits with several (`dynamics-only`, `novel`)."""
    device: str = "auto"
    protocol: Protocol | None = None
    """None: the preset's (`PROTOCOLS`)."""
    overrides: tuple[str, ...] = ()
    """`FIELD=VALUE` changes to the preset's config (`--set`), applied in order."""
    test_workers: int = 1
    """Processes testing the final test's pools side by side (`pool_workers`): how the run is
    tested, not what it is (the results are the same), so not part of its identity (only the
    command lines in `run.json` show it)."""

    @property
    def directory(self) -> Path:
        """`OUT/ALGO-SPLIT-seedN`, or `OUT/ALGO-SPLIT-TASK-seedN` on a split with several tasks
        (`dynamics-only`, `novel`), whose tasks would otherwise share one directory."""
        name = f"{self.algorithm}-{self.split}"
        if self.task is not None and len(load_split(self.split).tasks) > 1:
            name += f"-{self.task}"
        return Path(self.out) / f"{name}-seed{self.seed}"

    @property
    def sizes(self) -> Protocol:
        return self.protocol or PROTOCOLS[self.preset]


def split_task(split: Split | str, task: str | None) -> str:
    """The task to train on: the split's only task, or `task`, which must be one of its tasks.
    `split`: the split, or its name."""
    split = _loaded(split)
    tasks = split.tasks
    if task is None:
        if len(tasks) > 1:
            raise ValueError(f"split {split.name!r} has tasks {list(tasks)}: choose one with --task")
        return tasks[0]
    if task not in tasks:
        raise ValueError(f"split {split.name!r} has tasks {list(tasks)}, not {task!r}")
    return task


def training_env_factory(algorithm: type[Algorithm], split: str, task: str, pool: str = "train") -> EnvFactory:
    """Makes worker `index`'s env: the task on `pool` of `split`, with the hardware the algorithm needs."""

    def make(index: int):
        env = get_task(task).make(split=split, pool=pool, **UNCHECKED)
        if algorithm.hardware is not None:
            from hcp_bench.wrappers import HardwareObservation

            env = HardwareObservation(env, algorithm.hardware)
        return env

    return make


def resolve_device(device: str) -> str:
    """`auto`: CUDA where torch sees a GPU, else the CPU. Nothing requires a GPU: a ValueError
    for a device that is not `auto`, `cpu`, `cuda` or `cuda:N`, or a CUDA device torch does not see."""
    import torch

    kind, colon, index = device.partition(":")
    if kind not in ("auto", "cpu", "cuda") or (colon and (kind != "cuda" or not index.isdigit())):
        raise ValueError(f"--device {device!r}: expected auto, cpu, cuda or cuda:N")
    if kind == "auto":
        return "cuda" if torch.cuda.is_available() else "cpu"
    if kind == "cuda" and not torch.cuda.is_available():
        raise ValueError(f"--device {device}: torch sees no CUDA device here; use --device auto or cpu")
    if kind == "cuda" and colon and int(index) >= torch.cuda.device_count():
        raise ValueError(f"--device {device}: torch sees {torch.cuda.device_count()} CUDA devices")
    return device


@dataclass(frozen=True)
class RunPlan:
    """A request with its names resolved once: the algorithm's class, its preset's config, the
    task, the loaded split and its test pools; the request holds the resolved budget and
    protocol. Whoever runs the plan takes these as they are, and loads nothing by name again."""

    request: RunRequest
    algorithm_class: type[Algorithm]
    config: Any
    task: str
    """The task's name (one of the split's tasks)."""
    split: Split | None = None
    """The request's split, as `plan_run` loaded it; None only in a plan made by hand, which
    loads it from the request (it is never None once made)."""
    test_pools: tuple[str, ...] = ()
    """The split's test pools, the final test's order (the held-out type first); empty only in
    a plan made by hand, which takes them from the split."""

    def __post_init__(self) -> None:
        if self.split is None:
            object.__setattr__(self, "split", load_split(self.request.split))
        if not self.test_pools:
            object.__setattr__(self, "test_pools", split_test_pools(self.split))

    @property
    def budget(self) -> Budget:
        """What the run trains for (the request's, or its preset's where it gave none)."""
        return self.request.budget

    @property
    def sizes(self) -> Protocol:
        """The protocol the run is validated and tested by."""
        return self.request.sizes


def plan_run(request: RunRequest) -> RunPlan:
    """Resolves `request`'s algorithm, preset, split, task, protocol and budget; a ValueError
    names whichever is wrong."""
    algorithm_class = get_algorithm(request.algorithm)
    config = with_overrides(algorithm_class.preset(request.preset), request.overrides)
    split = load_split(request.split)
    resolved = test_pools_named(split, request.sizes.zero_shot_pools)
    if resolved != request.sizes.zero_shot_pools:  # `held-out` named
        request = dataclasses.replace(request, protocol=request.sizes.with_changes(zero_shot_pools=resolved))
    if not algorithm_class.learns and request.sizes.test_policy != DEFAULT_TEST_POLICY:  # one policy: one row
        request = dataclasses.replace(request, protocol=request.sizes.with_changes(test_policy=DEFAULT_TEST_POLICY))
    task = split_task(split, request.task)
    check_family(algorithm_class, task)
    check_trial_sizes(split, request.sizes)
    resolve_device(request.device)  # a device this machine lacks, before anything is written
    if request.seed < 0:
        raise ValueError(f"--seed {request.seed}: expected a seed of 0 or more")
    if request.test_workers < 1:
        raise ValueError(f"--test-workers {request.test_workers}: expected 1 or more processes")
    if request.budget is None:
        request = dataclasses.replace(request, budget=default_budget(algorithm_class, request.preset, task))
    unit, count = (
        ("steps", request.budget.steps) if request.budget.steps is not None else ("episodes", request.budget.episodes)
    )
    if algorithm_class.learns and count == 0:  # it would be tested, and ranked, untrained
        raise ValueError(f"--{unit} 0: {request.algorithm} learns; give it a budget of 1 or more")
    return RunPlan(request, algorithm_class, config, task, split, split_test_pools(split))


def default_budget(algorithm_class: type[Algorithm], preset: str, task: str) -> Budget:
    """What a run trains for without --episodes or --steps: the preset's budget on the task, or
    REFERENCE_BUDGET for an algorithm that does not learn."""
    return preset_budget(preset, task) if algorithm_class.learns else REFERENCE_BUDGET


def check_trial_sizes(split: Split | str, sizes: Protocol) -> None:
    """A ValueError where a validation or test trial would hold more robots than its pool (a
    robot twice in one score), before anything is trained. `split`: the split, or its name."""
    split = _loaded(split)
    for pool in ("val", *sizes.zero_shot_pools):
        trial_robots(split, pool, 1, sizes.val_robots)
    for pool in split_test_pools(split):
        trial_robots(split, pool, 1, sizes.test_robots)


def check_family(algorithm_class: type[Algorithm], task: str) -> None:
    """A ValueError if the algorithm cannot act on the task's robots (`Algorithm.families`)."""
    family = get_task(task).family
    if family not in algorithm_class.families:
        raise ValueError(
            f"{algorithm_class.name} acts on {' and '.join(algorithm_class.families)} tasks; {task} is a {family} task"
        )


def preset_budget(preset: str, task: str) -> Budget:
    """The preset's training budget on `task` (`PRESET_BUDGETS`); a ValueError for `paper`."""
    if preset not in PRESET_BUDGETS:
        raise ValueError(f"preset: expected one of {list(PRESETS)}, got {preset!r}")
    budget = PRESET_BUDGETS[preset].get(get_task(task).family)
    if budget is None:
        raise ValueError(
            f"preset {preset!r} has no training budget (the paper gives none, and the authors' code trains "
            "until stopped): give --episodes or --steps"
        )
    return budget
