"""Control steps per second of each env, against raw PyBullet stepping of the same robot.

    python benchmarks/env_speed.py [--steps 2000]

For each env, the same robot body (with its armature rotors) is stepped in a bare loop that
only applies torques and calls stepSimulation the same number of substeps per control step:
that is the reference. The env's time on top of it (friction motors refreshed every substep,
observation, reward, noise) is the overhead. Both run in this process, one after the other,
on the same robot, so the ratio does not depend on the machine.
"""

from __future__ import annotations

import argparse
import time

import gymnasium
import numpy as np

import hcp_bench  # noqa: F401
from hcp_bench.sim.bullet import pybullet

ENVS = [
    ("hcp_bench/Reacher-v0", {}, "I-test-0000"),
    ("hcp_bench/PegInsertion-v0", {"hole": "fixed"}, "I-test-0000"),
    ("hcp_bench/Hopper-v0", {}, "hopper-test-0000"),
]


def raw_steps_per_second(env, steps: int, actions: np.ndarray) -> float:
    robot, substeps = env.robot, env.physics.substeps
    client, body, joints = env.client_id, robot.body_id, list(robot.joint_indices)
    start = time.perf_counter()
    for action in actions[:steps]:
        torques = (action[: robot.dof] * robot.torque_limits).tolist()
        for _ in range(substeps):
            pybullet.setJointMotorControlArray(
                body, joints, pybullet.TORQUE_CONTROL, forces=torques, physicsClientId=client
            )
            pybullet.stepSimulation(physicsClientId=client)
    return steps / (time.perf_counter() - start)


def env_steps_per_second(env, steps: int, actions: np.ndarray) -> float:
    start = time.perf_counter()
    for action in actions[:steps]:
        env.step(action)
    return steps / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=2000)
    args = parser.parse_args()
    print(f"{'env':28s} {'env steps/s':>12s} {'raw steps/s':>12s} {'overhead':>9s}")
    for env_id, kwargs, robot in ENVS:
        env = gymnasium.make(env_id, robot=robot, **kwargs).unwrapped
        rng = np.random.default_rng(0)
        # 30 % of the torque range: the arm moves without flailing, so both loops see alike contacts
        actions = 0.3 * rng.uniform(-1, 1, (args.steps,) + env.action_space.shape).astype(np.float32)
        results = {"env": [], "raw": []}
        for _ in range(3):  # alternate, keep the best of three of each
            env.reset(seed=0)
            results["raw"].append(raw_steps_per_second(env, args.steps, actions))
            env.reset(seed=0)
            results["env"].append(env_steps_per_second(env, args.steps, actions))
        env_rate, raw_rate = max(results["env"]), max(results["raw"])
        print(f"{env_id:28s} {env_rate:12.0f} {raw_rate:12.0f} {raw_rate / env_rate - 1:9.0%}")
        env.close()


if __name__ == "__main__":
    main()
