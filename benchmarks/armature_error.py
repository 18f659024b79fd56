"""How far the armature emulation is from a true rotor inertia, on robots of the bank.

PyBullet has no joint armature. hcp-bench gives each actuated joint a rotor link of inertia
I_a / N^2 (N = ARMATURE_GEAR_RATIO) on the joint's parent, geared N:1 to the joint. Reflected
through the gear it adds exactly I_a to the joint's own diagonal entry of the mass matrix, as
a true armature does; what remains is the rotor's own I_a / N^2, which also turns with the
joints nearer the base. This script measures that residual with Pinocchio (which models
armature exactly), from the geared system's mass matrix G^T M_full G:

    python benchmarks/armature_error.py [--robots 50] [--configurations 20]

It prints, over random configurations of bank robots of each type, the median and largest
relative error of the mass matrix (Frobenius norm) and of its diagonal entries, and the same
for the thin-disc emulation (the armature added to the child link's inertia) for comparison.
"""

from __future__ import annotations

import argparse

import numpy as np
import pinocchio

from hcp_bench.robots import render_urdf
from hcp_bench.robots.bank import load_bank
from hcp_bench.robots.urdf import ARMATURE_GEAR_RATIO
from hcp_bench.sim import pinocchio_model
from hcp_bench.sim.model import mass_matrix


def _geared_mass_matrix(spec, q_chain: np.ndarray) -> np.ndarray:
    """G^T M G for the URDF with rotors, G mapping chain velocities to all velocities."""
    full = pinocchio.buildModelFromXML(render_urdf(spec))
    chain = pinocchio_model(spec)
    q = pinocchio.neutral(full)
    gear = np.zeros((full.nv, chain.nv))
    for j in range(1, chain.njoints):
        name = chain.names[j]
        joint = full.joints[full.getJointId(name)]
        q[joint.idx_q] = q_chain[chain.joints[j].idx_q]
        gear[joint.idx_v, chain.joints[j].idx_v] = 1.0
        rotor_id = full.getJointId(f"{name}_rotor") if full.existJointName(f"{name}_rotor") else None
        if rotor_id is not None:
            rotor = full.joints[rotor_id]
            angle = -ARMATURE_GEAR_RATIO * q[joint.idx_q]
            q[rotor.idx_q : rotor.idx_q + 2] = np.cos(angle), np.sin(angle)
            gear[rotor.idx_v, chain.joints[j].idx_v] = -ARMATURE_GEAR_RATIO
    return gear.T @ mass_matrix(full, q) @ gear


def _disc_mass_matrix(spec, q_chain: np.ndarray) -> np.ndarray:
    """The thin-disc alternative: (I_a/2, I_a/2, I_a) added to each joint's child link."""
    model = pinocchio_model(spec)
    for joint, armature in zip(spec.actuated_joints, spec.armature):
        inertia = model.inertias[model.getJointId(joint)]
        inertia.inertia = inertia.inertia + np.diag([armature / 2, armature / 2, armature])
        model.inertias[model.getJointId(joint)] = inertia
    model.armature = np.zeros(model.nv)
    return mass_matrix(model, q_chain)


def _errors(emulated: np.ndarray, true: np.ndarray, offset: int) -> tuple[float, np.ndarray]:
    matrix = np.linalg.norm(emulated - true) / np.linalg.norm(true)
    return matrix, np.abs(np.diag(emulated - true) / np.diag(true))[offset:]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", type=int, default=50)
    parser.add_argument("--configurations", type=int, default=20)
    args = parser.parse_args()
    bank = load_bank()
    rng = np.random.default_rng(0)
    print(f"relative error of the mass matrix against a true armature (N = {ARMATURE_GEAR_RATIO})")
    header = ("geared rotor: matrix", "diagonal", "thin disc: matrix", "diagonal")
    print(f"{'type':10s} | {header[0]:>20s} {header[1]:>9s} | {header[2]:>17s} {header[3]:>9s}")
    print(f"{'':10s} | {'median / max':>20s} {'max':>9s} | {'median / max':>17s} {'max':>9s}")
    for kind in ("A", "E", "I", "J", "fetch_like", "hopper"):
        rotor, rotor_diagonal, disc, disc_diagonal = [], [], [], []
        for spec in bank.group(f"{kind}/test")[: args.robots]:
            model = pinocchio_model(spec)
            offset = model.nv - spec.dof
            for _ in range(args.configurations):
                q = rng.uniform(-1.5, 1.5, model.nq)
                true = mass_matrix(model, q)
                matrix, diagonal = _errors(_geared_mass_matrix(spec, q), true, offset)
                rotor.append(matrix)
                rotor_diagonal.extend(diagonal)
                matrix, diagonal = _errors(_disc_mass_matrix(spec, q), true, offset)
                disc.append(matrix)
                disc_diagonal.extend(diagonal)
        print(
            f"{kind:10s} | {np.median(rotor):11.5f} / {np.max(rotor):6.4f} {np.max(rotor_diagonal):9.5f} | "
            f"{np.median(disc):8.3f} / {np.max(disc):6.3f} {np.max(disc_diagonal):9.3f}"
        )


if __name__ == "__main__":
    main()
