"""What the command-line modules share: the one-line user error, and progress on stderr."""

from __future__ import annotations

import sys
from collections.abc import Iterator
from contextlib import contextmanager


class UserError(Exception):
    """A mistake in the command's input: reported in one line, exit status 2.

    Only errors about what the user gave are turned into one: any other exception is a bug
    and keeps its traceback.
    """


@contextmanager
def reading_user_input(errors: tuple[type[Exception], ...] = (ValueError, FileNotFoundError)) -> Iterator[None]:
    """Turns the ValueError or FileNotFoundError (or `errors`) of a library call that checks the
    user's input (a spec file, a split or robot name, a count) into a UserError with the same
    message. Only calls that check input go inside; the work they check goes after."""
    try:
        yield
    except errors as error:
        raise UserError(str(error)) from error


def pool_list(text: str | None) -> tuple[str, ...]:
    """`--zero-shot test:E,test:A` as a tuple (empty when not given)."""
    return tuple(name.strip() for name in (text or "").split(",") if name.strip())


@contextmanager
def episode_progress(pool: str, total: int, quiet: bool) -> Iterator:
    """`evaluate_pool`'s progress on stderr: a bar (tqdm) on a terminal, else a line every 100
    episodes (`episode_line`, as eval's workers print); nothing with --json or --quiet."""
    from tqdm import tqdm

    from hcp_bench.runner.pool_workers import episode_line

    if quiet:
        yield None
        return
    bar = sys.stderr.isatty()
    with tqdm(total=total, desc=pool, unit="episode", disable=not bar, dynamic_ncols=True) as progress_bar:

        def report(done: int, total: int) -> None:
            progress_bar.update(done - progress_bar.n)
            if not bar:
                episode_line(pool, done, total)

        yield report
