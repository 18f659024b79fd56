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


def register_envs() -> None:
    for env_id, (entry_point, steps) in ENV_IDS.items():
        if env_id not in gymnasium.registry:
            gymnasium.register(id=env_id, entry_point=entry_point, max_episode_steps=steps)
