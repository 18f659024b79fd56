"""Success rate of the oracle on a bank group: `python -m hcp_bench.control.evaluate`."""

from __future__ import annotations

import argparse

import gymnasium

from hcp_bench.control.oracle import OracleController
from hcp_bench.robots.bank import load_bank

TASK_ENVS = {
    "reacher": ("hcp_bench/Reacher-v0", {}),
    "peg-fixed": ("hcp_bench/PegInsertion-v0", {"hole": "fixed"}),
    "peg-random": ("hcp_bench/PegInsertion-v0", {"hole": "random"}),
}


def oracle_success(task: str, robot_type: str, robots: int = 100, group: str = "test") -> float:
    """Fraction of the first `robots` robots of `TYPE/group` that the oracle solves (one episode each)."""
    import hcp_bench  # noqa: F401  (registers the ids)

    env_id, kwargs = TASK_ENVS[task]
    specs = load_bank().group(f"{robot_type}/{group}")[:robots]
    env = gymnasium.make(env_id, robot=specs[0], mode="eval", **kwargs)
    oracle = OracleController(env)
    successes = 0
    for seed, spec in enumerate(specs):
        observation, info = env.reset(seed=seed, options={"robot": spec})
        terminated = truncated = False
        while not (terminated or truncated):
            observation, _, terminated, truncated, info = env.step(oracle.act(observation))
        successes += bool(info["is_success"])
    env.close()
    return successes / len(specs)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--task", choices=list(TASK_ENVS), default="reacher")
    parser.add_argument("--types", default="A,B,C,D,E,F,G,H,I,J,fetch_like")
    parser.add_argument("--robots", type=int, default=100)
    args = parser.parse_args()
    for robot_type in args.types.split(","):
        rate = oracle_success(args.task, robot_type, args.robots)
        count = len(load_bank().group(f"{robot_type}/test")[: args.robots])
        solved = round(rate * count)
        print(f"{args.task} {robot_type}: {100 * rate:.1f} % ({solved} of {count} test robots)", flush=True)


if __name__ == "__main__":
    main()
