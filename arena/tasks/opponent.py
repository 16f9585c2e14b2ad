"""The scripted moving opponent of the 7-DoF hit task (challenge spec §2).

Robot 2's end-effector follows x = 0.65 + 0.05 sin 2t, y = 0.16 cos t at height 0.1645 in its own frame, with t
advancing 0.06 rad per step. Joint targets come from damped-least-squares inverse kinematics on the position,
warm-started from the previous solution (a few iterations per step); the velocity is the finite difference
(rate-limited to 90 % of the velocity limits). The command is sent as an order-3 (2, n) [q; dq] segment.
"""

from __future__ import annotations

import numpy as np

from arena.kinematics import RobotModel
from arena.specs import CONTROL_DT


class ScriptedHitOpponent:
    """Computes robot 2's command each step; :meth:`reset` restarts the trajectory at t = 0 from q0."""

    T_STEP = 0.06
    DAMPING = 0.05
    ITERATIONS = 3

    def __init__(self, kind: str = "iiwa14") -> None:
        self.kin = RobotModel(kind, gravity=False)
        self.spec = self.kin.spec
        self.height = self.spec.ee_desired_height
        lim = self.spec.joint_pos_limit
        # keep the IK inside the constraint band (0.95 of the limits) so the target itself is admissible
        self._q_low, self._q_high = 0.9 * lim[0], 0.9 * lim[1]
        self._dq_max = 0.9 * self.spec.joint_vel_limit[1]
        self.reset()

    def reset(self) -> None:
        self.t = 0.0
        self.q = self.spec.q0.copy()

    def target(self, t: float) -> np.ndarray:
        """The EE target in the robot-2 frame at trajectory time t."""
        return np.array([0.65 + 0.05 * np.sin(2.0 * t), 0.16 * np.cos(t), self.height])

    def solve(self, x_des: np.ndarray, q_start: np.ndarray) -> np.ndarray:
        """A few damped-least-squares steps toward the EE position x_des, from q_start."""
        q = q_start.copy()
        lam2 = self.DAMPING**2
        for _ in range(self.ITERATIONS):
            self.kin.set_state(q)
            err = x_des - self.kin.ee_position()
            if float(err @ err) < 1e-10:
                break
            J = self.kin.jacobian()[:, : self.spec.n_joints]
            dq = J.T @ np.linalg.solve(J @ J.T + lam2 * np.eye(3), err)
            q = np.clip(q + dq, self._q_low, self._q_high)
        return q

    def command(self) -> np.ndarray:
        """Advance t by one step and return the (2, n) order-3 command."""
        self.t += self.T_STEP
        q_new = self.solve(self.target(self.t), self.q)
        # rate-limit the joint target to 90 % of the velocity limits: the first targets after a reset are up to
        # 0.16 m away from q0's EE, and a raw finite difference there would command several times the limits
        step = np.clip(q_new - self.q, -self._dq_max * CONTROL_DT, self._dq_max * CONTROL_DT)
        q_new = self.q + step
        dq = step / CONTROL_DT
        self.q = q_new
        return np.stack([q_new, dq])
