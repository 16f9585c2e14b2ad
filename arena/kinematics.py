"""Kinematics and dynamics of one robot on its robot-only MuJoCo model (base at the origin = the robot frame).

One :class:`RobotModel` owns one ``MjModel``/``MjData`` pair and reuses it for every call: forward kinematics of
the end-effector and the constraint links, position Jacobians, the joint-space mass matrix and the velocity bias.
The arena's controller, the constraint accounting and the ATACOM controller all use this class, so there is one
kinematics implementation in the project.
"""

from __future__ import annotations

import mujoco
import numpy as np

from arena.mjcf import robot_only_xml
from arena.specs import RobotSpec, robot_spec


def load_robot_model(kind: str, gravity: bool = True) -> mujoco.MjModel:
    """The robot-only MuJoCo model of a robot kind (robot 1's names, base at the origin)."""
    return mujoco.MjModel.from_xml_string(robot_only_xml(kind, gravity=gravity))


class RobotModel:
    """Forward kinematics, Jacobians and dynamics of one robot kind in its own base frame."""

    def __init__(self, kind: str, gravity: bool = True) -> None:
        self.spec: RobotSpec = robot_spec(kind)
        self.model = load_robot_model(kind, gravity=gravity)
        self.data = mujoco.MjData(self.model)
        prefix = self.spec.prefix(1)
        self.n = self.spec.n_joints
        self.ee_id = self.model.body(prefix + self.spec.ee_body).id
        self.link_ids = [self.model.body(prefix + b).id for b in self.spec.link_bodies]
        self._jacp = np.zeros((3, self.model.nv))
        self._jacr = np.zeros((3, self.model.nv))
        self._mass = np.zeros((self.model.nv, self.model.nv))
        self._bias = np.zeros(self.model.nv)
        self._q_cached: np.ndarray | None = None

    def set_state(self, q: np.ndarray, dq: np.ndarray | None = None) -> None:
        """Write q (and dq) and run forward kinematics (skipped if q is unchanged); later queries read this state."""
        if dq is not None:
            self.data.qvel[:] = dq
        cached = self._q_cached
        if cached is not None and (cached == q).all():
            return
        self.data.qpos[:] = q
        self._q_cached = np.array(q, dtype=float)
        mujoco.mj_kinematics(self.model, self.data)

    def ee_position(self, q: np.ndarray | None = None) -> np.ndarray:
        """End-effector point (iiwa: universal joint at the striker tip; planar: EE body) in the robot frame."""
        if q is not None:
            self.set_state(q)
        return self.data.xpos[self.ee_id].copy()

    def link_heights(self) -> np.ndarray:
        """z of the constraint links' frames in ``spec.link_bodies`` order (iiwa: wrist = link 7, elbow = link 4) for
        the current state."""
        return self.data.xpos[self.link_ids, 2].copy()

    def jacobian(self, body_id: int | None = None) -> np.ndarray:
        """3 x n position Jacobian of a body origin (default: the end-effector) at the current state."""
        mujoco.mj_comPos(self.model, self.data)
        mujoco.mj_jacBody(self.model, self.data, self._jacp, self._jacr, self.ee_id if body_id is None else body_id)
        return self._jacp.copy()

    def dynamics_terms(self) -> tuple[np.ndarray, np.ndarray]:
        """M(q) and the bias c(q, dq) (+ g(q) if the model has gravity) in one pass; internal buffers, read-only."""
        m, d = self.model, self.data
        mujoco.mj_comPos(m, d)
        mujoco.mj_crb(m, d)
        mujoco.mj_fullM(m, d, self._mass)
        mujoco.mj_comVel(m, d)
        mujoco.mj_rne(m, d, 0, self._bias)
        return self._mass, self._bias


def inverse_kinematics(model: RobotModel, target: np.ndarray, q_init: np.ndarray, iterations: int = 50,
                       damping: float = 1e-4, tolerance: float = 1e-6) -> tuple[np.ndarray, bool]:
    """Position-only damped least-squares IK of the end-effector, warm-started at ``q_init``.

    Returns (q, converged). Redundant arms stay close to the warm start, so a sequence of nearby targets gives a
    smooth joint path. Joint limits are respected by clipping each iterate.
    """
    low, high = model.spec.joint_pos_limit
    q = np.array(q_init, dtype=float)
    for _ in range(iterations):
        err = target - model.ee_position(q)
        if np.linalg.norm(err) < tolerance:
            return q, True
        J = model.jacobian()
        dq = J.T @ np.linalg.solve(J @ J.T + damping * np.eye(3), err)
        q = np.clip(q + dq, low, high)
    return q, bool(np.linalg.norm(target - model.ee_position(q)) < 1e-4)
