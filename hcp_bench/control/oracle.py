"""The oracle: a model-based controller that knows the robot exactly (the ceiling row).

It reads the true joint state from the simulator (not the noisy observation) and uses the
robot's true Pinocchio model (lengths, masses, armature, damping, friction), acting through
the env's own torque actions and limits. It plans with inverse kinematics inside the joint
limits, then tracks the plan with computed-torque control and gravity, Coriolis, damping and
friction compensation:

    tau = M (Kp (q* - q) - Kd qd) + h(q, qd) + c qd + f tanh((q* - q) / w)

The plan moves mostly the joints that can move: a joint whose dry friction takes most of its
torque limit gets little of the motion, one whose friction exceeds it none, and a joint that
damping keeps slow gets less (IK weights (1 - f / tau_max)^2 min(1, v_max / FAST_JOINT) with
v_max = (tau_max - f) / c). Every control step q* is solved again from the joints' actual
angles, so that joints that lag behind stay behind and the others make up for them. A joint
that pushes with its whole limit and does not turn while `poi` has stopped short is stuck
(friction, a load it cannot lift, a contact): it is locked where it is and the plan redone,
until the next stage of the plan (over the hole, then down it), which frees it again.

- reacher: q* puts `poi` on the goal;
- peg insertion: a script of waypoints, each with the peg within PEG_TILT of upright as far as
  the motion left after the position allows (a secondary IK task; its turn about the vertical
  is free), the arm's joints ARM_CLEARANCE above the table: from the start in and down to
  TRANSIT_HEIGHT over the hole (which folds the arm: many arms cannot lift themselves fully
  extended), then down the vertical through the hole to PUSH_BELOW_GOAL under the goal, every
  TRANSIT_SPACING on the way and every INSERTION_SPACING from APPROACH_HEIGHT down. Waypoints
  at the start of the way that the arm is too heavy to hold (gravity beyond a joint's limit)
  are skipped.
  The next waypoint is taken when `poi` is within TRANSIT_REACHED of the current one (at the
  hole's mouth ALIGNED sideways and ALIGNED_HEIGHT up or down, INSIDE_REACHED inside the
  hole, whose walls guide the peg), or on the way across when it is nearer the next one.
  Inside, the target is a point on the hole's axis INSERTION_LEAD below the peg, so that the
  peg keeps to the axis between waypoints.

Where no configuration reaches a point (the goal is outside this robot's workspace), the
closest point IK finds is the target: the oracle does its best and fails honestly.
"""

from __future__ import annotations

import zlib
from typing import NamedTuple

import numpy as np

from hcp_bench.envs.goal_env import GoalEnv

