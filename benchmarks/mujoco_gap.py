"""Joint accelerations of one 2 ms step in MuJoCo (the exported MJCF) against PyBullet and Pinocchio.

    pip install -e '.[mujoco]'
    python benchmarks/mujoco_gap.py [--robots 3] [--states 5]

For `--robots` test robots of each of the types A, E, I, J and fetch_like, from `--states`
random states (|q| <= 0.3, every joint moving at 0.2 <= |qd| <= 0.5 with a random sign) and
random torques within the limits, the joint acceleration of one step, `(qd1 - qd0) / dt`, in:

- Pinocchio: `pinocchio.aba` on `pinocchio_model(spec)` (armature included) with
  `tau - damping * qd - friction * sign(qd)`, the rigid-body model, explicit in damping;
- MuJoCo, `mjcf(spec)` with the torques as the motors' controls and `mj_step`, three ways:
  Euler with `eulerdamp` disabled (explicit damping, the same model as Pinocchio's but for
  the friction); the same with the friction constraint's time constant at its stiffest
  stable value, `solreffriction` = (2 dt, 1) instead of MuJoCo's default (0.02, 1); and
  `implicitfast` as the file says (damping implicit: the acceleration is that of the mass
  matrix plus dt * damping);
- PyBullet: `hcp_bench.sim.load_robot`, `reset_joint_state(q, qd)`, `step(tau, substeps=1)`.

Two cases: friction 0 with damping 0.01, and the robots' own friction and damping. Samples in
which a joint would stop within the step by the rigid-body model (`qd * (qd + qdd * dt) <= 0`)
are left out: friction is set-valued there. MuJoCo's `frictionloss` is a soft constraint
(default solref 0.02 s, solimp 0.9-0.95): where the exact friction would decelerate a joint
harder than the constraint's reference acceleration, MuJoCo applies less than the full
friction, so with its default time constant part of the gap in the second case is MuJoCo's,
not PyBullet's.

It prints the median, 90th percentile and largest relative error `|a - b| / |b|` (vector
norms over the joints) of each comparison.
"""

from __future__ import annotations

import argparse
import dataclasses

import mujoco
import numpy as np
import pinocchio

from hcp_bench.robots.bank import load_bank
from hcp_bench.robots.export import mjcf
from hcp_bench.sim import PhysicsSettings, connect, load_robot, pinocchio_model
from hcp_bench.sim.bullet import pybullet

TYPES = ("A", "E", "I", "J", "fetch_like")
DT = PhysicsSettings().time_step
MUJOCO_EXPLICIT = "MuJoCo Euler, explicit damping"
MUJOCO_STIFF = "MuJoCo Euler, solreffriction 2 dt"
MUJOCO_IMPLICIT = "MuJoCo implicitfast (as written)"
COMPARISONS = (
    (MUJOCO_EXPLICIT, "Pinocchio"),
    (MUJOCO_STIFF, "Pinocchio"),
    (MUJOCO_IMPLICIT, "Pinocchio"),
    ("PyBullet", MUJOCO_EXPLICIT),
    ("PyBullet", MUJOCO_STIFF),
    ("PyBullet", "Pinocchio"),
)


def _cases(spec) -> dict[str, object]:
    return {
        "friction 0, damping 0.01": dataclasses.replace(spec, friction=(0.0,) * spec.dof, damping=(0.01,) * spec.dof),
        "the robots' friction and damping": spec,
    }


def _mujoco_step(model, dofs: list[int], q, qd, tau) -> np.ndarray:
    data = mujoco.MjData(model)
    data.qpos[dofs], data.qvel[dofs], data.ctrl[:] = q, qd, tau
    mujoco.mj_step(model, data)
    return (data.qvel[dofs] - qd) / DT


def _accelerations(spec, states) -> list[dict[str, np.ndarray]]:
    """Per kept state, each simulator's acceleration."""
    text = mjcf(spec, time_step=DT)
    implicit, explicit, stiff = (mujoco.MjModel.from_xml_string(text) for _ in range(3))
    for model in (explicit, stiff):
        model.opt.integrator = mujoco.mjtIntegrator.mjINT_EULER
        model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_EULERDAMP
    stiff.dof_solref[:] = (2 * DT, 1.0)  # the joints' solreffriction
    dofs = [implicit.joint(name).dofadr[0] for name in spec.actuated_joints]
    assert dofs == [implicit.joint(name).qposadr[0] for name in spec.actuated_joints]
    model = pinocchio_model(spec)
    data = model.createData()
    damping, friction = np.asarray(spec.damping), np.asarray(spec.friction)
    client = connect()
    try:
        robot = load_robot(spec, client)
        results = []
        for q, qd, tau in states:
            reference = pinocchio.aba(model, data, q, qd, tau - damping * qd - friction * np.sign(qd))
            if np.any(qd * (qd + reference * DT) <= 0):
                continue
            robot.reset_joint_state(q, qd)
            robot.step(tau, substeps=1)
            results.append(
                {
                    "Pinocchio": reference.copy(),
                    MUJOCO_EXPLICIT: _mujoco_step(explicit, dofs, q, qd, tau),
                    MUJOCO_STIFF: _mujoco_step(stiff, dofs, q, qd, tau),
                    MUJOCO_IMPLICIT: _mujoco_step(implicit, dofs, q, qd, tau),
                    "PyBullet": (robot.joint_state()[1] - qd) / DT,
                }
            )
        return results
    finally:
        pybullet.disconnect(client)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", type=int, default=3, help="test robots per type")
    parser.add_argument("--states", type=int, default=5, help="random states per robot")
    args = parser.parse_args()
    bank = load_bank()
    rng = np.random.default_rng(0)
    errors: dict[str, dict[tuple[str, str], list[float]]] = {}
    counts: dict[str, list[int]] = {}
    for kind in TYPES:
        for spec in bank.group(f"{kind}/test")[: args.robots]:
            limits = np.asarray(spec.torque_limits)
            states = [
                (
                    rng.uniform(-0.3, 0.3, spec.dof),
                    rng.uniform(0.2, 0.5, spec.dof) * rng.choice([-1.0, 1.0], spec.dof),
                    rng.uniform(-limits, limits),
                )
                for _ in range(args.states)
            ]
            for case, case_spec in _cases(spec).items():
                kept = _accelerations(case_spec, states)
                count = counts.setdefault(case, [0, 0])
                count[0], count[1] = count[0] + len(kept), count[1] + len(states)
                for a, b in COMPARISONS:
                    errors.setdefault(case, {}).setdefault((a, b), []).extend(
                        np.linalg.norm(s[a] - s[b]) / np.linalg.norm(s[b]) for s in kept
                    )
    print(f"relative error |a - b| / |b| of one {DT * 1000:g} ms step's joint accelerations, types {', '.join(TYPES)}")
    print(f"({args.robots} test robots per type, {args.states} states each; mujoco {mujoco.__version__})")
    for case, by_comparison in errors.items():
        kept, total = counts[case]
        print(f"\n{case}: {kept} of {total} samples (the others stop a joint within the step)")
        print(f"  {'a':34s} {'b':34s} {'median':>8s} {'p90':>8s} {'max':>8s}")
        for (a, b), values in by_comparison.items():
            if values:
                median, p90, largest = np.median(values), np.percentile(values, 90), np.max(values)
                print(f"  {a:34s} {b:34s} {median:8.3g} {p90:8.3g} {largest:8.3g}")


if __name__ == "__main__":
    main()
