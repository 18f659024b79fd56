"""Success rate of the oracle on a bank group: `python -m hcp_bench.control.evaluate`."""

from __future__ import annotations

import argparse
from collections.abc import Iterator

from hcp_bench.control.oracle import OracleController
from hcp_bench.envs.tasks import get_task, manipulator_tasks
from hcp_bench.robots.bank import load_bank

HUNDRED = 100


def oracle_success(task: str, robot_type: str, robots: int = 100, group: str = "test") -> float:
    """Fraction of the first `robots` robots of `TYPE/group` that the oracle solves (one episode each)."""
    specs = load_bank().group(f"{robot_type}/{group}")[:robots]
    return oracle_solved(task, specs) / len(specs)


def oracle_solved(task: str, specs: list) -> int:
    """How many of `specs` the oracle solves, one episode each (episode k seeded with k)."""
    return sum(oracle_outcomes(task, specs))


def oracle_outcomes(task: str, specs: list) -> Iterator[bool]:
    """Whether the oracle solves each of `specs`, one episode each (episode k seeded with k)."""
    if task not in manipulator_tasks():
        raise ValueError(f"task: the oracle controls {list(manipulator_tasks())}, not {task!r}")
    env = get_task(task).make(robot=specs[0], mode="eval")
    oracle = OracleController(env)
    try:
        for seed, spec in enumerate(specs):
            observation, info = env.reset(seed=seed, options={"robot": spec})
            terminated = truncated = False
            while not (terminated or truncated):
                observation, _, terminated, truncated, info = env.step(oracle.act(observation))
            yield bool(info["is_success"])
    finally:
        env.close()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--task", choices=list(manipulator_tasks()), default="reacher")
    parser.add_argument("--types", default="A,B,C,D,E,F,G,H,I,J,fetch_like")
    parser.add_argument("--robots", type=int, default=100)
    args = parser.parse_args()
    for robot_type in args.types.split(","):
        specs = load_bank().group(f"{robot_type}/test")[: args.robots]
        solved = 0
        for index, success in enumerate(oracle_outcomes(args.task, specs), start=1):
            solved += success
            if len(specs) > HUNDRED and index % HUNDRED == 0:  # progress on long runs, per hundred
                print(f"  robots 0-{index - 1}: {solved} solved", flush=True)
        count = len(specs)
        print(f"{args.task} {robot_type}: {100 * solved / count:.1f} % ({solved} of {count} test robots)", flush=True)


if __name__ == "__main__":
    main()
