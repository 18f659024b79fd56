import dataclasses

import pybullet
import pytest

from hcp_bench.robots.bank import load_bank
from hcp_bench.robots.ranges import MANIPULATOR_NOMINAL_LENGTHS
from hcp_bench.robots.sampling import uniform_robot
from hcp_bench.robots.spec import RobotSpec
from hcp_bench.robots.types import robot_type
from hcp_bench.sim import PhysicsSettings, connect


@pytest.fixture(scope="session")
def bank():
    return load_bank()


@pytest.fixture
def client():
    client_id = connect(PhysicsSettings())
    yield client_id
    pybullet.disconnect(client_id)


def nominal_spec(kind: str = "I", **changes) -> RobotSpec:
    """A robot of `kind` with nominal lengths, light damping, no friction, small armature."""
    spec = uniform_robot(
        kind, f"test-{kind}", damping=0.01, friction=0.0, armature=0.1 if robot_type(kind).family == "hopper" else 0.01
    )
    if kind not in ("J", "fetch_like", "hopper"):
        assert dict(spec.link_lengths) == pytest.approx(MANIPULATOR_NOMINAL_LENGTHS)
    return dataclasses.replace(spec, **changes)


def pytest_collection_modifyitems(config, items):
    """A `slow` test runs for hours (training to a threshold): the suite's time limit
    (`timeout` in setup.cfg, for CI) is lifted for it unless it sets its own."""
    for item in items:
        if item.get_closest_marker("slow") is not None and item.get_closest_marker("timeout") is None:
            item.add_marker(pytest.mark.timeout(0))
