"""Observation layouts of the task environments.

- ``challenge``: exactly :meth:`arena.world.AirHockeyWorld.observe` (reference layout; 12 planar, 20 iiwa, 23 with the
  hit opponent), as float64. The Gymnasium space uses the declared puck bounds and generous joint bounds; the
  returned vector is clipped into it (only a pathological state is changed; ``env.unwrapped.last_raw_observation``
  keeps the unclipped one).
- ``learning`` (thesis §5.1.2, joint-centric): [puck x, y, puck vx, vy, q, dq, EE x, y, z, EE vx, vy, vz,
  collision flag], robot frame, each scaled to [-1, 1] by the fixed ranges below and clipped; float32. With
  ``puck_relative`` the puck's position relative to the EE (x, y, scaled by :data:`RELATIVE_HALF`) follows the EE
  velocity; with ``observe_weights`` the task's importance coefficients are appended before the flag (thesis §5.4.4).
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from arena.env_info import observation_bounds
from arena.specs import RobotSpec
from arena.tasks.rewards import EE_SPEED_MAX

#: robot-frame x range of the table (0.536 .. 2.484) with a margin
X_RANGE = (0.5, 2.52)
Y_HALF = 0.56
PUCK_SPEED_MAX = 5.0
EE_Z_HALF = 0.2
#: [m] the puck-minus-EE offset that maps to +-1: finer than the table-wide ranges, where aiming a hit happens
RELATIVE_HALF = 0.5


def challenge_space(spec: RobotSpec, with_opponent: bool) -> gym.spaces.Box:
    """The reference's declared puck bounds, and joint bounds wider than the limits (the measured state may
    overshoot)."""
    q_lim = spec.joint_pos_limit + np.array([[-0.5], [0.5]])
    v_lim = 3.0 * spec.joint_vel_limit
    low, high = observation_bounds(q_lim, v_lim, with_opponent)
    low[3:6], high[3:6] = [-100.0, -100.0, -1000.0], [100.0, 100.0, 1000.0]
    return gym.spaces.Box(low, high, dtype=np.float64)


class LearningLayout:
    """Builds the scaled learning observation from the challenge observation and the EE state."""

    def __init__(self, spec: RobotSpec, n_weights: int = 0, puck_relative: bool = False) -> None:
        n = spec.n_joints
        h = spec.ee_desired_height
        lo = [X_RANGE[0], -Y_HALF, -PUCK_SPEED_MAX, -PUCK_SPEED_MAX, *spec.joint_pos_limit[0],
              *spec.joint_vel_limit[0], X_RANGE[0], -Y_HALF, h - EE_Z_HALF, *([-EE_SPEED_MAX] * 3)]
        hi = [X_RANGE[1], Y_HALF, PUCK_SPEED_MAX, PUCK_SPEED_MAX, *spec.joint_pos_limit[1],
              *spec.joint_vel_limit[1], X_RANGE[1], Y_HALF, h + EE_Z_HALF, *([EE_SPEED_MAX] * 3)]
        if puck_relative:
            lo += [-RELATIVE_HALF, -RELATIVE_HALF]
            hi += [RELATIVE_HALF, RELATIVE_HALF]
        self.puck_relative = bool(puck_relative)
        self.low, self.high = np.array(lo), np.array(hi)
        self.n = n
        self.n_weights = n_weights
        self.size = len(lo) + n_weights + 1
        self.space = gym.spaces.Box(-1.0, 1.0, shape=(self.size,), dtype=np.float32)

    def contact(self, vector: np.ndarray) -> bool:
        """The contact flag of a vector :meth:`build` returned (anything appended after it, such as a command
        observation, is ignored): the puck touches the mallet."""
        return bool(vector[self.size - 1] > 0.5)

    def build(self, challenge_obs: np.ndarray, ee_robot: np.ndarray, ee_velocity_robot: np.ndarray,
              contact: bool, weights: np.ndarray | None = None) -> np.ndarray:
        n = self.n
        parts = [challenge_obs[0:2], challenge_obs[3:5], challenge_obs[6:6 + 2 * n], ee_robot, ee_velocity_robot]
        if self.puck_relative:
            parts.append(challenge_obs[0:2] - ee_robot[:2])
        raw = np.concatenate(parts)
        scaled = 2.0 * (raw - self.low) / (self.high - self.low) - 1.0
        parts = [np.clip(scaled, -1.0, 1.0)]
        if self.n_weights:
            parts.append(np.clip(weights if weights is not None else np.zeros(self.n_weights), -1.0, 1.0))
        parts.append([1.0 if contact else 0.0])
        return np.concatenate(parts).astype(np.float32)
