"""The oracle proves the tasks solvable: success rates on held-out robots."""

import json
from dataclasses import replace

import gymnasium
import numpy as np
import pytest

import hcp_bench  # noqa: F401
from hcp_bench.cli import main
from hcp_bench.control import OracleController
from hcp_bench.control.oracle import ALIGNED, TRANSIT_REACHED
from tests.conftest import nominal_spec


def oracle_success(task: str, robots: int, capsys) -> float:
    """The oracle's success on the first `robots` type-I test robots, one episode each (episode
    k from reset seed k), as `hcp-bench eval` measures it."""
    argv = ["eval", "--algo", "oracle", "--split", "novel", "--task", task, "--pool", "test:I"]
    capsys.readouterr()
    assert main([*argv, "--trials", "1", "--robots", str(robots), "--json"]) == 0
    (result,) = json.loads(capsys.readouterr().out)["results"]
    return result["mean"]


def test_oracle_reaches_on_type_i_robots(capsys):
    assert oracle_success("reacher", 10, capsys) >= 0.9


def test_oracle_inserts_the_peg_with_the_nominal_arm():
    env = gymnasium.make("hcp_bench/PegInsertion-v0", robot=nominal_spec("I"), mode="eval")
    oracle = OracleController(env)
    observation, _ = env.reset(seed=0)
    for _ in range(200):
        observation, _, terminated, _, info = env.step(oracle.act(observation))
        if terminated:
            break
    assert info["is_success"]


def test_oracle_needs_a_manipulator_env():
    with pytest.raises(ValueError, match="manipulator tasks"):
        OracleController(gymnasium.make("hcp_bench/Hopper-v0"))


@pytest.mark.slow
@pytest.mark.parametrize("task,threshold", [("reacher", 0.95), ("peg-fixed", 0.90)])
def test_oracle_meets_the_issue_thresholds_on_type_i_test_robots(task, threshold, capsys):
    """All 1000: hundreds of robots differ by up to 10 points, and the oracle was tuned on the first 400."""
    assert oracle_success(task, 1000, capsys) >= threshold


def _peg_oracle(robot):
    env = gymnasium.make("hcp_bench/PegInsertion-v0", robot=robot, mode="eval")
    oracle = OracleController(env)
    observation, _ = env.reset(seed=0)
    oracle.act(observation)  # plans the episode
    return env.unwrapped, oracle


def test_an_episode_draws_the_same_random_restarts_whatever_came_before_it():
    env, oracle = _peg_oracle(nominal_spec("I"))
    start = oracle.rng.bit_generator.state
    oracle.rng.random(10)  # re-plans during the episode draw restarts
    observation, _ = env.reset(seed=1, options={"robot": nominal_spec("E")})
    oracle.act(observation)
    observation, _ = env.reset(seed=0, options={"robot": nominal_spec("I")})
    oracle.act(observation)
    assert oracle.rng.bit_generator.state == start


def test_a_locked_joint_keeps_its_angle_in_every_planned_configuration():
    env, oracle = _peg_oracle(nominal_spec("I"))
    q, _ = env.robot.joint_state()
    oracle.locked[1] = True
    oracle._plan()
    assert len(oracle.waypoints) > 3
    assert all(configuration[1] == q[1] for _, configuration, _ in oracle.waypoints)


def test_a_saturated_joint_that_does_not_turn_while_poi_stalls_gets_locked():
    env, oracle = _peg_oracle(nominal_spec("I"))
    q, _ = env.robot.joint_state()
    position = env.robot_model().poi_position(q)
    target = q + np.r_[0.0, 0.5, np.zeros(len(q) - 2)]  # joint 1 far from its target
    torque = np.zeros(len(q))
    torque[1] = env.robot.torque_limits[1]  # pushing towards it with all it has
    moving = [oracle._stuck(q, position + [0.01 * k, 0.0, 0.0], target, torque) for k in range(oracle.stall_steps + 2)]
    assert not any(moving) and not oracle.locked.any()  # poi moves: nothing is stuck
    still = [oracle._stuck(q, position, target, torque) for _ in range(oracle.stall_steps)]
    assert still[-1] and oracle.locked.tolist() == [i == 1 for i in range(len(q))]


