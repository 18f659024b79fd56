"""What sparing the critic's biases from weight decay costs the gradient step.

    python benchmarks/decay_groups_speed.py [--rounds 8] [--steps 100]

`paper` spares them (`decay_biases=False`, as the authors' `add_weight_decay`), which makes the
critic's Adam two parameter groups and two fused calls; `cpu` decays them, one group. This
times `paper`'s gradient step both ways at `train_speed.py`'s sizes (batch 128, 128-256-256,
the HCP-E input with the achieved goal), one torch thread, the two taking turns `--rounds`
times, and prints each one's best and median and the ratio.
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import time

import torch
from train_speed import reacher  # beside this script

from hcp_bench.algorithms import Budget, get_algorithm


def step_timer(decay_biases: bool, steps: int):
    """A function timing `steps` gradient steps of `paper`'s `hcp-e` (ms a step)."""
    hcp_e = get_algorithm("hcp-e")
    config = dataclasses.replace(
        hcp_e.preset("paper"), gradient_steps=0, achieved_goal_input=True, decay_biases=decay_biases
    )
    algorithm = hcp_e(config, reacher, seed=0)
    algorithm.train(Budget(episodes=2))  # fills the replay
    for _ in range(20):
        algorithm._gradient_step()

    def timed() -> float:
        started = time.perf_counter()
        for _ in range(steps):
            algorithm._gradient_step()
        return (time.perf_counter() - started) / steps * 1e3

    return timed


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=8)
    parser.add_argument("--steps", type=int, default=100)
    args = parser.parse_args()
    torch.set_num_threads(1)
    timers = {
        "two groups (paper: biases spared)": step_timer(False, args.steps),
        "one group": step_timer(True, args.steps),
    }
    times = {name: [] for name in timers}
    for _ in range(args.rounds):
        for name, timer in timers.items():
            times[name].append(timer())
    for name, values in times.items():
        print(f"{name}: best {min(values):.2f} ms, median {statistics.median(values):.2f} ms")
    (two, one), median = times.values(), statistics.median
    print(f"two groups / one: best {min(two) / min(one):.3f}, median {median(two) / median(one):.3f}")


if __name__ == "__main__":
    main()
