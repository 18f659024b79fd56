"""Config fields changed from the command line: `--set FIELD=VALUE`, strictly.

A value is read as its field's current type: `true`/`false` (or `yes`/`no`, `1`/`0`) for a
bool, an int, a float, a comma-separated tuple (`128,256,256`), or text. An unknown field
names the closest ones; a value that does not read as its type says so.
"""

from __future__ import annotations

import dataclasses
import difflib
from collections.abc import Sequence
from typing import Any

_TRUE, _FALSE = ("true", "yes", "1", "on"), ("false", "no", "0", "off")


def with_overrides(config: Any, assignments: Sequence[str]) -> Any:
    """`config` (a dataclass) with each `FIELD=VALUE` of `assignments` applied; a ValueError
    for an unknown field or a value that is not of the field's type."""
    fields = {field.name for field in dataclasses.fields(config)}
    changes: dict[str, Any] = {}
    for assignment in assignments:
        name, equals, text = assignment.partition("=")
        name = name.strip()
        if not equals:
            raise ValueError(f"--set {assignment!r}: expected FIELD=VALUE")
        if name not in fields:
            close = difflib.get_close_matches(name, sorted(fields), n=3)
            hint = f"; did you mean {', '.join(close)}?" if close else f"; its fields: {', '.join(sorted(fields))}"
            raise ValueError(f"--set {assignment}: {type(config).__name__} has no field {name!r}{hint}")
        changes[name] = parse_value(getattr(config, name), text.strip(), f"--set {assignment}")
    try:
        return dataclasses.replace(config, **changes)
    except ValueError as error:  # the config's own range checks (`check_fields`)
        raise ValueError(f"--set {' --set '.join(assignments)}: {error}") from None


def check_fields(
    config: Any, *, positive: Sequence[str] = (), non_negative: Sequence[str] = (), fractions: Sequence[str] = ()
) -> None:
    """A ValueError naming the first field of `config` out of its range: `positive` above 0,
    `non_negative` 0 or more, `fractions` in [0, 1]. A tuple field (layer sizes) needs at
    least one entry, each in range. For a config's `__post_init__`, so that a bad `--set`
    fails before a run directory is written, not minutes into training."""
    ranges = [(positive, "above 0", lambda v: v > 0), (non_negative, "0 or more", lambda v: v >= 0)]
    ranges.append((fractions, "in [0, 1]", lambda v: 0 <= v <= 1))
    for names, wanted, holds in ranges:
        for name in names:
            value = getattr(config, name)
            several = isinstance(value, (tuple, list))  # a list where the config was read from JSON
            values = value if several else (value,)
            if not values or not all(holds(v) for v in values):
                raise ValueError(f"{name} = {value!r}: expected {'one or more values ' if several else ''}{wanted}")


def parse_value(current: Any, text: str, where: str) -> Any:
    """`text` read as the type of `current`."""
    try:
        if isinstance(current, bool):
            if text.lower() not in _TRUE + _FALSE:
                raise ValueError
            return text.lower() in _TRUE
        if isinstance(current, tuple):
            kind = type(current[0]) if current else int
            return tuple(parse_value(kind(), part.strip(), where) for part in text.split(",") if part.strip())
        if isinstance(current, (int, float, str)):
            return type(current)(text)
        if current is None:
            return text
    except ValueError:
        raise ValueError(f"{where}: {text!r} does not read as {type(current).__name__}") from None
    raise ValueError(f"{where}: a {type(current).__name__} field cannot be set from the command line")
