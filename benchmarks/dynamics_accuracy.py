"""Joint accelerations under `LoadedRobot.step` against the rigid-body model, per robot type.

    python benchmarks/dynamics_accuracy.py [--robots 6] [--states 5]
        [--solver-iterations N] [--joint-constraint-iterations N]

The measurement of issue 10 (`hcp_bench.sim.fidelity`): test robots of types A, E, I, J,
fetch_like and hopper, random moving states, one 2 ms step under random torques, against
Pinocchio's ABA with armature, damping and sliding friction. Two cases: without friction (damping 0.01) and
with the robots' real friction and damping. It prints the median, p90 and largest relative
error per type and over all robots.
"""

from __future__ import annotations

import argparse

import numpy as np

from hcp_bench.robots.bank import load_bank
from hcp_bench.sim import PhysicsSettings
from hcp_bench.sim.fidelity import acceleration_errors, summary, without_friction

TYPES = ("A", "E", "I", "J", "fetch_like", "hopper")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", type=int, default=6, help="test robots per type")
    parser.add_argument("--states", type=int, default=5, help="random states per robot")
    defaults = PhysicsSettings()
    parser.add_argument("--solver-iterations", type=int, default=defaults.solver_iterations)
    parser.add_argument("--joint-constraint-iterations", type=int, default=defaults.joint_constraint_iterations)
    args = parser.parse_args()
    settings = PhysicsSettings(
        solver_iterations=args.solver_iterations, joint_constraint_iterations=args.joint_constraint_iterations
    )
    bank = load_bank()
    print(
        f"solver iterations {settings.solver_iterations} x {settings.joint_constraint_iterations} over the "
        "joint constraints; relative error of the joint accelerations"
    )
    print(f"{'case':28s} {'type':10s} {'samples':>7s} {'median':>7s} {'p90':>7s} {'max':>7s}")
    for case, transform in (("without friction", without_friction), ("real friction and damping", None)):
        everything = []
        for kind in TYPES:
            specs = bank.group(f"{kind}/test")[: args.robots]
            specs = [transform(spec) for spec in specs] if transform else list(specs)
            errors = acceleration_errors(specs, states=args.states, settings=settings)
            everything.append(errors)
            _row(case, kind, errors)
        _row(case, "all", np.concatenate(everything))


def _row(case: str, kind: str, errors: np.ndarray) -> None:
    figures = summary(errors)
    print(
        f"{case:28s} {kind:10s} {figures['samples']:7d} {figures['median']:7.4f} "
        f"{figures['p90']:7.4f} {figures['max']:7.4f}"
    )


if __name__ == "__main__":
    main()
