"""The robot bank: every robot of every study, generated once and frozen.

`hcp-bench bank generate` writes `robot_bank.json.gz` (gzip without a timestamp, so the same
content gives the same bytes) and `robot_bank.json.gz.sha256` beside it. Loading checks the
file's hash and refuses a file that was modified. Splits name groups of this bank (for
example `E/test`) and pin its hash.
"""

from __future__ import annotations

import functools
import gzip
import hashlib
import json
import zlib
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType

from hcp_bench.robots.ranges import Range
from hcp_bench.robots.sampling import sample_robots
from hcp_bench.robots.spec import RobotSpec

BANK_VERSION = 1
BANK_SEED = 20181122  # the paper's arXiv date
DATA_DIR = Path(__file__).resolve().parent.parent / "data"
BANK_PATH = DATA_DIR / "robot_bank.json.gz"

MANIPULATOR_BANK_TYPES = ("A", "B", "C", "D", "E", "F", "G", "H", "I", "J", "fetch_like")
STRESS_DAMPING_TRAIN = Range(0.01, 2.0)
STRESS_DAMPING_TESTS = (
    Range(0.01, 2.0),
    Range(2.0, 10.0),
    Range(10.0, 20.0),
    Range(20.0, 30.0),
    Range(30.0, 40.0),
    Range(40.0, 50.0),
)


@dataclass(frozen=True)
class BankGroup:
    """A named set of robots of one type, drawn with one seed."""

    name: str
    robot_type: str
    count: int
    vary_lengths: bool = True
    damping: Range | None = None

    @property
    def seed(self) -> int:
        return (BANK_SEED * 1_000_003 + zlib.crc32(self.name.encode())) % 2**32

    def sample(self) -> list[RobotSpec]:
        return sample_robots(
            self.robot_type,
            self.count,
            self.seed,
            id_prefix=self.name.replace("/", "-"),
            vary_lengths=self.vary_lengths,
            damping=self.damping,
        )


def damping_group_name(r: Range) -> str:
    return f"I-damping/test/{r.low:g}-{r.high:g}"


def bank_plan() -> tuple[BankGroup, ...]:
    """Every group of the bank, in file order."""
    groups = []
    for kind in MANIPULATOR_BANK_TYPES:
        groups += [
            BankGroup(f"{kind}/train", kind, 140),
            BankGroup(f"{kind}/val", kind, 100),
            BankGroup(f"{kind}/test", kind, 1000),
        ]
    groups += [
        BankGroup("I-dynamics/train", "I", 100, vary_lengths=False),
        BankGroup("I-dynamics/val", "I", 100, vary_lengths=False),
        BankGroup("I-dynamics/test", "I", 1000, vary_lengths=False),
        BankGroup("I-damping/train", "I", 100, damping=STRESS_DAMPING_TRAIN),
        BankGroup("I-damping/val", "I", 100, damping=STRESS_DAMPING_TRAIN),
    ]
    groups += [BankGroup(damping_group_name(r), "I", 100, damping=r) for r in STRESS_DAMPING_TESTS]
    groups += [
        BankGroup("hopper/train", "hopper", 1000),
        BankGroup("hopper/val", "hopper", 100),
        BankGroup("hopper/test", "hopper", 1000),
    ]
    return tuple(groups)


@dataclass(frozen=True)
class RobotBank:
    """The loaded bank: groups of specs and the hash of the file they came from."""

    sha256: str
    groups: Mapping[str, tuple[RobotSpec, ...]]
    path: Path

    def group(self, name: str) -> tuple[RobotSpec, ...]:
        try:
            return self.groups[name]
        except KeyError:
            raise ValueError(f"unknown bank group {name!r}; groups: {', '.join(self.groups)}") from None

    @functools.cached_property
    def _by_id(self) -> dict[str, RobotSpec]:
        return {spec.robot_id: spec for specs in self.groups.values() for spec in specs}

    def robot(self, robot_id: str) -> RobotSpec:
        try:
            return self._by_id[robot_id]
        except KeyError:
            raise ValueError(f"no robot {robot_id!r} in the bank") from None


def bank_content() -> dict:
    """The bank as JSON-ready data, sampled from `bank_plan()`."""
    return {
        "version": BANK_VERSION,
        "seed": BANK_SEED,
        "groups": {group.name: [spec.to_dict() for spec in group.sample()] for group in bank_plan()},
    }


def write_bank(path: Path = BANK_PATH) -> str:
    """Generates the bank into `path` (and `path.sha256`); returns its sha256."""
    text = json.dumps(bank_content(), sort_keys=True, separators=(",", ":"))
    data = gzip.compress(text.encode(), compresslevel=9, mtime=0)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(data)
    digest = hashlib.sha256(data).hexdigest()
    _sha_path(path).write_text(f"{digest}  {path.name}\n")
    return digest


def recorded_sha256(path: Path = BANK_PATH) -> str:
    """The hash committed beside the bank file."""
    sha_path = _sha_path(path)
    if not sha_path.is_file():
        raise FileNotFoundError(f"no hash file {sha_path} beside the robot bank")
    return sha_path.read_text().split()[0]


def load_bank(path: Path = BANK_PATH, expected_sha256: str | None = None) -> RobotBank:
    """Loads and verifies the bank (against `expected_sha256`, default the committed hash).

    The file is hashed at every call; its parsed content is cached by that hash.
    """
    path = Path(path).resolve()
    expected_sha256 = expected_sha256 or recorded_sha256(path)
    if not path.is_file():
        raise FileNotFoundError(f"no robot bank at {path}; run `hcp-bench bank generate`")
    data = path.read_bytes()
    digest = hashlib.sha256(data).hexdigest()
    if digest != expected_sha256:
        raise ValueError(
            f"robot bank {path} has sha256 {digest}, expected {expected_sha256}: the file was "
            "modified; restore it (git checkout) or regenerate it with `hcp-bench bank generate`"
        )
    if digest not in _PARSED:
        content = json.loads(gzip.decompress(data))
        _PARSED[digest] = MappingProxyType(
            {name: tuple(RobotSpec.from_dict(item) for item in items) for name, items in content["groups"].items()}
        )
    return RobotBank(sha256=digest, groups=_PARSED[digest], path=path)


_PARSED: dict[str, Mapping[str, tuple[RobotSpec, ...]]] = {}


def _sha_path(path: Path) -> Path:
    return path.with_name(path.name + ".sha256")
