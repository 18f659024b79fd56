"""Every robot of the bank stays stable at every action under the chosen integration.

Manipulators: 2 ms steps, 10 per action (50 Hz); hoppers: 2 ms, 4 per action (Gym's). Random
actions for 200 steps must leave every state finite and every joint slower than
SPEED_BOUND. CI checks 30 robots per family; `pytest -m slow` checks 1000.
"""

import numpy as np
import pytest

from hcp_bench.robots.bank import load_bank
from hcp_bench.robots.hopper_geometry import standing_height
from hcp_bench.sim import PhysicsSettings, connect, load_robot
from hcp_bench.sim.bullet import pybullet

SPEED_BOUND = 80.0  # rad/s; the fastest joint over 1000 robots per family was 55.7 (docs/envs.md)
STEPS = 200


def _robots(count):
    bank = load_bank()
    manipulators = [spec for kind in "ABCDEFGHIJ" for spec in bank.group(f"{kind}/test")] + list(
        bank.group("fetch_like/test")
    )
    rng = np.random.default_rng(0)
    picks = rng.choice(len(manipulators), count, replace=False)
    hoppers = bank.group("hopper/test")[:count]
    return [manipulators[i] for i in picks], hoppers


def _max_speed(spec, substeps, rng):
    client = connect(PhysicsSettings(time_step=0.002))
    try:
        robot = load_robot(spec, client, "peg")
        if spec.family == "hopper":  # on a floor, from standing
            plane = pybullet.createCollisionShape(pybullet.GEOM_PLANE, physicsClientId=client)
            pybullet.createMultiBody(0, plane, physicsClientId=client)
            pybullet.resetJointState(robot.body_id, 1, standing_height(spec), physicsClientId=client)
        fastest = 0.0
        for _ in range(STEPS):
            robot.step(rng.uniform(-1, 1, robot.dof) * robot.torque_limits, substeps)
            q, qd = robot.joint_state()
            assert np.all(np.isfinite(q)) and np.all(np.isfinite(qd)), spec.robot_id
            fastest = max(fastest, float(np.abs(qd).max()))
        return fastest
    finally:
        pybullet.disconnect(client)


def _check(count):
    rng = np.random.default_rng(1)
    manipulators, hoppers = _robots(count)
    speeds = [_max_speed(spec, 10, rng) for spec in manipulators] + [_max_speed(spec, 4, rng) for spec in hoppers]
    assert max(speeds) < SPEED_BOUND, max(speeds)
    return max(speeds)


def test_random_actions_stay_stable_on_30_robots_per_family():
    _check(30)


@pytest.mark.slow
def test_random_actions_stay_stable_on_1000_robots_per_family():
    print(f"fastest joint: {_check(1000):.1f} rad/s")
