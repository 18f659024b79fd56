"""Learning on one robot, measured as training goes on.

    python benchmarks/learning_single_robot.py --algo ddpg-her --preset cpu --episodes 3000 \
        [--seed 0] [--eval-every 100] [--set actor_lr=1e-4 --set critic_lr=1e-4] [--out runs/single-robot]
    python benchmarks/learning_single_robot.py --task hopper --algo ppo --preset cpu --steps 1000000 \
        [--eval-every 49152]

`--task reacher` (the default) trains on issue 11's calibration robot: type I with nominal
lengths, damping 1, friction 0.3, armature 0.1 and mass scale 1 on every joint; every
`--eval-every` episodes the deterministic policy runs 20 fixed goals (resets seeded 0..19,
evaluation mode: an episode ends at its first success): the row's `score` is the success rate
and `distance` the mean final distance. `--task hopper` trains on the nominal hopper (nominal
lengths, damping 0.01, friction 0, armature 0.1, mass scale 1: no friction to stand on) with
a budget in env steps; every `--eval-every` steps 10 deterministic episodes (seeds 0..9, up
to 1000 steps): `score` is the mean return, `distance` the mean distance travelled (m).

Each row of `curve.csv` holds episodes, env steps, score, distance and wall time. A checkpoint
is written with each row, so an interrupted run resumes where it stopped when started again
with the same arguments. `--set FIELD=VALUE` overrides fields of the preset (the run
directory's name says which).
"""

from __future__ import annotations

import argparse
import csv
import time
from pathlib import Path

import gymnasium
import numpy as np

import hcp_bench  # noqa: F401  (registers the env ids)
from hcp_bench.algorithms import Budget, get_algorithm
from hcp_bench.algorithms.config import with_overrides
from hcp_bench.robots.ranges import MANIPULATOR_NOMINAL_LENGTHS
from hcp_bench.robots.sampling import uniform_robot
from hcp_bench.robots.spec import RobotSpec
from hcp_bench.wrappers import HardwareObservation

GOALS = 20
HOPPER_EPISODES = 10


def calibration_robot() -> RobotSpec:
    return uniform_robot(
        "I", "I-calibration", damping=1.0, friction=0.3, armature=0.1, lengths=dict(MANIPULATOR_NOMINAL_LENGTHS)
    )


def nominal_hopper() -> RobotSpec:
    return uniform_robot("hopper", "hopper-nominal", damping=0.01, friction=0.0, armature=0.1)


def env_factory(algorithm_class, task: str, mode: str = "train"):
    def make(index: int = 0):
        if task == "hopper":
            env = gymnasium.make("hcp_bench/Hopper-v0", robot=nominal_hopper())
        else:
            env = gymnasium.make("hcp_bench/Reacher-v0", robot=calibration_robot(), mode=mode)
        return HardwareObservation(env, algorithm_class.hardware) if algorithm_class.hardware else env

    return make


def _episode(agent, env, seed: int) -> tuple[float, dict]:
    observation, info = env.reset(seed=seed)
    total, done = 0.0, False
    start = info.get("x_position", 0.0)
    while not done:
        observation, reward, terminated, truncated, info = env.step(agent.act(observation))
        total, done = total + float(reward), terminated or truncated
    info["travelled"] = info.get("x_position", 0.0) - start
    return total, info


def evaluate(agent, env, task: str) -> tuple[float, float]:
    """Reacher: the success rate and mean final distance over the GOALS fixed goals.
    Hopper: the mean return and mean distance travelled over HOPPER_EPISODES episodes."""
    if task == "hopper":
        results = [_episode(agent, env, seed) for seed in range(HOPPER_EPISODES)]
        return float(np.mean([r for r, _ in results])), float(np.mean([i["travelled"] for _, i in results]))
    infos = [_episode(agent, env, seed)[1] for seed in range(GOALS)]
    return float(np.mean([i["is_success"] for i in infos])), float(np.mean([i["distance"] for i in infos]))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--task", choices=("reacher", "hopper"), default="reacher")
    parser.add_argument("--algo", default="ddpg-her")
    parser.add_argument("--preset", default="cpu")
    parser.add_argument("--episodes", type=int, default=3000, help="the reacher's budget")
    parser.add_argument("--steps", type=int, default=1_000_000, help="the hopper's budget")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--eval-every", type=int, help="episodes (reacher, 100) or steps (hopper, 49152)")
    parser.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE")
    parser.add_argument("--out", default="runs/single-robot")
    args = parser.parse_args()
    algorithm_class = get_algorithm(args.algo)
    config = with_overrides(algorithm_class.preset(args.preset), args.set)
    hopper = args.task == "hopper"
    every = args.eval_every or (49_152 if hopper else 100)
    prefix = ["hopper"] if hopper else []
    label = "-".join([*prefix, args.algo, args.preset, *[s.replace("=", "") for s in args.set], f"seed{args.seed}"])
    directory = Path(args.out) / label
    directory.mkdir(parents=True, exist_ok=True)
    checkpoint, curve = directory / "checkpoint.pt", directory / "curve.csv"
    factory = env_factory(algorithm_class, args.task)
    if checkpoint.exists():
        algorithm = algorithm_class.load(checkpoint, factory)
        print(f"resuming {label} at episode {algorithm.episodes}", flush=True)
    else:
        algorithm = algorithm_class(config, factory, seed=args.seed)
        with curve.open("w", newline="") as stream:
            csv.writer(stream).writerow(["episodes", "steps", "score", "distance", "wall_seconds"])
    evaluation_env = env_factory(algorithm_class, args.task, mode="eval")()
    with curve.open() as stream:
        rows = list(csv.DictReader(stream))
    started = time.perf_counter() - (float(rows[-1]["wall_seconds"]) if rows else 0.0)  # wall time across resumes

    def remaining() -> int:
        return args.steps - algorithm.steps if hopper else args.episodes - algorithm.episodes

    while remaining() > 0:
        chunk = min(every, remaining())
        algorithm.train(Budget(steps=chunk) if hopper else Budget(episodes=chunk))
        score, distance = evaluate(algorithm.agent(evaluation_env), evaluation_env, args.task)
        algorithm.save(checkpoint)
        wall = time.perf_counter() - started
        with curve.open("a", newline="") as stream:
            row = [algorithm.episodes, algorithm.steps, f"{score:.4g}", f"{distance:.4f}", f"{wall:.0f}"]
            csv.writer(stream).writerow(row)
        print(
            f"{label} episode {algorithm.episodes} step {algorithm.steps}: {score:.4g}, {distance:.3f} m, {wall:.0f} s",
            flush=True,
        )
    if hasattr(algorithm, "close"):
        algorithm.close()


if __name__ == "__main__":
    main()