def test_locked_joints_are_freed_when_the_plan_reaches_its_next_stage():
    env, oracle = _peg_oracle(nominal_spec("I"))
    oracle.locked[1] = True
    oracle._plan()
    assert oracle._ik_options["weights"][1] == 0.0
    assert oracle.waypoints[0].kind == oracle.waypoints[1].kind == "transit"
    oracle._advance(oracle.waypoints[0].position)  # on to the next transit waypoint: the same stage
    assert oracle.waypoints[0].kind == "transit" and oracle.locked[1]
    while oracle.waypoints[1].kind == "transit":
        oracle.waypoints.pop(0)
    oracle._advance(oracle.waypoints[0].position)  # on to the hole's mouth: the next stage
    assert oracle.waypoints[0].kind == "mouth"
    assert not oracle.locked.any() and oracle._ik_options["weights"][1] > 0.0


def test_waypoints_the_arm_cannot_hold_up_are_skipped(bank):
    """I-test-0029 cannot hold its start pose (gravity at its shoulder beyond the limit)."""
    env, oracle = _peg_oracle(bank.robot("I-test-0029"))
    model, limits = env.robot_model(), np.asarray(env.robot.torque_limits)
    assert np.any(np.abs(model.gravity(np.zeros(model.dof))) > limits)
    first = oracle.waypoints[0].configuration
    assert np.all(np.abs(model.gravity(first)) <= limits)


def test_an_arm_below_the_transit_path_goes_on_from_where_it_is():
    env, oracle = _peg_oracle(nominal_spec("I"))
    current, following = oracle.waypoints[:2]
    assert current.kind == following.kind == "transit"
    step = following.position - current.position
    beyond = following.position + step  # past the next waypoint, far from this one
    assert np.linalg.norm(beyond - current.position) > TRANSIT_REACHED
    assert oracle._passed(beyond)
    assert not oracle._passed(current.position - step)  # short of it: not passed


def test_the_hole_mouth_is_passed_only_when_aligned_over_it():
    env, oracle = _peg_oracle(nominal_spec("I"))
    while oracle.waypoints[0].kind != "mouth":
        oracle.waypoints.pop(0)
    mouth, inside = oracle.waypoints[:2]
    assert not oracle._passed(inside.position + [2 * ALIGNED, 0.0, 0.0])  # nearer the next, but beside the hole
    assert oracle._passed(mouth.position + [0.5 * ALIGNED, 0.0, 0.0])


def test_the_control_law_cancels_each_joints_damping():
    base = nominal_spec("I")
    torques = {}
    for damping in (0.5, 20.0):
        spec = replace(base, robot_id=f"damping-{damping}", damping=(damping,) * 7)
        env, oracle = _peg_oracle(spec)
        q = np.full(7, 0.1)
        qd = np.linspace(-1.0, 1.0, 7)
        torques[damping] = oracle._torque(env.robot_model(), q, qd, q)
    np.testing.assert_allclose(torques[20.0] - torques[0.5], 19.5 * np.linspace(-1.0, 1.0, 7), atol=1e-9)


def test_stall_time_is_read_from_the_env_control_period():
    from hcp_bench.sim import PhysicsSettings

    for substeps, steps in ((10, 10), (5, 20)):  # 50 Hz and 100 Hz: 0.2 s either way
        physics = PhysicsSettings(substeps=substeps)
        env = gymnasium.make("hcp_bench/Reacher-v0", robot=nominal_spec("I"), physics=physics)
        assert OracleController(env).stall_steps == steps
        env.close()


def test_the_gains_are_stable_below_the_longest_control_period_and_the_oracle_refuses_a_longer_one():
    """Independently of the controller: a unit double integrator under u = -Kp x - Kd v, u held
    for T (zero-order hold), is stable while the spectral radius of its step map is below 1."""
    from hcp_bench.control.oracle import MAX_CONTROL_PERIOD, POSITION_GAIN, VELOCITY_GAIN
    from hcp_bench.sim import PhysicsSettings

    def radius(period):
        step = np.array([[1.0, period], [0.0, 1.0]])
        held = np.array([[period**2 / 2], [period]])
        return max(abs(np.linalg.eigvals(step - held @ np.array([[POSITION_GAIN, VELOCITY_GAIN]]))))

    assert radius(0.02) < 0.8 and radius(0.98 * MAX_CONTROL_PERIOD) < 1.0 < radius(1.02 * MAX_CONTROL_PERIOD)
    for substeps, refused in ((25, False), (29, True)):  # 50 ms and 58 ms
        physics = PhysicsSettings(substeps=substeps)
        env = gymnasium.make("hcp_bench/Reacher-v0", robot=nominal_spec("I"), physics=physics)
        if refused:
            with pytest.raises(ValueError, match="control period under 57.7 ms"):
                OracleController(env)
        else:
            OracleController(env)
        env.close()
