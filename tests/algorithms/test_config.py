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


def test_a_recorded_config_takes_added_fields_as_they_ran_and_lists_back_as_tuples_where_they_were():
    import dataclasses
    from typing import ClassVar

    from hcp_bench.algorithms.protocol import recorded_config

    @dataclasses.dataclass(frozen=True, kw_only=True)
    class Config:
        hidden: tuple = (64, 64)
        names: list = dataclasses.field(default_factory=list)
        new_flag: bool = False
        newer: int = 3
        FIELDS_ADDED: ClassVar[dict] = {"new_flag": True}

    class Algorithm:
        name = "mine"

    Algorithm.Config = Config
    config = recorded_config(Algorithm, {"hidden": [32, 32], "names": ["a"]}, "run.json")
    assert config == Config(hidden=(32, 32), names=["a"], new_flag=True, newer=3)  # a list field stays a list
    assert recorded_config(Algorithm, {"new_flag": False}, "run.json").new_flag is False  # recorded: as recorded
    with pytest.raises(ValueError, match="run.json: its config does not fit mine's"):
        recorded_config(Algorithm, {"gone": 1}, "run.json")
