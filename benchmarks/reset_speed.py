"""What loading a new robot at reset costs, against the episode it starts.

    python benchmarks/reset_speed.py [--robots 20] [--pool test:E] [--split reacher-E]

Every reset of a training or test env loads a new robot: xacro renders its URDF (twice: with
the armature rotors for PyBullet, without them for the Pinocchio model that sizes the
friction motors), PyBullet loads it and the motors are set up. This script times the resets
of `--robots` robots of a pool three ways in one process: with the disk cache of rendered
text off, with it cold (rendering and storing), and warm (read back, as a later process or a
second algorithm on the same pool finds it); and a 200-step zero-action reacher episode on
the same robots, the reference. The ratios do not depend on the machine.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time

import numpy as np

from hcp_bench.envs.tasks import UNCHECKED, get_task
from hcp_bench.robots import urdf
from hcp_bench.robots.splits import load_split


def reset_seconds(env, robots) -> float:
    """Mean seconds per reset that switches to each of `robots` (the in-memory cache emptied first)."""
    urdf._render.cache_clear()
    start = time.perf_counter()
    for j, robot in enumerate(robots):
        env.reset(seed=j, options={"robot": robot})
    return (time.perf_counter() - start) / len(robots)


def episode_seconds(env, robots) -> float:
    """Mean seconds per 200-step zero-action episode on `robots` (resets not counted)."""
    total = 0.0
    action = np.zeros(env.action_space.shape, dtype=np.float32)
    for j, robot in enumerate(robots):
        env.reset(seed=j, options={"robot": robot})
        start = time.perf_counter()
        done = False
        while not done:
            _, _, terminated, truncated, _ = env.step(action)
            done = terminated or truncated
        total += time.perf_counter() - start
    return total / len(robots)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", type=int, default=20)
    parser.add_argument("--pool", default="test:E")
    parser.add_argument("--split", default="reacher-E")
    args = parser.parse_args()
    robots = [spec.robot_id for spec in load_split(args.split).robots(args.pool)[: args.robots]]
    env = get_task("reacher").make(split=args.split, pool=args.pool, mode="eval", **UNCHECKED)
    with tempfile.TemporaryDirectory() as cache:
        os.environ["HCP_BENCH_CACHE"] = "off"
        off = reset_seconds(env, robots)
        os.environ["HCP_BENCH_CACHE"] = cache
        cold = reset_seconds(env, robots)
        warm = reset_seconds(env, robots)
        episode = episode_seconds(env, robots)
    env.close()
    print(f"{len(robots)} robots of {args.split} {args.pool}; a 200-step zero-action episode: {episode:.3f} s")
    for name, seconds in (("cache off", off), ("cache cold", cold), ("cache warm", warm)):
        print(f"reset, {name:10s} {seconds:.3f} s = {seconds / episode:5.2f} episodes")
    print(f"episode + reset, warm against off: {(episode + warm) / (episode + off):.2f}")


if __name__ == "__main__":
    main()
