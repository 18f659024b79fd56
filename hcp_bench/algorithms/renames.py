"""Algorithm renames: which names were given new meanings, when, and how a record made before
knows its name of today.

A rename is applied once, to what was made before it. A run directory (its `run.json`) is
renamed by the hardware vector it records (the old name's input), so reading it is the same
however often that is done; a checkpoint names its algorithm as it was called when it was
written, so loading accepts an algorithm's former names (`former_names`) where the caller has
read the run's name of today. Board rows are migrated by `hcp_bench.leaderboard.migrations`.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Any


@dataclass(frozen=True)
class Rename:
    """Names given new meanings on `date` (ISO), each old name -> (its runs' hardware, new name)."""

    name: str
    """The rename's id in a board folder's `migrations.json`."""
    date: str
    names: dict[str, tuple[str | None, str]]
    why: str
    archive: dict[str, str] = field(default_factory=dict)
    """Rows that leave the boards: old config sha256 prefix -> the reason."""


RENAMES = (
    Rename(
        name="2026-12-24 hcp-e is the authors' vector",
        date="2026-12-24",
        names={"hcp-e": ("kinematic", "hcp-e-static"), "hcp-e-world": ("kinematic_world", "hcp-e")},
        why=(
            "hcp-e is the authors' per-step vector (it produced the paper's numbers); the q = 0 "
            "form, the old hcp-e, is the control hcp-e-static"
        ),
        archive={
            "02691f30": (
                "trained with the achieved goal (the tool's position) in the networks' input, which "
                "no method of today has (achieved_goal_input=true, before 183f3ca): neither hcp-e nor "
                "hcp-e-static, so it left the boards rather than stand beside either"
            )
        },
    ),
)


def renamed_command(command: str, old: str, new: str) -> str:
    """`command` with its `--algo old` written `--algo new`."""
    return re.sub(rf"--algo {re.escape(old)}(?=\s|$)", f"--algo {new}", command)


def migrated_run_info(info: dict[str, Any]) -> dict[str, Any]:
    """A run directory's `run.json` under today's names (the same dict where nothing applies):
    an old name is renamed where the run's recorded hardware vector is the old name's."""
    for rename in RENAMES:
        name = info.get("algorithm")
        hardware, new = rename.names.get(name, (None, None))
        if new is not None and hardware == info.get("hardware"):
            info = {**info, "algorithm": new, "command": renamed_command(info.get("command", ""), name, new)}
    return info


def former_names(name: str) -> tuple[str, ...]:
    """The names an algorithm called `name` today had before (newest first): a checkpoint
    written under one of them is its own."""
    former = []
    for rename in reversed(RENAMES):
        former += [old for old, (_, new) in rename.names.items() if new == name]
    return tuple(former)
