"""xacro, compiled: a template run through xacro once with traced numbers, replayed per robot.

xacro costs tens of milliseconds a robot: it parses the templates, copies every macro body
and compiles every `${}` expression anew. Robots of one type and tool differ only in numbers
(lengths, mass scales, armatures) and in their name. `compile_template` runs xacro once with
each such number bound to a `_Traced` value, which records the arithmetic done with it (the
Python operation and its operands, in order); where xacro writes one, the text gets a marker.
`TemplateProgram.render` redoes that arithmetic on another robot's numbers, the same
operations on the same operands, so the same floats bit for bit, and writes them where the
markers are: the text xacro itself would write, at a few hundred microseconds.

Where xacro's control flow looks at a traced number (`xacro:if value="${armature > 0}"`,
`min`, `max`), the branch it took is recorded as a guard: a program renders the robots whose
numbers take every branch the same way, and declines others (`None`), for which another
program is compiled. `TemplateRenderer` keeps the programs and falls back to plain xacro for
a template or argument it cannot trace (a number converted with `int()`, a `math` function).

A traced argument is written as a Python name where `$(arg NAME)` is substituted into an
expression, and xacro substitutes the argument's text there; the two agree for a plain
non-negative number (`repr` of itself: no sign, no leading zero or `+`, so no precedence or
parsing differs), which is what `traceable_number` accepts. Other text is passed as it is and
is part of the program's key, except the arguments named `text_arguments` (the robot's name),
which must be written out unchanged and never looked at (the tests hold every type to xacro's
text, byte for byte).
"""

from __future__ import annotations

import builtins
import io
import math
import operator
import re
import threading
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager, redirect_stderr
from dataclasses import dataclass, field
from pathlib import Path
from types import NotImplementedType

_MARKER = "HCPTRACE{}X"
"""A marker in the text xacro writes: slot `{}` of the program. It is also the Python name
that stands for a traced argument in expressions, so it is a plain identifier."""
_MARKERS = re.compile(r"HCPTRACE(\d+)X")
_PLAIN_TEXT = re.compile(r"[A-Za-z0-9 ._:+-]*")
"""Text xacro writes unchanged into an attribute or element (no character it escapes)."""
_XACRO_LOCK = threading.RLock()
"""xacro keeps its state in module globals (and tracing changes two of them): one run at a time."""


def xacro_text(path: Path, mappings: Mapping[str, object]) -> str:
    """The URDF text xacro renders from the template at `path` with `mappings` as its arguments.

    xacro's header names the template's absolute path: it is named from its folder instead, so
    that a robot renders to the same text (and file name) in every checkout and machine.
    """
    import xacro

    with _XACRO_LOCK, redirect_stderr(io.StringIO()):  # xacro warns about nothing we control
        document = xacro.process_file(str(path), mappings=dict(mappings))
    return document.toprettyxml(indent="  ").replace(str(path), f"{path.parent.name}/{path.name}")


def traceable_number(text: str) -> int | float | None:
    """The number xacro reads from argument `text` (an int, else a float), where tracing it
    gives xacro's text: a finite number >= 0 written as Python writes it; else None."""
    if not text[:1].isdigit() or "_" in text:
        return None
    for kind in (int, float):
        try:
            value = kind(text)
        except ValueError:
            continue
        return value if math.isfinite(value) and repr(value) == text else None
    return None


class Untraceable(Exception):
    """A traced number was used in a way that cannot be replayed (`int()`, `math.sqrt`, ...)."""


@dataclass
class _Trace:
    """What one xacro run did with the traced numbers: cells of values (constants, arguments,
    results of operations), the guards on them, and the slots that the markers in the text name."""

    values: list = field(default_factory=list)
    """Each cell's value in the run being traced."""
    constants: dict[int, object] = field(default_factory=dict)
    arguments: list[tuple[int, str]] = field(default_factory=list)
    """(cell, argument name): the traced arguments."""
    operations: list[tuple[int, Callable, tuple[int, ...]]] = field(default_factory=list)
    """(cell, function, operand cells), in the order xacro did them."""
    guards: list[tuple[int, bool]] = field(default_factory=list)
    """(cell, truth value xacro's control flow took)."""
    slots: list[tuple[Callable | None, int | str]] = field(default_factory=list)
    """What each marker stands for: (formatter, cell), or (None, name of a text argument)."""

    def cell(self, value) -> int:
        """The cell that operand `value` is: its own if traced, else a new constant."""
        if isinstance(value, _Traced):
            if value.trace is not self:
                raise Untraceable("a number traced by another program")
            return value.cell
        self.constants[len(self.values)] = value
        self.values.append(value)
        return len(self.values) - 1

    def apply(self, function: Callable, *operands) -> _Traced | NotImplementedType:
        """The traced result of `function(*operands)`, recorded as an operation (NotImplemented
        where an operand is no number, so that Python tries the other's method or fails)."""
        if not all(isinstance(x, (_Traced, int, float)) for x in operands):
            return NotImplemented
        cells = tuple(self.cell(x) for x in operands)
        value = function(*(self.values[c] for c in cells))
        self.values.append(value)
        self.operations.append((len(self.values) - 1, function, cells))
        return _Traced(self, len(self.values) - 1)

    def argument(self, name: str, value: int | float) -> tuple[str, _Traced]:
        """The marker (also its Python name) and the traced number of argument `name`, whose
        value here is `value`."""
        self.values.append(value)
        cell = len(self.values) - 1
        self.arguments.append((cell, name))
        return self.marker(str, cell), _Traced(self, cell)

    def marker(self, formatter: Callable | None, cell: int | str) -> str:
        self.slots.append((formatter, cell))
        return _MARKER.format(len(self.slots) - 1)


