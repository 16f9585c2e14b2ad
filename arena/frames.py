"""The robots' base frames in the world (docs/arena.md, "Frames").

The world origin is the centre of the table surface; robot 1 sits at (-1.51, 0, -0.1), robot 2 at (+1.51, 0, -0.1)
turned by pi about z. Every agent observes in its own base frame.
"""

from __future__ import annotations

import math

import numpy as np

from arena.specs import BASE_X, BASE_Z


def wrap_angle(a: float) -> float:
    """Wrap an angle to [-pi, pi)."""
    return (a + math.pi) % (2 * math.pi) - math.pi


class Frame:
    """A robot's base frame in the world: p_robot = R^T (p_world - origin) with R a rotation about z."""

    def __init__(self, robot_id: int) -> None:
        if robot_id not in (1, 2):
            raise ValueError(f"robot_id must be 1 or 2, got {robot_id}")
        self.robot_id = robot_id
        #: +1 for robot 1 (identity rotation), -1 for robot 2 (turned by pi about z)
        self.sign = 1.0 if robot_id == 1 else -1.0
        self.origin = np.array([-self.sign * BASE_X, 0.0, BASE_Z])

    def matrix(self) -> np.ndarray:
        """The 4 x 4 base frame (``env_info['robot']['base_frame']``)."""
        T = np.eye(4)
        T[:2, :2] *= self.sign
        T[:3, 3] = self.origin
        return T

    def point_to_robot(self, p_world: np.ndarray) -> np.ndarray:
        """A world point (x, y[, z]) in this robot's frame."""
        out = np.array(p_world, dtype=float)
        out -= self.origin[: len(out)]
        out[:2] *= self.sign
        return out

    def point_to_world(self, p_robot: np.ndarray) -> np.ndarray:
        """A point (x, y[, z]) of this robot's frame in the world."""
        out = np.array(p_robot, dtype=float)
        out[:2] *= self.sign
        out += self.origin[: len(out)]
        return out

    def yaw_to_robot(self, yaw: float) -> float:
        """A world yaw angle in this robot's frame, wrapped to [-pi, pi)."""
        return wrap_angle(yaw if self.robot_id == 1 else yaw + math.pi)

    def velocity_to_robot(self, v_world: np.ndarray) -> np.ndarray:
        """(vx, vy, omega) world -> robot frame (a rotation about z keeps omega)."""
        out = np.array(v_world, dtype=float)
        out[:2] *= self.sign
        return out
