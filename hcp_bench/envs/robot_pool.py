"""Which robots an env draws from: a split's pool, or one robot."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from hcp_bench.robots.bank import BANK_PATH, RobotBank, load_bank
from hcp_bench.robots.spec import RobotSpec
from hcp_bench.robots.splits import load_split


@dataclass(frozen=True)
class RobotPool:
    """The robots of one pool, in a fixed order (a robot's index is its HCP-I table row)."""

    name: str
    robots: tuple[RobotSpec, ...]
    split: str | None = None
    bank: RobotBank | None = field(default=None, compare=False, repr=False)
    """The bank `find` looks robots up in (default: the bank `split` pins, else the committed one)."""

    def __post_init__(self) -> None:
        object.__setattr__(self, "_index", {spec.robot_id: i for i, spec in enumerate(self.robots)})

    def __len__(self) -> int:
        return len(self.robots)

    def index(self, robot_id: str) -> int:
        """Position of `robot_id` in the pool, or -1 if it is not in it."""
        return self._index.get(robot_id, -1)

    def draw(self, rng: np.random.Generator) -> RobotSpec:
        return self.robots[int(rng.integers(len(self.robots)))]

    def find(self, robot_id: str) -> RobotSpec:
        """The pool's robot `robot_id`, else the robot of that id in the pool's bank."""
        index = self.index(robot_id)
        if index >= 0:
            return self.robots[index]
        bank = self.bank or (pinned_bank(self.split) if self.split is not None else load_bank())
        return bank.robot(robot_id)


def pinned_bank(split: str) -> RobotBank:
    """The robot bank that `split` pins by hash (an error if the bank file is another)."""
    return load_bank(BANK_PATH, load_split(split).bank_sha256)


def check_family(spec: RobotSpec, family: str, task: str) -> RobotSpec:
    """`spec`, if it is a robot of `family`; else a ValueError naming the robot and what `task` needs."""
    if spec.family != family:
        raise ValueError(f"robot {spec.robot_id!r} is a {spec.family}; the {task} env needs a {family}")
    return spec


def make_pool(task: str, split: str | None, pool: str, robot: str | RobotSpec | None, family: str) -> RobotPool:
    """The pool an env draws from; `robot` (an id or a spec) pins a single robot."""
    bank = pinned_bank(split) if split is not None else None
    if robot is not None:
        spec = robot if isinstance(robot, RobotSpec) else (bank or load_bank()).robot(str(robot))
        check_family(spec, family, task)
        return RobotPool(name=f"robot:{spec.robot_id}", robots=(spec,), split=split, bank=bank)
    if split is None:
        raise ValueError("give a split (e.g. split='reacher-E') or a robot")
    manifest = load_split(split)
    if task not in manifest.tasks:
        raise ValueError(f"split {split!r} is for {', '.join(manifest.tasks)}, not {task}")
    return RobotPool(name=pool, robots=manifest.robots(pool, bank), split=split, bank=bank)
