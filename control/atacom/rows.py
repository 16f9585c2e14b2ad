"""The constraint rows ATACOM keeps the robot inside, with their Jacobians and curvature terms.

Two kinds of rows, all normalised so that slack and tolerance act on comparable units:

* position rows k(q) <= 0 (joint positions, EE x / y / height, elbow and wrist height) with J = dk/dq and the
  curvature term b = J_dot(q, dq) dq (so that d2k/dt2 = J ddq + b); at acceleration level they become viability rows;
* velocity rows h(dq) <= 0 (joint velocities, acceleration level only), with dh/ddq.

Cartesian rows are in metres of the robot frame; joint rows are quadratic, ((q - c) / delta)^2 - 1, dimensionless.
The kinematics come from one :class:`arena.kinematics.RobotModel` whose ``MjData`` is reused for every call. Only
MuJoCo functions that MuJoCo 3.1.1 (the reference framework's pin) already has are used: J_dot dq is the bias
acceleration of the body's point, read from ``mj_rnePostConstraint``'s ``cacc`` at zero joint acceleration
(``mj_jacDot``, newer, gives the same to 1e-15; docs/atacom.md).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from arena.constraints import EE_X_LOWER, EE_Y_BOUND, LIMIT_FRACTION, LINK_MIN_HEIGHT
from arena.kinematics import RobotModel
from control.atacom.config import AtacomConfig

_XBODY = int(mujoco.mjtObj.mjOBJ_XBODY)


@dataclass
class PositionRows:
    """Values k, Jacobians J (rows x n), curvature b = J_dot dq and viability gains zeta of the position rows."""

    k: np.ndarray
    J: np.ndarray
    b: np.ndarray
    zeta: np.ndarray
    names: list[str]


@dataclass
class RowSet:
    """Everything one ATACOM step needs from the constraints at a state."""

    inequality: PositionRows
    #: equality rows (EE height when height_mode = 'equality'); empty otherwise
    equality: PositionRows
    #: joint velocity rows h(dq) = (dq / v_bar)^2 - 1 and their diagonal dh/ddq
    vel_k: np.ndarray
    vel_grad: np.ndarray


class ConstraintRows:
    """Evaluates the configured rows of one robot kind at (q, dq)."""

    def __init__(self, kinematics: RobotModel, cfg: AtacomConfig) -> None:
        self.kin = kinematics
        self.cfg = cfg
        spec = kinematics.spec
        self.n = spec.n_joints
        lo, hi = spec.joint_pos_limit
        self.q_center = 0.5 * (lo + hi)
        self.q_half = LIMIT_FRACTION * 0.5 * (hi - lo) - cfg.joint_pos_margin
        self.v_bar = cfg.vel_fraction * LIMIT_FRACTION * spec.joint_vel_limit[1]
        self.height = spec.ee_desired_height
        self.x_lower = EE_X_LOWER + cfg.ee_margin
        self.y_bound = EE_Y_BOUND - cfg.ee_margin
        self.link_min = LINK_MIN_HEIGHT + cfg.link_margin
        self.n_links = len(kinematics.link_ids)
        model = kinematics.model
        if model.opt.gravity.any() and not model.opt.disableflags & int(mujoco.mjtDisableBit.mjDSBL_GRAVITY):
            # cacc starts from -gravity at the world body: with gravity it would not be J_dot dq
            raise ValueError("ConstraintRows needs a RobotModel without gravity (RobotModel(kind, gravity=False))")
        self._jac = np.zeros((3, model.nv))
        self._acceleration = np.zeros(6)
        # bodies whose position, Jacobian and J_dot dq are needed: the EE first, then the links
        self.body_ids = [kinematics.ee_id, *kinematics.link_ids]
        names = [f"joint_pos_{i + 1}" for i in range(self.n)] + ["ee_x_lower"]
        if cfg.ee_x_upper is not None:
            names.append("ee_x_upper")
        names += ["ee_y_lower", "ee_y_upper"]
        if cfg.height_mode == "band":
            names += ["ee_z_lower", "ee_z_upper"]
        names += [f"link_z_{b}" for b in spec.link_bodies]
        self.inequality_names = names
        self.equality_names = ["ee_z"] if cfg.height_mode == "equality" else []
        zeta = [cfg.zeta_joint] * self.n + [cfg.zeta_ee] * (3 + (cfg.ee_x_upper is not None))
        if cfg.height_mode == "band":
            zeta += [cfg.zeta_height] * 2
        zeta += [cfg.zeta_link] * self.n_links
        self.zeta = np.array(zeta)
        self.zeta_eq = np.array([cfg.zeta_height] * len(self.equality_names))
        # each Cartesian row is sign * (EE coordinate along axis) + offset
        rows = [(-1.0, 0, self.x_lower)]
        if cfg.ee_x_upper is not None:
            rows.append((1.0, 0, -cfg.ee_x_upper))
        rows += [(-1.0, 1, -self.y_bound), (1.0, 1, -self.y_bound)]
        if cfg.height_mode == "band":
            rows += [(-1.0, 2, self.height - cfg.height_band), (1.0, 2, -self.height - cfg.height_band)]
        self._cart_sign = np.array([r[0] for r in rows])
        self._cart_axis = np.array([r[1] for r in rows])
        self._cart_offset = np.array([r[2] for r in rows])
        # the Cartesian and link rows as (sign, flat index into the (B, 3) body arrays, offset), for stacked()
        self._cl_sign = np.r_[self._cart_sign, -np.ones(self.n_links)]
        self._cl_index = np.r_[self._cart_axis, 3 * np.arange(1, self.n_links + 1) + 2].astype(np.intp)
        self._cl_offset = np.r_[self._cart_offset, np.full(self.n_links, self.link_min)]
        self._cl_zeta = self.zeta[self.n:]
        self._diag = np.arange(self.n) * (self.n + 1)
        self._cartesian_key: tuple[bytes, bytes] | None = None
        self._cartesian: tuple[np.ndarray, np.ndarray, np.ndarray] = (np.zeros(0), np.zeros(0), np.zeros(0))

    def forget_cached_state(self) -> None:
        """Drop the kept result of :meth:`cartesian` (the next call evaluates the kinematics again)."""
        self._cartesian_key = None

    @property
    def n_inequality(self) -> int:
        return len(self.inequality_names)

    @property
    def n_velocity(self) -> int:
        return self.n if self.cfg.level == "acceleration" else 0

    def cartesian(self, q: np.ndarray, dq: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Positions (B, 3), position Jacobians (B, 3, n) and bias accelerations J_dot dq (B, 3) of the bodies.

        The last state's result is kept (read-only arrays): a skill's projection and the controller's step ask for
        the same state one after the other.
        """
        key = (np.asarray(q, dtype=float).tobytes(), np.asarray(dq, dtype=float).tobytes())
        if key == self._cartesian_key:
            return self._cartesian
        m, d = self.kin.model, self.kin.data
        d.qpos[:] = q
        d.qvel[:] = dq
        # the arena's cache would skip kinematics for an unchanged q; we write qpos ourselves, so forget it
        self.kin._q_cached = None
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        mujoco.mj_comVel(m, d)
        # body accelerations at ddq = 0: cacc = sum of cdof_dot dq along each chain (cfrc_* are computed too, unused)
        d.qacc[:] = 0.0
        mujoco.mj_rnePostConstraint(m, d)
        nb = len(self.body_ids)
        pos = d.xpos[self.body_ids].copy()
        jac = np.empty((nb, 3, self.n))
        acc = np.empty((nb, 3))
        for i, body in enumerate(self.body_ids):
            mujoco.mj_jacBody(m, d, self._jac, None, body)
            jac[i] = self._jac[:, : self.n]
            # the classical linear acceleration of the body origin (Coriolis term w x v added): J_dot dq
            mujoco.mj_objectAcceleration(m, d, _XBODY, body, self._acceleration, 0)
            acc[i] = self._acceleration[3:]
        for array in (pos, jac, acc):
            array.flags.writeable = False
        self._cartesian_key, self._cartesian = key, (pos, jac, acc)
        return pos, jac, acc

    def stacked(self, q: np.ndarray, dq: np.ndarray, gain: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """c_tilde, psi and J_G of the acceleration-level rows, in one pass.

        The same numbers as ``AtacomController._stack_rows(evaluate(q, dq), dq)`` (position rows as viability rows,
        then the joint velocity rows, then the equality row of the EE height if there is one), with fewer array
        operations: the per-step path of the controller.
        """
        n = self.n
        ni = len(self.inequality_names)
        ne = len(self.equality_names)
        pos, jac, acc = self.cartesian(q, dq)
        c = np.empty(ni + n + ne)
        psi = np.empty(ni + n + ne)
        JG = np.zeros((ni + n + ne, n))
        # joint position rows ((q - c) / delta)^2 - 1: diagonal J
        x = (q - self.q_center) / self.q_half
        jd = 2.0 * x / self.q_half
        jdq = jd * dq
        zj = self.zeta[:n]
        c[:n] = zj * (x * x - 1.0) + jdq
        psi[:n] = zj * jdq + 2.0 * (dq / self.q_half) ** 2
        JG.ravel()[self._diag] = jd * gain
        # Cartesian and link rows: sign * coordinate + offset
        sign, index = self._cl_sign, self._cl_index
        J = sign[:, None] * jac.reshape(-1, n)[index]
        Jdq = J @ dq
        zc = self._cl_zeta
        c[n:ni] = zc * (sign * pos.ravel()[index] + self._cl_offset) + Jdq
        psi[n:ni] = zc * Jdq + sign * acc.ravel()[index]
        JG[n:ni] = J * gain
        # joint velocity rows (relative degree 1)
        vel = dq / self.v_bar
        end = ni + n
        c[ni:end] = vel * vel - 1.0
        psi[ni:end] = 0.0
        JG[ni:end].ravel()[self._diag] = 2.0 * vel / self.v_bar * gain
        if ne:
            # the EE height (z of the EE body): zeta (z - h) + Jz dq as a viability row
            jz = jac[0, 2]
            jz_dq = float(jz @ dq)
            zeta = self.zeta_eq[0]
            c[end] = zeta * (pos[0, 2] - self.height) + jz_dq
            psi[end] = zeta * jz_dq + acc[0, 2]
            JG[end] = jz * gain
        return c, psi, JG

    def evaluate(self, q: np.ndarray, dq: np.ndarray) -> RowSet:
        """All rows at (q, dq)."""
        n = self.n
        pos, jac, acc = self.cartesian(q, dq)
        x = (q - self.q_center) / self.q_half
        k = [x * x - 1.0]
        J = [np.diag(2.0 * x / self.q_half)]
        b = [2.0 * (dq / self.q_half) ** 2]
        p, Jp, ap = pos[0], jac[0], acc[0]
        sign, axis = self._cart_sign, self._cart_axis
        k.append(sign * p[axis] + self._cart_offset)
        J.append(sign[:, None] * Jp[axis])
        b.append(sign * ap[axis])
        if self.n_links:
            k.append(self.link_min - pos[1:, 2])
            J.append(-jac[1:, 2])
            b.append(-acc[1:, 2])
        inequality = PositionRows(np.concatenate(k), np.vstack(J), np.concatenate(b), self.zeta,
                                  self.inequality_names)
        if self.equality_names:
            equality = PositionRows(np.array([p[2] - self.height]), Jp[2:3].copy(), ap[2:3].copy(), self.zeta_eq,
                                    self.equality_names)
        else:
            equality = PositionRows(np.zeros(0), np.zeros((0, n)), np.zeros(0), self.zeta_eq, [])
        vel = dq / self.v_bar
        return RowSet(inequality, equality, vel * vel - 1.0, 2.0 * vel / self.v_bar)
