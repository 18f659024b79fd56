"""Gymnasium ids of the hcp-bench envs (registered when `hcp_bench` is imported).

One id per task; the robot is chosen with keyword arguments (`split`, `pool`, `robot`), never
with one id per robot. A change to a task's reward, observation or dynamics is a new version.
"""

from __future__ import annotations

import gymnasium

EPISODE_STEPS = 200
"""Training episode length of the manipulator tasks (SEED B.1)."""
HOPPER_EPISODE_STEPS = 1000
"""Gym's Hopper limit; the paper tests hoppers for 2048 steps (pass max_episode_steps=2048)."""

ENV_IDS = {
    "hcp_bench/Reacher-v0": ("hcp_bench.envs.reacher:ReacherEnv", EPISODE_STEPS),
    "hcp_bench/PegInsertion-v0": ("hcp_bench.envs.peg_insertion:PegInsertionEnv", EPISODE_STEPS),
    "hcp_bench/Hopper-v0": ("hcp_bench.envs.hopper:HopperEnv", HOPPER_EPISODE_STEPS),
}
GOAL_ENV_IDS = ("hcp_bench/Reacher-v0", "hcp_bench/PegInsertion-v0")
"""The tasks with `compute_reward`; `gymnasium.make` wraps them in `ForwardComputeReward`."""


class ForwardComputeReward(gymnasium.Wrapper, gymnasium.utils.RecordConstructorArgs):
    """Offers the goal env's `compute_reward` on the outermost wrapper of `gymnasium.make`.

    Gymnasium >= 1.0 wrappers no longer forward attributes, so the `PassiveEnvChecker`,
    `OrderEnforcing` and `TimeLimit` that `gymnasium.make` adds hide the method from code that
    calls `env.compute_reward` (Stable-Baselines3's `check_env`, for one). Registered as an
    additional wrapper, which `gymnasium.make` applies outside its own.
    """

    def __init__(self, env: gymnasium.Env) -> None:
        gymnasium.utils.RecordConstructorArgs.__init__(self)
        gymnasium.Wrapper.__init__(self, env)

    def compute_reward(self, achieved_goal, desired_goal, info):
        """The wrapped env's reward for these goals, vectorised as the env's own."""
        return self.env.get_wrapper_attr("compute_reward")(achieved_goal, desired_goal, info)


def register_envs() -> None:
    for env_id, (entry_point, steps) in ENV_IDS.items():
        if env_id not in gymnasium.registry:
            wrappers = (ForwardComputeReward.wrapper_spec(),) if env_id in GOAL_ENV_IDS else ()
            gymnasium.register(
                id=env_id, entry_point=entry_point, max_episode_steps=steps, additional_wrappers=wrappers
            )
