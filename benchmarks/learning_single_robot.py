"""Learning on one robot: deterministic success on 20 fixed reacher goals as training goes on.

    python benchmarks/learning_single_robot.py --algo ddpg-her --preset cpu --episodes 3000 \
        [--seed 0] [--eval-every 100] [--set actor_lr=1e-3 --set action_l2=1.0] [--out runs/single-robot]

The robot is issue 11's calibration robot: type I with nominal lengths, damping 1, friction
0.3, armature 0.1 and mass scale 1 on every joint. Every `--eval-every` episodes the
deterministic policy runs the 20 fixed goals (reacher resets seeded 0..19, evaluation mode:
an episode ends at its first success) and a row goes to `curve.csv`: episodes, success,
mean final distance, wall time. A checkpoint is written with each row, so an interrupted run
resumes where it stopped when started again with the same arguments. `--set FIELD=VALUE`
overrides fields of the preset (the run directory's name says which).
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import time
from pathlib import Path

import gymnasium
import numpy as np

import hcp_bench  # noqa: F401  (registers the env ids)
from hcp_bench.algorithms import Budget, get_algorithm
from hcp_bench.robots.ranges import MANIPULATOR_NOMINAL_LENGTHS
from hcp_bench.robots.spec import RobotSpec
from hcp_bench.robots.types import robot_type
from hcp_bench.wrappers import HardwareObservation

GOALS = 20


def calibration_robot() -> RobotSpec:
    kind = robot_type("I")
    return RobotSpec(
        robot_id="I-calibration",
        family="manipulator",
        robot_type="I",
        link_lengths=dict(MANIPULATOR_NOMINAL_LENGTHS),
        damping=(1.0,) * kind.dof,
        friction=(0.3,) * kind.dof,
        armature=(0.1,) * kind.dof,
        mass_scale={link: 1.0 for link in kind.mass_links},
    )


def env_factory(algorithm_class, mode: str = "train"):
    def make(index: int = 0):
        env = gymnasium.make("hcp_bench/Reacher-v0", robot=calibration_robot(), mode=mode)
        return HardwareObservation(env, algorithm_class.hardware) if algorithm_class.hardware else env

    return make


def evaluate(agent, env) -> tuple[float, float]:
    """Deterministic success rate and mean final distance over the GOALS fixed goals."""
    successes, distances = 0, []
    for seed in range(GOALS):
        observation, info = env.reset(seed=seed)
        done = False
        while not done:
            observation, _, terminated, truncated, info = env.step(agent.act(observation))
            done = terminated or truncated
        successes += bool(info["is_success"])
        distances.append(info["distance"])
    return successes / GOALS, float(np.mean(distances))


def _override(config, assignments: list[str]):
    changes = {}
    fields = {field.name: field for field in dataclasses.fields(config)}
    for assignment in assignments:
        name, _, value = assignment.partition("=")
        if name not in fields:
            raise SystemExit(f"--set {assignment}: {type(config).__name__} has no field {name!r}")
        changes[name] = type(getattr(config, name))(value)
    return dataclasses.replace(config, **changes)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--algo", default="ddpg-her")
    parser.add_argument("--preset", default="cpu")
    parser.add_argument("--episodes", type=int, default=3000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--eval-every", type=int, default=100)
    parser.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE")
    parser.add_argument("--out", default="runs/single-robot")
    args = parser.parse_args()
    algorithm_class = get_algorithm(args.algo)
    config = _override(algorithm_class.preset(args.preset), args.set)
    label = "-".join([args.algo, args.preset, *[s.replace("=", "") for s in args.set], f"seed{args.seed}"])
    directory = Path(args.out) / label
    directory.mkdir(parents=True, exist_ok=True)
    checkpoint, curve = directory / "checkpoint.pt", directory / "curve.csv"
    factory = env_factory(algorithm_class)
    if checkpoint.exists():
        algorithm = algorithm_class.load(checkpoint, factory)
        print(f"resuming {label} at episode {algorithm.episodes}", flush=True)
    else:
        algorithm = algorithm_class(config, factory, seed=args.seed)
        with curve.open("w", newline="") as stream:
            csv.writer(stream).writerow(["episodes", "success", "mean_distance", "wall_seconds"])
    evaluation_env = env_factory(algorithm_class, mode="eval")()
    with curve.open() as stream:
        rows = list(csv.DictReader(stream))
    started = time.perf_counter() - (float(rows[-1]["wall_seconds"]) if rows else 0.0)  # wall time across resumes
    while algorithm.episodes < args.episodes:
        algorithm.train(Budget(episodes=min(args.eval_every, args.episodes - algorithm.episodes)))
        success, distance = evaluate(algorithm.agent(evaluation_env), evaluation_env)
        algorithm.save(checkpoint)
        wall = time.perf_counter() - started
        with curve.open("a", newline="") as stream:
            csv.writer(stream).writerow([algorithm.episodes, success, f"{distance:.4f}", f"{wall:.0f}"])
        print(f"{label} episode {algorithm.episodes}: {success:.0%}, {distance:.3f} m, {wall:.0f} s", flush=True)


if __name__ == "__main__":
    main()
