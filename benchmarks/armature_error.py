"""How far the armature emulation is from a true rotor inertia, on robots of the bank.

PyBullet has no joint armature. hcp-bench adds each armature I_a to the child link's inertia as
a massless thin disc (I_a/2, I_a/2, I_a) about the joint axis. A true armature adds I_a to the
joint's own diagonal entry of the mass matrix only. The disc adds exactly I_a there too, but it
also turns with every joint closer to the base, so it adds up to I_a to their entries as well.
This script measures the difference with Pinocchio, which models armature exactly:

    python benchmarks/armature_error.py [--robots 50] [--configurations 20]

It prints, over random configurations of bank robots of each type, the median and largest
relative error of the mass matrix (Frobenius norm) and of its diagonal entries.
"""

from __future__ import annotations

import argparse

import numpy as np
import pinocchio

from hcp_bench.robots import render_urdf
from hcp_bench.robots.bank import load_bank


def _symmetric(upper: np.ndarray) -> np.ndarray:
    return np.triu(upper) + np.triu(upper, 1).T  # pinocchio.crba fills the upper triangle


def mass_matrices(spec, q_samples):
    """(emulated, true) mass matrices at each configuration."""
    emulated = pinocchio.buildModelFromXML(render_urdf(spec))
    true = pinocchio.buildModelFromXML(render_urdf(spec, armature=False))
    armature = np.r_[np.zeros(true.nv - spec.dof), np.asarray(spec.armature)]
    for q in q_samples:
        yield (
            _symmetric(pinocchio.crba(emulated, emulated.createData(), q)),
            _symmetric(pinocchio.crba(true, true.createData(), q)) + np.diag(armature),
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", type=int, default=50)
    parser.add_argument("--configurations", type=int, default=20)
    args = parser.parse_args()
    bank = load_bank()
    rng = np.random.default_rng(0)
    print(f"{'type':10s} {'matrix: median':>15s} {'max':>7s} {'diagonal: median':>17s} {'max':>7s}")
    for kind in ("A", "E", "I", "J", "fetch_like", "hopper"):
        matrix_errors, diagonal_errors = [], []
        for spec in bank.group(f"{kind}/test")[: args.robots]:
            offset = 3 if spec.family == "hopper" else 0
            samples = rng.uniform(-1.5, 1.5, (args.configurations, spec.dof + offset))
            for emulated, true in mass_matrices(spec, samples):
                matrix_errors.append(np.linalg.norm(emulated - true) / np.linalg.norm(true))
                diagonal_errors.extend(np.abs(np.diag(emulated - true) / np.diag(true))[offset:])
        print(
            f"{kind:10s} {np.median(matrix_errors):15.3f} {np.max(matrix_errors):7.3f} "
            f"{np.median(diagonal_errors):17.3f} {np.max(diagonal_errors):7.3f}"
        )


if __name__ == "__main__":
    main()
