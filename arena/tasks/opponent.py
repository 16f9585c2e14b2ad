"""The scripted moving opponent of the 7-DoF hit task, as the reference framework scripts it (docs/tasks.md).

Robot 2's end-effector follows x = 0.65 + 0.05 sin 2t, y = 0.16 cos t at the desired EE height in its own frame.
The phase starts at t = pi/2, where the curve passes through the home EE position (0.65, 0), and advances 0.06 rad
before each step, so the k-th command (k = 1, 2, ...) targets t = pi/2 + 0.06 k and the motion starts without a jump.
Each step the joint target is the converged position-only inverse kinematics of the EE target, warm-started at the
previous target (q0 at the start); the joint velocity is the finite difference over the 20 ms step. The command is
an interpolation-order -1 (2, n) [q; dq] segment: position and velocity each linear over the step, so the world
runs robot 2 with order -1 (:data:`OPPONENT_INTERPOLATION_ORDER`).
"""

from __future__ import annotations

import math

import numpy as np

from arena.kinematics import RobotModel, inverse_kinematics
from arena.specs import CONTROL_DT

#: the interpolation order of the opponent's commands (the reference's ``opponent_interp_order``)
OPPONENT_INTERPOLATION_ORDER = -1
#: trajectory phase at reset: the curve's point at pi/2 is the home EE position (0.65, 0)
START_PHASE = math.pi / 2
#: phase advance per 20 ms control step (3 rad/s)
PHASE_STEP = 0.06
CENTRE_X = 0.65
X_AMPLITUDE = 0.05
Y_AMPLITUDE = 0.16


def opponent_ee_target(phase: float, height: float) -> np.ndarray:
    """The opponent's EE target (x, y, z) in its own base frame at trajectory phase ``phase``."""
    return np.array([CENTRE_X + X_AMPLITUDE * math.sin(2.0 * phase), Y_AMPLITUDE * math.cos(phase), height])


class ScriptedHitOpponent:
    """Computes robot 2's order -1 command each step; :meth:`reset` restarts the trajectory at t = pi/2 from q0."""

    def __init__(self, kind: str = "iiwa14") -> None:
        self.kin = RobotModel(kind, gravity=False)
        self.spec = self.kin.spec
        self.height = self.spec.ee_desired_height
        self.reset()

    def reset(self) -> None:
        """Back to the start of the trajectory: phase pi/2, joint target q0."""
        self.phase = START_PHASE
        self.q = self.spec.q0.copy()

    def command(self) -> np.ndarray:
        """Advance the phase by one step and return the (2, n) [q; dq] command for interpolation order -1."""
        self.phase += PHASE_STEP
        q_new, converged = inverse_kinematics(self.kin, opponent_ee_target(self.phase, self.height), self.q)
        if not converged:
            # the curve lies well inside the workspace, so this means the model or the curve was changed
            raise RuntimeError(f"opponent IK did not converge at phase {self.phase:.3f}")
        dq = (q_new - self.q) / CONTROL_DT
        self.q = q_new
        return np.stack([q_new, dq])
