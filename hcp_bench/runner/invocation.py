"""The command line a run records as the one that made it (`command` in `run.json`, its
resumes and `finetune.json`).

`hcp_bench.cli.main` records the arguments it parses, written as a shell line
(`hcp-bench run --algo hcp-e ...`). Before, runs recorded this process's `sys.argv`, which is
the caller's command line when `main` is called from Python (a test, a notebook, a script),
and the console script's full path from a shell. A sweep's workers record the sweep's line.
"""

from __future__ import annotations

import shlex
import sys
from collections.abc import Iterator, Sequence
from contextlib import contextmanager

_command: str | None = None


def command_line(arguments: Sequence[str]) -> str:
    """`arguments` of the `hcp-bench` command as a line a shell runs again."""
    return shlex.join(["hcp-bench", *arguments])


def recorded_command() -> str:
    """The line being run: the one `recording` holds, else this process's own (a run started
    from Python without the command line)."""
    return _command if _command is not None else shlex.join(sys.argv)


@contextmanager
def recording(command: str) -> Iterator[None]:
    """Within it, runs record `command` as the line that made them."""
    global _command
    before, _command = _command, command
    try:
        yield
    finally:
        _command = before