# 1/s^2 per joint: 17 rad/s of bandwidth, a continuous-time gain. The torque is held for one
# control period (`env.physics.control_period`), so it needs a rate well above 17 rad/s: at the
# default 50 Hz one period is 0.35 rad of it.
POSITION_GAIN = 300.0
VELOCITY_GAIN = 2.0 * np.sqrt(POSITION_GAIN)
MAX_CONTROL_PERIOD = 1.0 / np.sqrt(POSITION_GAIN)
"""Seconds: the longest control period at which this PD law, its torque held over the period,
is stable on a joint the mass-matrix feed-forward has made a unit double integrator (the
discrete loop's spectral radius reaches 1 at T = 1/sqrt(Kp), 58 ms, 17 Hz; 0.77 at 50 Hz).
The oracle refuses an env with a longer one."""
FRICTION_WIDTH = 0.002  # rad of joint error over which the friction feed-forward turns on
TRANSIT_HEIGHT = 0.06  # m above the table top, at least, for moving across it
APPROACH_HEIGHT = 0.015  # m above the table top where the insertion starts
TRANSIT_SPACING = 0.1  # m between waypoints in the open
INSERTION_SPACING = 0.03  # m between waypoints from the approach down
PUSH_BELOW_GOAL = 0.01  # m: the last waypoint, so that the peg is pushed onto the goal, not just towards it
TRANSIT_REACHED = 0.08  # m
INSERTION_REACHED = 0.005  # m
ALIGNED = 0.006  # m sideways from the approach point above the hole (the peg has 0.008 m of clearance)
ALIGNED_HEIGHT = 0.02  # m up or down from it: what matters there is to be over the hole
INSIDE_REACHED = 0.02  # m for the waypoints down the hole
INSERTION_LEAD = 0.02  # m below the peg on the hole's axis: where the oracle aims on the way down
# m above the table top for the arm's joints but the last two: the links are up to 0.068 m thick,
# and the L-shaped ones reach below their joints
ARM_CLEARANCE = 0.10
BRANCH_TOLERANCE = 0.002  # m
FAST_JOINT = 2.0  # rad/s: a joint that damping keeps slower than this gets less of the motion
STALL_TIME = 0.2  # s over which `poi` must move STALL_DISTANCE (in control steps: `stall_steps`)
STALL_DISTANCE = 0.003  # m
STALL_MOTION = 0.01  # rad a saturated joint must turn in that time
STALL_ERROR = 0.02  # rad from its target
SATURATED = 0.98  # |action| at which a joint has no torque left
UP = np.array([0.0, 0.0, 1.0])
PEG_TILT = 0.15  # rad the peg may lean from upright: the hole's walls guide it in


class Waypoint(NamedTuple):
    """A point of the plan: where `poi` should be, the configuration that puts it there, and
    its kind, which says when it counts as reached (see `_reached`)."""

    position: np.ndarray
    configuration: np.ndarray
    kind: str  # "transit" (across the table), "mouth" (over the hole), "inside" (down the hole) or "goal"


REACHED = {"transit": TRANSIT_REACHED, "inside": INSIDE_REACHED, "goal": INSERTION_REACHED}  # m; "mouth": ALIGNED


