"""How a robot is simulated: PyBullet's integration and the control period derived from it.

One object owns the 2 ms simulation step; whoever needs the control period (the envs, the
oracle's gains and stall times, a policy's clock) reads `control_period` from it instead of
assuming 50 Hz.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True, kw_only=True)
class PhysicsSettings:
    """PyBullet's integration, and how many simulation steps make one control step."""

    time_step: float = 0.002
    """Seconds per `stepSimulation`."""
    substeps: int = 10
    """Simulation steps per control (env) step: 10 x 2 ms is 50 Hz, the manipulators' rate."""
    solver_iterations: int = 30
    """PyBullet's `numSolverIterations`: sweeps over all constraints, contacts included."""
    joint_constraint_iterations: int = 4
    """PyBullet's `numNonContactInnerIterations`: sweeps over the joint constraints (friction
    motors, armature gears, limits) within each of those. The gears need many sweeps to hand
    momentum between light links and heavy rotors; contacts do not, so they get fewer
    (`docs/decisions.md#friction-motor`)."""

    def __post_init__(self) -> None:
        if not self.time_step > 0:
            raise ValueError(f"time_step: expected seconds > 0, got {self.time_step!r}")
        for name in ("substeps", "solver_iterations", "joint_constraint_iterations"):
            value = getattr(self, name)
            if not isinstance(value, int) or value < 1:
                raise ValueError(f"{name}: expected an integer >= 1, got {value!r}")

    @property
    def control_period(self) -> float:
        """Seconds per control step: `time_step * substeps`."""
        return self.time_step * self.substeps
