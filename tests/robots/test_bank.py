import gzip
import json
import shutil

import pytest

from hcp_bench.robots import ROBOT_TYPES
from hcp_bench.robots.bank import BANK_PATH, bank_content, bank_plan, load_bank, recorded_sha256


def test_bank_has_every_group_with_its_count(bank):
    plan = {group.name: group for group in bank_plan()}
    assert set(bank.groups) == set(plan)
    for name, group in plan.items():
        assert len(bank.group(name)) == group.count
        assert {spec.robot_type for spec in bank.group(name)} == {group.robot_type}
    for kind in ROBOT_TYPES:
        if kind != "hopper":
            assert [len(bank.group(f"{kind}/{part}")) for part in ("train", "val", "test")] == [140, 100, 1000]
    assert [len(bank.group(f"hopper/{part}")) for part in ("train", "val", "test")] == [1000, 100, 1000]


def test_robot_ids_are_unique(bank):
    ids = [spec.robot_id for group in bank.groups.values() for spec in group]
    assert len(ids) == len(set(ids))
    assert bank.robot("E-test-0042").robot_type == "E"


def test_dynamics_only_and_damping_stress_groups(bank):
    nominal = bank.group("I-dynamics/train")[0].link_lengths
    assert all(spec.link_lengths == nominal for spec in bank.group("I-dynamics/test"))
    assert len({spec.damping for spec in bank.group("I-dynamics/test")}) == 1000
    assert max(max(s.damping) for s in bank.group("I-damping/train")) < 2.0
    stress = bank.group("I-damping/test/40-50")
    assert min(min(s.damping) for s in stress) >= 40.0 and max(max(s.damping) for s in stress) < 50.0


def test_committed_bank_is_what_the_generator_makes():
    committed = json.loads(gzip.decompress(BANK_PATH.read_bytes()))
    assert committed == json.loads(json.dumps(bank_content()))


def test_modified_bank_is_refused(tmp_path):
    copy = tmp_path / BANK_PATH.name
    shutil.copy(BANK_PATH, copy)
    shutil.copy(BANK_PATH.with_name(BANK_PATH.name + ".sha256"), tmp_path)
    assert load_bank(copy).sha256 == recorded_sha256()
    data = bytearray(copy.read_bytes())
    data[len(data) // 2] ^= 0xFF
    copy.write_bytes(bytes(data))
    with pytest.raises(ValueError, match="was modified"):
        load_bank(copy)


def test_missing_bank_is_a_clear_error(tmp_path):
    with pytest.raises(FileNotFoundError, match="hash file"):
        load_bank(tmp_path / "robot_bank.json.gz")