class OracleController:
    """`act(observation)` for a reacher or peg-insertion env (the observation is not used)."""

    def __init__(self, env, seed: int = 0) -> None:
        self.env: GoalEnv = env.unwrapped
        if not isinstance(self.env, GoalEnv):
            raise ValueError("the oracle controls the manipulator tasks (Reacher, PegInsertion)")
        period = self.env.physics.control_period
        if period >= MAX_CONTROL_PERIOD:
            raise ValueError(
                f"the oracle's gains need a control period under {MAX_CONTROL_PERIOD * 1000:.1f} ms "
                f"({1 / MAX_CONTROL_PERIOD:.1f} Hz); this env's is {period * 1000:.1f} ms"
            )
        self.peg = self.env.task.startswith("peg")
        self.seed = seed
        self.rng = np.random.default_rng(seed)
        """Random restarts of the planner's IK; drawn afresh for each episode from the seed, the
        robot and the goal, so that an episode's plan does not depend on the episodes before it."""
        self._episode = None
        self.locked = np.zeros(0, dtype=bool)
        """Joints found stuck in this stage of the plan (saturated and not moving): the plan
        leaves them where they are."""
        self._mobility = np.zeros(0)
        """How much of the IK's motion each joint gets, unless it is locked."""
        self._recent: list[tuple[np.ndarray, np.ndarray]] = []
        """(q, poi position) of the last `stall_steps` control steps."""
        self.stall_steps = max(2, round(STALL_TIME / self.env.physics.control_period))
        """Control steps in STALL_TIME, from the env's control period."""
        self.waypoints: list[Waypoint] = []
        """The plan's waypoints still ahead."""

    def _plan(self) -> None:
        env = self.env
        model = env.robot_model()
        q, _ = env.robot.joint_state()
        goal = env.goal
        if self.peg:
            start = model.poi_position(q)
            table_top = env.hole_centre[2]
            # in and down at once folds the arm, which a heavy arm can do (lifting a fully
            # extended one is often beyond its torques)
            above_hole = np.r_[goal[:2], table_top + TRANSIT_HEIGHT]
            approach = np.r_[goal[:2], table_top + APPROACH_HEIGHT]
            transit = _path([start, above_hole, approach], TRANSIT_SPACING)[1:]
            insertion = _path([approach, goal - [0.0, 0.0, PUSH_BELOW_GOAL]], INSERTION_SPACING)[1:]
            points = transit + insertion
            # precise at the hole's mouth; inside, the walls guide the peg
            kinds = ["transit"] * (len(transit) - 1) + ["mouth"] + ["inside"] * len(insertion)
            axis, floor = UP, table_top + ARM_CLEARANCE
        else:
            points, kinds, axis, floor = [goal], ["goal"], None, None
        spare = np.clip(1.0 - model.friction / env.robot.torque_limits, 0.0, 1.0)
        top_speed = spare * env.robot.torque_limits / model.damping  # rad/s where damping eats the rest
        self._mobility = spare**2 * np.minimum(1.0, top_speed / FAST_JOINT)
        weights = np.where(self.locked, 0.0, self._mobility)
        self._ik_options = dict(axis=axis, axis_tolerance=PEG_TILT, weights=weights, floor=floor, best_effort=True)
        self.waypoints = []
        for point, kind in zip(points, kinds):
            # where the point is out of reach, the nearest configuration found
            # stay on the current branch where it gets close, else search from random starts
            options = dict(initial=q, **self._ik_options)
            solution = model.inverse_kinematics(point, self.rng, attempts=1, **options)
            near_hole = kind in ("mouth", "inside")  # never swing the arm round there
            if not near_hole and np.linalg.norm(model.poi_position(solution) - point) > BRANCH_TOLERANCE:
                solution = model.inverse_kinematics(point, self.rng, **options)
            # reached means at the planned pose (where the point is out of reach, the nearest)
            self.waypoints.append(Waypoint(model.poi_position(solution), solution, kind))
            q = solution
        # a transit waypoint where the arm is too heavy to hold itself up is skipped
        limits = env.robot.torque_limits
        while len(self.waypoints) > 1 and self.waypoints[0].kind == "transit":
            if np.all(np.abs(model.gravity(self.waypoints[0].configuration)) <= limits):
                break
            self.waypoints.pop(0)

    def act(self, observation=None) -> np.ndarray:
        env = self.env
        model = env.robot_model()
        if env.episode != self._episode:
            self._episode = env.episode
            self.rng = self._episode_rng()
            self.locked = np.zeros(model.dof, dtype=bool)
            self._recent = []
            self._plan()
        q, qd = env.robot.joint_state()
        position = model.poi_position(q)
        self._advance(position)
        target = self._target(model, q, position)
        torque = self._torque(model, q, qd, target)
        if self._stuck(q, position, target, torque):
            self._plan()
            target = self._target(model, q, position)
            torque = self._torque(model, q, qd, target)
        action = np.zeros(env.action_space.shape)
        action[: model.dof] = np.clip(torque / env.robot.torque_limits, -1.0, 1.0)
        return action.astype(env.action_space.dtype)

    def _episode_rng(self) -> np.random.Generator:
        """A generator drawn from the seed, the robot and the goal alone."""
        goal_micrometres = np.round(self.env.goal * 1e6).astype(np.int64) % 2**32
        return np.random.default_rng([self.seed, zlib.crc32(self.env.robot_spec.robot_id.encode()), *goal_micrometres])

    def _advance(self, position: np.ndarray) -> None:
        """Drops the waypoints `poi` is done with. At a new stage of the plan (over the hole,
        down it) the locked joints are free again: the load or the contact that held them
        may be gone, and the plan's configurations already keep them where they were locked."""
        while len(self.waypoints) > 1 and self._passed(position):
            passed = self.waypoints.pop(0)
            if passed.kind != self.waypoints[0].kind and self.locked.any():
                self.locked[:] = False
                self._ik_options["weights"] = self._mobility

    def _passed(self, position: np.ndarray) -> bool:
        """Whether `poi` is done with the current waypoint: it has reached it, or, on the way
        across the table, it is nearer the next one (an arm that sags below the path or cuts a
        corner goes on from where it is instead of climbing back to the point it missed)."""
        current, following = self.waypoints[0], self.waypoints[1]
        if _reached(position, current):
            return True
        nearer_next = np.linalg.norm(position - following.position) < np.linalg.norm(position - current.position)
        return current.kind == "transit" and bool(nearer_next)

    def _target(self, model, q: np.ndarray, position: np.ndarray) -> np.ndarray:
        """The current waypoint's configuration, solved again from where the joints are now.

        Joints that lag behind (slow or stuck) stay behind and the others make up for them; the
        planned configuration stands where this local solution would end up further away.
        """
        planned_position, planned, kind = self.waypoints[0]
        point = planned_position
        if kind == "inside":
            # down the hole's axis: a point a little below the peg, so that it keeps to the axis
            bottom = self.waypoints[-1].position
            point = np.r_[bottom[:2], max(bottom[2], position[2] - INSERTION_LEAD)]
        solution = model.inverse_kinematics(point, self.rng, initial=q, attempts=1, **self._ik_options)
        miss = np.linalg.norm(model.poi_position(solution) - point)
        if miss > np.linalg.norm(planned_position - point) + BRANCH_TOLERANCE:
            return planned
        return solution

    def _torque(self, model, q: np.ndarray, qd: np.ndarray, target: np.ndarray) -> np.ndarray:
        error = target - q
        return (
            model.mass_matrix(q) @ (POSITION_GAIN * error - VELOCITY_GAIN * qd)
            + model.nonlinear_effects(q, qd)
            + model.damping * qd
            + model.friction * np.tanh(error / FRICTION_WIDTH)
        )

    def _stuck(self, q: np.ndarray, position: np.ndarray, target: np.ndarray, torque: np.ndarray) -> bool:
        """Whether joints have got stuck short of their targets (it locks them).

        Stuck: in the last `stall_steps` (STALL_TIME) `poi` has moved less than STALL_DISTANCE, short of its
        waypoint, and a joint that pushes with its whole torque limit towards a target
        STALL_ERROR away has turned less than STALL_MOTION (friction, a load it cannot lift,
        or a contact holds it).
        """
        self._recent = [*self._recent[-(self.stall_steps - 1) :], (q, position)]
        if len(self._recent) < self.stall_steps or _reached(position, self.waypoints[0]):
            return False
        q_before, position_before = self._recent[0]
        if np.linalg.norm(position - position_before) > STALL_DISTANCE:
            return False
        error = target - q
        saturated = np.abs(torque) >= SATURATED * self.env.robot.torque_limits
        still = np.abs(q - q_before) < STALL_MOTION
        stuck = saturated & (np.sign(torque) == np.sign(error)) & still & (np.abs(error) > STALL_ERROR) & ~self.locked
        if not stuck.any():
            return False
        self.locked |= stuck
        self._recent = []
        return True


def _reached(position: np.ndarray, waypoint: Waypoint) -> bool:
    offset = position - waypoint.position
    if waypoint.kind == "mouth":
        return bool(np.linalg.norm(offset[:2]) < ALIGNED and abs(offset[2]) < ALIGNED_HEIGHT)
    return bool(np.linalg.norm(offset) < REACHED[waypoint.kind])


def _path(corners: list[np.ndarray], spacing: float) -> list[np.ndarray]:
    """Points along the polyline through `corners`, at most `spacing` apart (corners included)."""
    points = [corners[0]]
    for a, b in zip(corners, corners[1:]):
        count = max(1, int(np.ceil(np.linalg.norm(b - a) / spacing)))
        points += [a + (b - a) * k / count for k in range(1, count + 1)]
    return points
