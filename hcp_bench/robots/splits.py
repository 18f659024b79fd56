"""Held-out robot splits: small versioned manifests that name groups of the robot bank.

A split names its tasks, a training pool, a validation pool (the validation robots of its
training types) and its test pools: `test:X` for the held-out type X and for each training
type's unseen robots. Manifests live in `hcp_bench/data/splits/NAME.json`, pin the bank's
sha256 and are never edited in place: a changed split is a new version.
"""

from __future__ import annotations

import difflib
import functools
import hashlib
import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType

from hcp_bench.robots.bank import (
    BANK_PATH,
    DATA_DIR,
    STRESS_DAMPING_TESTS,
    RobotBank,
    damping_group_name,
    load_bank,
)
from hcp_bench.robots.spec import RobotSpec

SPLITS_DIR = DATA_DIR / "splits"
SPLIT_VERSION = 1


@dataclass(frozen=True)
class Split:
    """A frozen train / validation / test partition of robots."""

    name: str
    version: int
    description: str
    tasks: tuple[str, ...]
    bank_sha256: str
    train: tuple[str, ...]
    """Bank groups of the training pool."""
    val: tuple[str, ...]
    test: Mapping[str, tuple[str, ...]]
    """Test pool name (`test:E`) -> bank groups."""
    held_out: tuple[str, ...]
    """Robot types never seen in training or validation."""

    @property
    def pools(self) -> tuple[str, ...]:
        return ("train", "val", *self.test)

    def groups(self, pool: str) -> tuple[str, ...]:
        if pool == "train":
            return self.train
        if pool == "val":
            return self.val
        if pool in self.test:
            return self.test[pool]
        raise self._no_pool(pool)

    def pool_named(self, name: str, among: Sequence[str] | None = None, kind: str = "pool") -> str:
        """`name` as the split spells it: a pool name takes its type in either case (`test:e`
        is `test:E`), as type names do. `among` narrows the pools it may be (the test pools);
        a ValueError with the closest names for one it is not (`kind` names what it looked for)."""
        pools = tuple(self.pools if among is None else among)
        if name in pools:
            return name
        matches = [pool for pool in pools if pool.casefold() == name.casefold()]
        if len(matches) == 1:
            return matches[0]
        if matches:  # a split whose pool names differ in case only (none of ours)
            either = " or ".join(matches)
            raise ValueError(f"split {self.name!r}: {name!r} could be {either}; write it as the split does")
        raise self._no_pool(name, pools, kind)

    def _no_pool(self, name: str, pools: Sequence[str] | None = None, kind: str = "pool") -> ValueError:
        pools = tuple(self.pools if pools is None else pools)
        folded = {pool.casefold(): pool for pool in pools}
        close = [folded[match] for match in difflib.get_close_matches(name.casefold(), folded, n=3)]
        hint = f"; did you mean {', '.join(close)}?" if close else ""
        return ValueError(f"split {self.name!r} has no {kind} {name!r} ({kind}s: {', '.join(pools)}){hint}")

    def robots(self, pool: str, bank: RobotBank | None = None) -> tuple[RobotSpec, ...]:
        """The specs of one pool, from the bank this split pins."""
        bank = bank or load_bank(BANK_PATH, self.bank_sha256)
        if bank.sha256 != self.bank_sha256:
            raise ValueError(f"split {self.name!r} pins bank {self.bank_sha256}, got bank {bank.sha256}")
        return tuple(spec for group in self.groups(pool) for spec in bank.group(group))

    def to_dict(self) -> dict:
        return {
            "name": self.name,
            "version": self.version,
            "description": self.description,
            "tasks": list(self.tasks),
            "bank_sha256": self.bank_sha256,
            "held_out": list(self.held_out),
            "train": list(self.train),
            "val": list(self.val),
            "test": {pool: list(groups) for pool, groups in self.test.items()},
        }

    @classmethod
    def from_dict(cls, data: Mapping) -> Split:
        return cls(
            name=data["name"],
            version=int(data["version"]),
            description=data["description"],
            tasks=tuple(data["tasks"]),
            bank_sha256=data["bank_sha256"],
            train=tuple(data["train"]),
            val=tuple(data["val"]),
            test=MappingProxyType({pool: tuple(groups) for pool, groups in data["test"].items()}),
            held_out=tuple(data["held_out"]),
        )


@dataclass(frozen=True)
class SplitPlan:
    name: str
    description: str
    tasks: tuple[str, ...]
    training_types: tuple[str, ...]
    held_out: tuple[str, ...]
    group_prefix: str = ""
    """Groups are `{type}{prefix}/train` etc.; e.g. `-dynamics` for the dynamics-only bank."""

    def build(self, bank_sha256: str) -> Split:
        def group(kind: str, part: str) -> str:
            return f"{kind}{self.group_prefix}/{part}"

        test = {f"test:{kind}": (group(kind, "test"),) for kind in self.held_out}
        test.update({f"test:{kind}": (group(kind, "test"),) for kind in self.training_types})
        return Split(
            name=self.name,
            version=SPLIT_VERSION,
            description=self.description,
            tasks=self.tasks,
            bank_sha256=bank_sha256,
            train=tuple(group(kind, "train") for kind in self.training_types),
            val=tuple(group(kind, "val") for kind in self.training_types),
            test=MappingProxyType(test),
            held_out=self.held_out,
        )


