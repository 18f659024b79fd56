"""The oracle's time per control step, against the env's own step on the same episodes.

    python benchmarks/oracle_speed.py [--task peg-fixed] [--pool test:A] [--robots 5]

Runs the oracle (`hcp_bench.control.OracleController`) on the first robots of a test pool,
one evaluation episode each, and times its `act` (planning, inverse kinematics, computed
torque) apart from `env.step` (ten PyBullet steps with the friction motors, the observation
and the reward): the ratio says how much the controller adds to the simulation, whatever the
machine's speed. Inverse kinematics is timed within `act`. The oracle's reference rows take
1000 episodes per test pool, so this is what decides their cost.
"""

from __future__ import annotations

import argparse
import time

from hcp_bench.algorithms import get_algorithm
from hcp_bench.robots.splits import load_split
from hcp_bench.runner.evaluation import evaluation_env
from hcp_bench.sim.robot_model import RobotModel

SPLITS = {"reacher": "reacher-E", "peg-fixed": "peg-fixed-E", "peg-random": "peg-random-E"}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--task", choices=list(SPLITS), default="peg-fixed")
    parser.add_argument("--pool", default="test:A")
    parser.add_argument("--robots", type=int, default=5)
    args = parser.parse_args()
    split = SPLITS[args.task]
    oracle_class = get_algorithm("oracle")
    env = evaluation_env(oracle_class, split, args.pool, args.task)
    agent = oracle_class(oracle_class.preset("paper"), lambda index=0: env).agent(env)

    ik_seconds = 0.0
    solve = RobotModel.inverse_kinematics

    def timed_solve(*arguments, **options):
        nonlocal ik_seconds
        start = time.perf_counter()
        try:
            return solve(*arguments, **options)
        finally:
            ik_seconds += time.perf_counter() - start

    RobotModel.inverse_kinematics = timed_solve
    act_seconds = step_seconds = 0.0
    steps = solved = 0
    robots = [spec.robot_id for spec in load_split(split).robots(args.pool)[: args.robots]]
    for seed, robot_id in enumerate(robots):
        observation, info = env.reset(seed=seed, options={"robot": robot_id})
        finished = False
        while not finished:
            start = time.perf_counter()
            action = agent.act(observation)
            middle = time.perf_counter()
            observation, _, terminated, truncated, info = env.step(action)
            act_seconds, step_seconds = act_seconds + middle - start, step_seconds + time.perf_counter() - middle
            steps, finished = steps + 1, terminated or truncated
        solved += bool(info["is_success"])
    env.close()
    print(f"{args.task} {args.pool}: {len(robots)} episodes, {steps} steps, {solved} solved")
    print(f"  env.step      {1e3 * step_seconds / steps:7.2f} ms per step")
    print(f"  oracle act    {1e3 * act_seconds / steps:7.2f} ms per step ({act_seconds / step_seconds:.2f}x env.step)")
    print(f"    of which IK {1e3 * ik_seconds / steps:7.2f} ms per step ({ik_seconds / act_seconds:.0%} of act)")


if __name__ == "__main__":
    main()