class _Traced:
    """A number of a traced run: operations on it are recorded in its trace, text made of it
    becomes a marker, and a branch taken on it (`bool()`) becomes a guard."""

    __slots__ = ("trace", "cell")

    def __init__(self, trace: _Trace, cell: int):
        self.trace = trace
        self.cell = cell

    def __bool__(self) -> bool:
        truth = bool(self.trace.values[self.cell])
        self.trace.guards.append((self.cell, truth))
        return truth

    def __str__(self) -> str:
        return self.trace.marker(str, self.cell)

    def __repr__(self) -> str:
        return self.trace.marker(repr, self.cell)

    def __format__(self, spec: str) -> str:
        return self.trace.marker(lambda value: format(value, spec), self.cell)

    def _refuse(self, *args):
        raise Untraceable("a traced number converted to a plain one")

    __float__ = __int__ = __index__ = __complex__ = _refuse
    __hash__ = object.__hash__


def _binary(function: Callable) -> tuple[Callable, Callable]:
    def forward(self, other):
        return self.trace.apply(function, self, other)

    def reflected(self, other):
        return self.trace.apply(function, other, self)

    return forward, reflected


for _name, _function in {
    "add": operator.add,
    "sub": operator.sub,
    "mul": operator.mul,
    "truediv": operator.truediv,
    "floordiv": operator.floordiv,
    "mod": operator.mod,
    "pow": operator.pow,
}.items():
    _forward, _reflected = _binary(_function)
    setattr(_Traced, f"__{_name}__", _forward)
    setattr(_Traced, f"__r{_name}__", _reflected)
for _name, _function in {"lt": operator.lt, "le": operator.le, "gt": operator.gt, "ge": operator.ge}.items():
    setattr(_Traced, f"__{_name}__", _binary(_function)[0])
_Traced.__eq__ = _binary(operator.eq)[0]
_Traced.__ne__ = _binary(operator.ne)[0]
for _name, _function in {"neg": operator.neg, "pos": operator.pos, "abs": abs}.items():
    setattr(_Traced, f"__{_name}__", lambda self, function=_function: self.trace.apply(function, self))
_Traced.__round__ = lambda self, digits=None: self.trace.apply(lambda x: round(x, digits), self)


def _float(value=0.0):
    """xacro's `float` while tracing: a traced number stays traced."""
    return value.trace.apply(float, value) if isinstance(value, _Traced) else builtins.float(value)


@contextmanager
def _tracing(leaves: Mapping[str, _Traced]) -> Iterator[None]:
    """xacro with the traced arguments in reach: their markers are names in its expressions,
    and read as a literal (`<xacro:property value="$(arg l0)"/>`, a macro's parameter) they are
    the traced numbers; `float()` keeps a traced number traced."""
    import xacro

    symbols = xacro._global_symbols
    literal = xacro.Table.__dict__["_eval_literal"]

    def traced_literal(value):
        return leaves[value] if isinstance(value, str) and value in leaves else literal.__func__(value)

    saved_float = symbols["float"]
    symbols.update(leaves, float=_float)
    xacro.Table._eval_literal = staticmethod(traced_literal)
    try:
        yield
    finally:
        xacro.Table._eval_literal = literal
        symbols["float"] = saved_float
        for name in leaves:
            del symbols[name]