def _paper_setting(task: str, held_out: str, experiments: str) -> SplitPlan:
    training = tuple(kind for kind in "ABCDEFGHI" if kind != held_out)
    label = {
        "reacher": "reacher",
        "peg-fixed": "peg insertion, fixed hole",
        "peg-random": "peg insertion, random hole",
    }
    return SplitPlan(
        name=f"{task}-{held_out}",
        description=(
            f"{label[task]}: train on {', '.join(training)}, hold out type {held_out} (experiments {experiments})"
        ),
        tasks=(task,),
        training_types=training,
        held_out=(held_out,),
    )


def split_plans() -> tuple[SplitPlan, ...]:
    """Every split: the eight settings of reference section 5 and the other studies."""
    return (
        _paper_setting("reacher", "H", "I, II"),
        _paper_setting("reacher", "E", "III, IV"),
        _paper_setting("peg-fixed", "H", "V, VI"),
        _paper_setting("peg-fixed", "E", "VII, VIII"),
        _paper_setting("peg-fixed", "I", "IX, X"),
        _paper_setting("peg-random", "H", "XI, XII"),
        _paper_setting("peg-random", "E", "XIII, XIV"),
        _paper_setting("peg-random", "I", "XV, XVI"),
        SplitPlan(
            name="dynamics-only",
            description="type I with nominal lengths and random dynamics (SEED C.1)",
            tasks=("reacher", "peg-fixed"),
            training_types=("I",),
            held_out=(),
            group_prefix="-dynamics",
        ),
        SplitPlan(
            name="novel",
            description="train on A-G and I (experiment V's types), test on the never-trained J and fetch_like",
            tasks=("reacher", "peg-fixed"),
            training_types=tuple("ABCDEFGI"),
            held_out=("J", "fetch_like"),
        ),
        SplitPlan(
            name="hopper",
            description="1000 training hoppers, held-out hoppers with new lengths and dynamics (SEED B.2)",
            tasks=("hopper",),
            training_types=("hopper",),
            held_out=(),
        ),
    )


def _damping_stress(bank_sha256: str) -> Split:
    test = {f"test:damping-{r.low:g}-{r.high:g}": (damping_group_name(r),) for r in STRESS_DAMPING_TESTS}
    return Split(
        name="damping-stress",
        version=SPLIT_VERSION,
        description="type I trained with damping in [0.01, 2), tested in six damping ranges up to 50 (SEED C.2)",
        tasks=("peg-fixed",),
        bank_sha256=bank_sha256,
        train=("I-damping/train",),
        val=("I-damping/val",),
        test=MappingProxyType(test),
        held_out=(),
    )


def build_splits(bank_sha256: str) -> tuple[Split, ...]:
    return tuple(plan.build(bank_sha256) for plan in split_plans()) + (_damping_stress(bank_sha256),)


def write_splits(bank_sha256: str, directory: Path = SPLITS_DIR) -> list[Path]:
    directory.mkdir(parents=True, exist_ok=True)
    paths = []
    for split in build_splits(bank_sha256):
        path = directory / f"{split.name}.json"
        path.write_text(json.dumps(split.to_dict(), indent=2) + "\n")
        paths.append(path)
    return paths


def list_splits(directory: Path = SPLITS_DIR) -> list[str]:
    return sorted(path.stem for path in directory.glob("*.json"))


def split_named(name: str, directory: Path = SPLITS_DIR) -> str:
    """`name` as its manifest spells it: a split name takes its type in either case
    (`reacher-e` is `reacher-E`), as type and pool names do. A name no split has comes back
    as it was, for `load_split` to refuse with the closest names."""
    by_folded = {known.casefold(): known for known in list_splits(directory)}
    return by_folded.get(name.casefold(), name)


def split_sha256(name: str, directory: Path = SPLITS_DIR) -> str:
    """Hash of a split's manifest file, for provenance."""
    return hashlib.sha256(_manifest_path(name, directory).read_bytes()).hexdigest()


@functools.lru_cache(maxsize=64)
def load_split(name: str, directory: Path = SPLITS_DIR) -> Split:
    """The split called `name`; an unknown name suggests the closest ones."""
    return Split.from_dict(json.loads(_manifest_path(name, directory).read_text()))


def _manifest_path(name: str, directory: Path) -> Path:
    path = directory / f"{name}.json"
    if not path.is_file():
        known = list_splits(directory)
        close = difflib.get_close_matches(name, known, n=3)
        hint = f"; did you mean {', '.join(close)}?" if close else f"; known splits: {', '.join(known)}"
        raise ValueError(f"unknown split {name!r}{hint}")
    return path
