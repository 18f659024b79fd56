import configparser
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def test_setup_cfg_lists_every_package():
    config = configparser.ConfigParser()
    config.read(ROOT / "setup.cfg")
    listed = set(config["options"]["packages"].split())
    found = {".".join(p.parent.relative_to(ROOT).parts) for p in (ROOT / "hcp_bench").rglob("__init__.py")}
    assert found <= listed
    assert {"hcp_baselines", "robots_urdf"} <= listed


def test_templates_and_data_are_package_data():
    config = configparser.ConfigParser()
    config.read(ROOT / "setup.cfg")
    data = config["options.package_data"]
    assert "*.xacro" in data["robots_urdf"]
    assert "data/*.gz" in data["hcp_bench"] and "data/splits/*.json" in data["hcp_bench"]
