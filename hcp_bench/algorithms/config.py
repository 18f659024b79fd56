"""Config fields changed from the command line: `--set FIELD=VALUE`, strictly.

A value is read as its field's current type: `true`/`false` (or `yes`/`no`, `1`/`0`) for a
bool, an int, a float, a comma-separated tuple (`128,256,256`), or text. An unknown field
names the closest ones; a value that does not read as its type says so. `config_fields` and
`setting_text` describe a config the same way, for `hcp-bench algos show NAME`.
"""

from __future__ import annotations

import dataclasses
import difflib
import typing
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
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


@dataclass(frozen=True)
class ConfigField:
    """One field of an algorithm's config, as `hcp-bench algos show` lists it."""

    name: str
    type: str
    """As the config class annotates it (`float`, `tuple[int, ...]`)."""
    default: Any
    """Its default, or `dataclasses.MISSING` for a field the config requires."""
    presets: Mapping[str, Any]
    """Its value in each preset, by preset name."""


def config_fields(config_class: type, presets: Mapping[str, Any]) -> list[ConfigField]:
    """The fields of `config_class` (a dataclass), with their types, defaults and values in each
    of `presets` (configs of that class, by name)."""
    rows = []
    for field in dataclasses.fields(config_class):
        if field.default is not dataclasses.MISSING:
            default = field.default
        elif field.default_factory is not dataclasses.MISSING:
            default = field.default_factory()
        else:
            default = dataclasses.MISSING
        values = {name: getattr(config, field.name) for name, config in presets.items()}
        rows.append(ConfigField(field.name, _annotation(field.type), default, values))
    return rows


def _annotation(kind: Any) -> str:
    """A field's type as its class writes it: `float`, `tuple[int, ...]` (a string already where
    the config's module has `from __future__ import annotations`)."""
    if isinstance(kind, str):
        return kind
    if isinstance(kind, type) and not typing.get_args(kind):
        return kind.__name__
    return str(kind).replace("typing.", "")


def setting_text(value: Any) -> str:
    """`value` as `--set FIELD=VALUE` writes it (what `parse_value` reads back): `true`/`false`,
    a number, a comma-separated tuple, text; `(required)` for a field without a default."""
    if value is dataclasses.MISSING:
        return "(required)"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (tuple, list)):
        return ",".join(setting_text(item) for item in value)
    return str(value)
