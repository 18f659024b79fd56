"""Reacher: bring the end effector (`poi` of the gripper) to a goal (SEED B.1, reference 2).

The start is an end-effector position drawn from START_BOX and reached by inverse kinematics
for the robot (a point the robot cannot reach is drawn again); the goal is drawn from
GOAL_BOX, each axis independently (the authors drew one scalar for all three).
"""

from __future__ import annotations

import numpy as np

from hcp_bench.definition import GOAL_BOX, START_BOX
from hcp_bench.envs.goal_env import GoalEnv
from hcp_bench.sim.render import Camera
from hcp_bench.sim.robot_model import RobotModel

START_DRAWS = 20


class ReacherEnv(GoalEnv):
    task = "reacher"
    default_split = "reacher-E"
    tool = "gripper"

    def _start_configuration(self, model: RobotModel) -> np.ndarray:
        for _ in range(START_DRAWS):
            q = model.inverse_kinematics(self.np_random.uniform(*START_BOX), self.np_random)
            if q is not None:
                return q
        raise RuntimeError(f"robot {model.spec.robot_id} reaches none of {START_DRAWS} start points")

    def _sample_goal(self) -> np.ndarray:
        return self.np_random.uniform(*GOAL_BOX)

    def _camera(self) -> Camera:
        """The arm and the whole goal box."""
        return (0.35, 0.0, 0.25), 1.35, 40.0, -22.0
