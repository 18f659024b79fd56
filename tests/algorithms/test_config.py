"""`--set FIELD=VALUE`: values read as their field's type, bad input named."""

import dataclasses

import pytest

from hcp_bench.algorithms.config import with_overrides


@dataclasses.dataclass(frozen=True, kw_only=True)
class Example:
    lr: float = 1e-4
    steps: int = 100
    overlap: bool = False
    hidden: tuple[int, ...] = (128, 256)
    name: str = "a"


def test_values_are_read_as_their_fields_types():
    config = with_overrides(Example(), ["lr=3e-4", "steps=7", "overlap=true", "hidden=64, 64,32", "name=b"])
    assert config == Example(lr=3e-4, steps=7, overlap=True, hidden=(64, 64, 32), name="b")
    assert with_overrides(Example(overlap=True), ["overlap=False"]).overlap is False  # not bool("False")
    assert with_overrides(Example(), []) == Example()


@pytest.mark.parametrize(
    "assignment, message",
    [
        ("learning_rate=1", "no field 'learning_rate'"),
        ("ovrelap=true", "did you mean overlap"),
        ("steps=1.5", "'1.5' does not read as int"),
        ("overlap=maybe", "'maybe' does not read as bool"),
        ("steps", "expected FIELD=VALUE"),
    ],
)
def test_bad_assignments_say_what_is_wrong(assignment, message):
    with pytest.raises(ValueError, match=message):
        with_overrides(Example(), [assignment])
