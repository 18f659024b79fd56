"""Forked helper processes that end when the process that forked them does.

A forked child inherits every open file of its parent: the parent's end of its own pipe, and
the ends of the pipes to the children forked before it. While any copy of a pipe's end is
open, the other end never reads end-of-file. So a child that kept them waited on its pipe
forever once its parent was killed (SIGKILL, the OOM killer): PPO's actor processes and
DDPG+HER's overlap explorer stayed behind, each holding its envs. `fork_server` closes those
copies in the child, so its next receive ends it.
"""

from __future__ import annotations

import multiprocessing
import weakref
from collections.abc import Callable
from typing import Any

_PARENT_ENDS: weakref.WeakSet = weakref.WeakSet()
"""This process's ends of the pipes to its forked servers (a child closes its copies)."""


def _run(serve: Callable[..., None], child, args: tuple[Any, ...]) -> None:
    for end in list(_PARENT_ENDS):
        end.close()
    try:
        serve(child, *args)
    except (EOFError, BrokenPipeError, ConnectionResetError):
        pass  # the process that forked this one has gone: nothing is left to serve


def fork_server(serve: Callable[..., None], *args: Any) -> tuple[Any, multiprocessing.Process]:
    """Forks a daemon process running `serve(connection, *args)`; returns this end and it.

    `serve` reads requests from its connection. When the process that forked it ends, however
    it ends, the connection reads end-of-file and the child ends quietly.
    """
    context = multiprocessing.get_context("fork")
    parent, child = context.Pipe()
    _PARENT_ENDS.add(parent)
    process = context.Process(target=_run, args=(serve, child, args), daemon=True)
    process.start()
    child.close()
    return parent, process
