import pytest

from hcp_bench.robots.bank import recorded_sha256
from hcp_bench.robots.splits import build_splits, list_splits, load_split, split_named

PAPER_SETTINGS = {
    "reacher-H": "H",
    "reacher-E": "E",
    "peg-fixed-H": "H",
    "peg-fixed-E": "E",
    "peg-fixed-I": "I",
    "peg-random-H": "H",
    "peg-random-E": "E",
    "peg-random-I": "I",
}


def test_every_split_is_listed():
    assert set(list_splits()) == set(PAPER_SETTINGS) | {"dynamics-only", "damping-stress", "novel", "hopper"}


def test_committed_manifests_are_what_the_builder_makes():
    for split in build_splits(recorded_sha256()):
        assert load_split(split.name) == split


@pytest.mark.parametrize("name", list_splits())
def test_held_out_types_never_train_or_validate(name, bank):
    split = load_split(name)
    assert split.bank_sha256 == bank.sha256
    seen = {spec.robot_type for pool in ("train", "val") for spec in split.robots(pool, bank)}
    assert not seen & set(split.held_out)
    train_ids = {spec.robot_id for spec in split.robots("train", bank)}
    for pool in split.pools:
        robots = split.robots(pool, bank)
        assert robots
        if pool != "train":
            assert not train_ids & {spec.robot_id for spec in robots}


@pytest.mark.parametrize("name,held_out", PAPER_SETTINGS.items())
def test_paper_settings(name, held_out, bank):
    split = load_split(name)
    assert split.held_out == (held_out,)
    assert {spec.robot_type for spec in split.robots("train", bank)} == set("ABCDEFGHI") - {held_out}
    assert len(split.robots("train", bank)) == 8 * 140
    assert {spec.robot_type for spec in split.robots(f"test:{held_out}", bank)} == {held_out}
    assert len(split.robots(f"test:{held_out}", bank)) == 1000


def test_unknown_split_and_pool_errors():
    with pytest.raises(ValueError, match="unknown split 'reacher-X'; did you mean reacher-"):
        load_split("reacher-X")
    with pytest.raises(ValueError, match="no pool 'test:Q'"):
        load_split("reacher-E").robots("test:Q")


def test_a_split_name_takes_its_type_in_either_case():
    assert split_named("reacher-e") == "reacher-E" and split_named("PEG-RANDOM-h") == "peg-random-H"
    assert split_named("Damping-Stress") == "damping-stress"
    assert split_named("reacher-Q") == "reacher-Q"  # for load_split to refuse with the closest names


def test_a_pool_name_takes_its_type_in_either_case_and_a_wrong_one_is_shown_the_closest():
    split = load_split("novel")
    assert split.pool_named("test:e") == "test:E" and split.pool_named("TEST:Fetch_Like") == "test:fetch_like"
    assert split.pool_named("Val") == "val" and split.pool_named("test:J") == "test:J"
    with pytest.raises(ValueError, match="no test pool 'val'") as raised:
        split.pool_named("val", among=split.test, kind="test pool")
    assert "train" not in str(raised.value)
    with pytest.raises(ValueError, match=r"no pool 'tset:e'.*did you mean test:E"):
        load_split("reacher-E").pool_named("tset:e")


def test_pool_names_that_differ_in_case_only_are_not_guessed_between():
    import dataclasses

    split = load_split("reacher-E")
    odd = dataclasses.replace(split, test={**split.test, "test:e": split.test["test:E"]})
    assert odd.pool_named("test:E") == "test:E" and odd.pool_named("test:e") == "test:e"
    with pytest.raises(ValueError, match="'TEST:E' could be test:E or test:e"):
        odd.pool_named("TEST:E")
