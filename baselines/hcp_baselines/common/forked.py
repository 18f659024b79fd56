"""Forked helper processes that end when the process that forked them does.

A forked child inherits every open file of its parent: the parent's end of its own pipe, and
the ends of the pipes to the children forked before it. While any copy of a pipe's end is
open, the other end never reads end-of-file. So a child that kept them waited on its pipe
forever once its parent was killed (SIGKILL, the OOM killer): PPO's actor processes and
DDPG+HER's overlap explorer stayed behind, each holding its envs. Every process forked from
here closes those copies (`os.register_at_fork`), so a server's next receive ends it.
"""

from __future__ import annotations

import multiprocessing
import os
import time
import weakref
from collections.abc import Callable
from typing import Any

_PARENT_ENDS: weakref.WeakSet = weakref.WeakSet()
"""This process's ends of the pipes to its forked servers (a child closes its copies)."""


def _close_parent_ends_in_child() -> None:
    for end in list(_PARENT_ENDS):
        end.close()


os.register_at_fork(after_in_child=_close_parent_ends_in_child)


def _orphaned(parent: int, wait: float = 1.0) -> bool:
    """Whether the process `parent` has gone: this one is another's child now (the kernel
    closes a dying process's files a moment before it hands its children on)."""
    deadline = time.monotonic() + wait
    while os.getppid() == parent:
        if time.monotonic() > deadline:
            return False
        time.sleep(0.01)
    return True


def _run(serve: Callable[..., None], child, parent: int, args: tuple[Any, ...]) -> None:
    try:
        serve(child, *args)
    except (EOFError, OSError):  # a broken pipe, or a message cut off (the descriptors of its tensors too)
        if not _orphaned(parent):
            raise  # not the parent's end: a failure of this process, with its traceback


def fork_server(serve: Callable[..., None], *args: Any) -> tuple[Any, multiprocessing.Process]:
    """Forks a daemon process running `serve(connection, *args)`; returns this end and it.

    `serve` reads requests from its connection. When the process that forked it ends, however
    it ends, the connection reads end-of-file and the child ends quietly.
    """
    context = multiprocessing.get_context("fork")
    parent, child = context.Pipe()
    _PARENT_ENDS.add(parent)
    process = context.Process(target=_run, args=(serve, child, os.getpid(), args), daemon=True)
    process.start()
    child.close()
    return parent, process