@dataclass(frozen=True)
class TemplateProgram:
    """A template's text with markers, and how to compute what each marker stands for."""

    pieces: tuple[str, ...]
    """Literal text and slot numbers, alternating: text, slot, text, ..., text."""
    slots: tuple[tuple[Callable | None, int | str], ...]
    initial: tuple
    """Each cell's value before arguments and operations are filled in (the constants)."""
    arguments: tuple[tuple[int, str], ...]
    operations: tuple[tuple[int, Callable, tuple[int, ...]], ...]
    guards: tuple[tuple[int, bool], ...]

    def render(self, arguments: Mapping[str, str]) -> str | None:
        """xacro's text for `arguments`; None where their numbers take another branch."""
        values = list(self.initial)
        for cell, name in self.arguments:
            values[cell] = traceable_number(arguments[name])
        try:
            for cell, function, operands in self.operations:
                values[cell] = function(*[values[c] for c in operands])
        except ArithmeticError:
            return None  # xacro fails on these numbers: let it say so
        if any(bool(values[cell]) is not truth for cell, truth in self.guards):
            return None
        texts = [
            formatter(values[cell]) if formatter is not None else arguments[cell] for formatter, cell in self.slots
        ]
        pieces = list(self.pieces)
        pieces[1::2] = [texts[slot] for slot in self.pieces[1::2]]
        return "".join(pieces)


def compile_template(
    path: Path, arguments: Mapping[str, str], traced: frozenset[str], text_arguments: frozenset[str] = frozenset()
) -> TemplateProgram:
    """The program of the template at `path` for robots whose arguments differ from `arguments`
    only in `traced` (numbers, see `traceable_number`) and `text_arguments` (written out as they
    are): xacro runs once, on `arguments`. Raises `Untraceable` where it cannot be replayed."""
    trace = _Trace()
    mappings: dict[str, object] = dict(arguments)
    leaves = {}
    for name in sorted(traced):
        value = traceable_number(arguments[name])
        if value is None:
            raise ValueError(f"argument {name}={arguments[name]!r}: not a traceable number")
        mappings[name], traced_number = trace.argument(name, value)
        leaves[mappings[name]] = traced_number
    for name in sorted(text_arguments):
        mappings[name] = trace.marker(None, name)
    sources = [file.read_text() for file in path.parent.glob("*.xacro")] + list(arguments.values())
    if any(_MARKERS.search(source) for source in sources):
        raise Untraceable(f"the templates beside {path} or the arguments contain a marker {_MARKER}")
    try:
        with _XACRO_LOCK, _tracing(leaves):
            text = xacro_text(path, mappings)
    except Exception as error:
        cause = error
        while cause is not None and not isinstance(cause, Untraceable):
            cause = cause.__cause__ or cause.__context__  # xacro wraps the errors of expressions
        if cause is None:
            raise
        raise Untraceable(str(cause)) from error
    parts = _MARKERS.split(text)
    return TemplateProgram(
        pieces=tuple(part if i % 2 == 0 else int(part) for i, part in enumerate(parts)),
        slots=tuple(trace.slots),
        initial=tuple(trace.constants.get(cell) for cell in range(len(trace.values))),
        arguments=tuple(trace.arguments),
        operations=tuple(trace.operations),
        guards=tuple(trace.guards),
    )


class TemplateRenderer:
    """xacro's text for a template and arguments, from programs compiled on first use.

    The numbers among the arguments are traced, and so are the `text_arguments` written in
    plain characters; a program serves every robot with the same other arguments (the type's
    structure, the tool) whose numbers take the same branches. Where tracing fails, xacro runs.
    """

    def __init__(self, path: Path, text_arguments: frozenset[str] = frozenset()):
        self.path = path
        self.text_arguments = text_arguments
        self._programs: dict[tuple, list[TemplateProgram] | None] = {}
        self._lock = threading.Lock()

    def render(self, arguments: Mapping[str, str]) -> str:
        texts = frozenset(n for n in self.text_arguments if n in arguments and _plain(arguments[n]))
        traced = frozenset(n for n, v in arguments.items() if n not in texts and traceable_number(v) is not None)
        key = (traced, texts, tuple(sorted((n, v) for n, v in arguments.items() if n not in traced | texts)))
        with self._lock:
            programs = self._programs.setdefault(key, [])
            if programs is None:
                return xacro_text(self.path, arguments)  # a key that cannot be traced
            for program in programs:
                text = program.render(arguments)
                if text is not None:
                    return text
            try:
                program = compile_template(self.path, arguments, traced, texts)
            except Exception:
                text = xacro_text(self.path, arguments)  # xacro's own error where the arguments are bad
                self._programs[key] = None  # else xacro renders what tracing cannot
                return text
            programs.append(program)
        text = program.render(arguments)
        if text is None:
            raise AssertionError(f"{self.path.name}: a program declined the robot it was compiled from")
        return text

    def program_count(self) -> int:
        """How many programs are compiled (a key that fell back to xacro counts none)."""
        return sum(len(programs or ()) for programs in self._programs.values())


def _plain(text: str) -> bool:
    return _PLAIN_TEXT.fullmatch(text) is not None and not _MARKERS.search(text)


__all__ = ["TemplateProgram", "TemplateRenderer", "Untraceable", "compile_template", "traceable_number", "xacro_text"]
