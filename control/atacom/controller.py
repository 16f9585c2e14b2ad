"""ATACOM (acting on the tangent space of the constraint manifold) as the shared low-level controller.

The policy's action a in [-1, 1]^m' is a coordinate in an orthonormal basis of the tangent space of the constraint
manifold {k_tilde(s) + mu = 0, l(s) = 0}; the controller maps it to a joint acceleration (or velocity) that keeps every
constraint row satisfied, integrates that exactly over the 20 ms control step and returns the (2, n) [q; dq] command
for the arena's cubic interpolation (order 3). The formulas, the constraint rows and the measured figures are in
docs/atacom.md.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import lapack

from arena.kinematics import RobotModel
from arena.specs import CONTROL_DT, robot_spec
from control.atacom.config import AtacomConfig, load_atacom_config
from control.atacom.rows import ConstraintRows, RowSet

#: exponent cap for the exp / soft_corner slack (exp(50) is far beyond 1/tol for any sane tol)
_MAX_EXPONENT = 50.0
#: re-solves that bind again released rows the final command approaches (two suffice in tests/control/test_atacom.py)
_MAX_RELEASE_ROUNDS = 3
#: damping (m^2) of the EE Jacobian's pseudo-inverse and ridge of the skills' action least squares
_PINV_DAMPING = 1e-8
_PROJECTION_RIDGE = 1e-6
#: ridge of the box-constrained fallback's least squares: makes its solution unique (least norm among the best fits)
_BOX_RIDGE = 1e-3


@dataclass
class StepInfo:
    """The quantities of one ATACOM solve; the tests and benchmarks inspect them."""

    #: stacked constraint values: viability rows, velocity rows (inequalities), then equalities
    c_tilde: np.ndarray
    mu: np.ndarray
    residual: np.ndarray
    psi: np.ndarray
    J_u: np.ndarray
    #: orthonormal tangent basis ((m + K) x m'), aligned to T0 unless basis smoothing is off
    B: np.ndarray
    u_aux: np.ndarray
    u_tan: np.ndarray
    #: tangent scale in [0, 1] that keeps u_aux + s u_tan inside the action box
    scale: float
    #: normalised joint command in [-1, 1]^n
    u: np.ndarray
    #: joint acceleration (acceleration level) or joint velocity (velocity level) after the safety bounds
    command: np.ndarray
    rank: int
    #: the per-joint command box [low, high] the solve worked in (action box and safety bounds)
    low: np.ndarray
    high: np.ndarray
    #: rows decoupled from u for this solve (release_receding_rows), the rows' J_G = dc/du (none zeroed) and the
    #: unclipped drift of the inequality rows: what a later action in the same basis is checked against
    released: np.ndarray
    JG: np.ndarray
    drift: np.ndarray


_EYE3 = np.eye(3)

#: the joints (0-based) and the range (rad) of the null-space posture target an ``ee_velocity_posture`` learner
#: chooses by default: q2, q4 and q6, the joints a fast strike moves most (docs/experiments/strike-reach.md)
DEFAULT_POSTURE_JOINTS = (1, 3, 5)
DEFAULT_POSTURE_RANGE = 0.6


@dataclass(frozen=True)
class PostureAction:
    """The posture part of an ``ee_velocity_posture`` action (:meth:`AtacomController.ee_velocity_posture_action`):
    its entries p in [-1, 1]^k move the null-space target of the joints ``joints`` (0-based, distinct) to
    q0 + ``range`` * p (rad); the other joints keep q0."""

    joints: tuple[int, ...] = DEFAULT_POSTURE_JOINTS
    range: float = DEFAULT_POSTURE_RANGE

    def __post_init__(self) -> None:
        joints = tuple(self.joints)
        if not joints or not all(isinstance(j, int | np.integer) and not isinstance(j, bool) and j >= 0
                                 for j in joints) or len(set(joints)) != len(joints):
            raise ValueError(f"posture joints must be distinct joint indices >= 0, got {self.joints!r}")
        if not (isinstance(self.range, int | float) and not isinstance(self.range, bool) and np.isfinite(self.range)
                and self.range > 0.0):
            raise ValueError(f"posture range must be a finite number > 0, got {self.range!r}")
        object.__setattr__(self, "joints", tuple(int(j) for j in joints))
        object.__setattr__(self, "range", float(self.range))

    @property
    def size(self) -> int:
        """The action entries it adds to the planar EE velocity."""
        return len(self.joints)


def _clip(x: np.ndarray, low: np.ndarray | float, high: np.ndarray | float) -> np.ndarray:
    """np.clip without its dispatch overhead (several microseconds per call on these 7- to 22-vectors)."""
    return np.minimum(np.maximum(x, low), high)


def _spd_solve(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """A^-1 b for a symmetric positive definite A: LAPACK's Cholesky solve (numpy's wrappers cost more than the
    solve at 3 x 3 to 7 x 7), the general solve where A is not numerically positive definite."""
    _, x, info = lapack.dposv(A, b)
    return x if info == 0 else np.linalg.solve(A, b)


def box_quadratic_minimum(H: np.ndarray, g: np.ndarray, low: np.ndarray, high: np.ndarray,
                          max_iterations: int = 100) -> np.ndarray:
    """argmin 1/2 x^T H x - g^T x subject to low <= x <= high, for a symmetric positive definite H (a primal
    active-set method: exact, in a few small solves; a variable with low == high is held there).

    ATACOM's box-constrained fallback is such a problem in the joints alone once its free slack rates are
    eliminated (:meth:`AtacomController._box_correction`), in a fraction of the time SciPy's BVLS takes on the full
    27-variable problem (``benchmarks/atacom_box_solve.py``). 2 % of the striker's steps need it (its approach's
    posture pull): they made its step-time p99.
    """
    H = np.asarray(H, dtype=float)
    g = np.asarray(g, dtype=float)
    low = np.asarray(low, dtype=float)
    high = np.asarray(high, dtype=float)
    if (low > high).any():
        raise ValueError("box_quadratic_minimum: low > high")
    pinned = low == high
    x = _clip(_spd_solve(H, g), low, high)  # a feasible start; the variables it clips start fixed
    at_low, at_high = (x <= low), (x >= high)
    tol = 1e-12 * max(1.0, float(np.abs(g).max()), float(np.abs(H).max()))
    for _ in range(max_iterations):
        fixed = at_low | at_high
        free = ~fixed
        target = x.copy()
        if free.any():
            H_ff = H[np.ix_(free, free)]
            target[free] = _spd_solve(H_ff, g[free] - H[np.ix_(free, fixed)] @ x[fixed])
        step = target - x
        # the longest step toward the free subproblem's minimum that stays in the box
        with np.errstate(divide="ignore", invalid="ignore"):
            room = np.where(step < 0.0, (low - x) / step, np.where(step > 0.0, (high - x) / step, np.inf))
        room[fixed] = np.inf
        blocking = int(np.argmin(room))
        if room[blocking] < 1.0:
            x = x + max(room[blocking], 0.0) * step
            if step[blocking] < 0.0:
                x[blocking], at_low[blocking] = low[blocking], True
            else:
                x[blocking], at_high[blocking] = high[blocking], True
            continue
        x = target
        # KKT: a variable held at a bound whose gradient points into the box is released
        gradient = H @ x - g
        pull = np.where(at_low & ~pinned, -gradient, 0.0) + np.where(at_high & ~pinned, gradient, 0.0)
        worst = int(np.argmax(pull))
        if pull[worst] <= tol:
            return x
        at_low[worst] = at_high[worst] = False
    return x


def slack_gain(mu: np.ndarray, cfg: AtacomConfig) -> np.ndarray:
    """alpha(mu) of the slack dynamics mu_dot = alpha(mu) u_mu: ~0 at mu = 0, increasing, within [tol, 1/tol]."""
    tol, beta = cfg.slack_tol, cfg.slack_beta
    if cfg.slack_type == "linear":
        alpha = beta * mu
    else:
        e = np.exp(np.minimum(beta * mu, _MAX_EXPONENT))
        if cfg.slack_type == "exp":
            alpha = cfg.slack_vs * (e - 1.0)
        else:  # soft_corner: 1 / max(exp(-beta mu), tol) - 1
            alpha = np.minimum(e, 1.0 / tol) - 1.0
    return _clip(alpha, tol, 1.0 / tol)


def _planar_velocity(a: np.ndarray, speed_max: float) -> np.ndarray:
    """The EE velocity of a learner's action pair (finite): ``speed_max * clip(a, -1, 1)``, its norm capped at
    ``speed_max``."""
    v = _clip(a, -1.0, 1.0) * speed_max
    speed = float(np.hypot(v[0], v[1]))
    if speed > speed_max:
        v *= speed_max / speed
    return v


def tangent_scale(u_aux: np.ndarray, u_tan: np.ndarray, low: np.ndarray, high: np.ndarray) -> float:
    """Largest s in [0, 1] with u_aux + s u_tan inside the box [low, high] (0 when u_aux alone is outside)."""
    moving = np.abs(u_tan) > 1e-12
    if not moving.any():
        return 1.0
    ua, ut = u_aux[moving], u_tan[moving]
    s = np.maximum((high[moving] - ua) / ut, (low[moving] - ua) / ut)
    return float(min(max(s.min(), 0.0), 1.0))


class AtacomController:
    """Safe low-level controller for one robot ('iiwa14' or 'planar3').

    ``action_dim`` = number of joints minus the number of equality rows (iiwa: 7 with the height band, 6 with the
    height equality; planar: 3 / 2). Each action entry is in [-1, 1]; far from all constraints the action is close
    to a normalised joint acceleration, a_i ~ ddq_i / a_bar_i (velocity level: dq_i / v_bar_i).
    """

    def __init__(self, robot: str = "iiwa14", cfg: AtacomConfig | None = None) -> None:
        self.cfg = cfg if cfg is not None else load_atacom_config()
        self.spec = robot_spec(robot)
        self.robot = robot
        self.dt = CONTROL_DT
        self.kin = RobotModel(robot, gravity=False)
        self.rows = ConstraintRows(self.kin, self.cfg)
        self.n = self.spec.n_joints
        self.acceleration_level = self.cfg.level == "acceleration"
        self.acc_bar = self.cfg.acc_scale * self.spec.joint_acc_limit[1]
        self.vel_bar = self.rows.v_bar
        #: G's diagonal: what one unit of u means for the joints
        self.gain = self.acc_bar if self.acceleration_level else self.vel_bar
        self.n_slack = self.rows.n_inequality + self.rows.n_velocity
        self.n_equality = len(self.rows.equality_names)
        self.action_dim = self.n - self.n_equality
        self._neg_vel_bar, self._neg_acc_bar = -self.vel_bar, -self.acc_bar
        self.q_low = self.rows.q_center - self.rows.q_half
        self.q_high = self.rows.q_center + self.rows.q_half
        width = self.n + self.n_slack
        self._T0 = self._reference_basis(width)
        self._J_u = np.zeros((self.n_slack + self.n_equality, width))
        self._slack_diag = (np.arange(self.n_slack), self.n + np.arange(self.n_slack))
        self._slack_flat = np.ravel_multi_index(self._slack_diag, self._J_u.shape)
        # the structured solve (see _structured_solve): no equality rows, aligned basis
        self._structured = self.n_equality == 0 and self.cfg.basis_smoothing
        self._fused_rows = self.acceleration_level
        self._M = np.zeros((width, self.n), order="F")
        self._M[: self.n] = np.eye(self.n)
        self._upper = np.triu(np.ones((self.n, self.n)))
        self._rank_eps = np.finfo(float).eps * max(self._J_u.shape)
        self._proj_diag = np.arange(self.action_dim) * (self.action_dim + 1)
        self._joint_rows = np.zeros(self.n_slack, dtype=bool)
        self._joint_rows[: self.n] = True
        self._joint_rows[self.rows.n_inequality:] = True
        self.warnings: dict[str, int] = {"nonfinite_action": 0, "clipped_action": 0, "nonfinite_observation": 0,
                                         "resync": 0, "tangent_scaled": 0, "box_solve": 0,
                                         "rank_deficient": 0, "nonfinite_command": 0}
        self._q = self.spec.q0.copy()
        self._dq = np.zeros(self.n)
        self._a_f = np.zeros(self.action_dim)
        self._started = False
        self.last_info: StepInfo | None = None
        #: (q, dq, solve) of the last project_* call, reused by the next step when it starts from that state
        self._pending: tuple[np.ndarray, np.ndarray, StepInfo] | None = None
        self._warm_up()

    def _warm_up(self) -> None:
        """Run each solve path once at q0, so that an episode's first step costs what the later ones do.

        The first call of each LAPACK wrapper and MuJoCo function in a process costs more than the later
        ones (the first step after the constructor took 0.7 ms against 0.2 ms; docs/atacom.md). The warm-up leaves
        no trace: the counters, the pending projection and the last solve are cleared, and every result depends only
        on the arguments of the later calls.
        """
        q, dq = self.spec.q0.copy(), np.zeros(self.n)
        action = self.project_ee_velocity(q, dq, np.zeros(2))
        info = self.solve(q, dq, action)
        self._box_correction(info.J_u, np.zeros(info.J_u.shape[0]), info.low, info.high)
        for key in self.warnings:
            self.warnings[key] = 0
        self._pending = None
        self.last_info = None
        self.rows.forget_cached_state()

    def _reference_basis(self, width: int) -> np.ndarray:
        """T0: the fixed frame the tangent basis is aligned to, one joint axis per action entry.

        Without equality rows T0 = [I; 0]. An equality row removes the joint that it moves most at q0 (for the height:
        not joint 7, whose axis passes through the EE and so lies in every tangent space), so that N^T T0 stays
        well conditioned and the Procrustes alignment unique.
        """
        joints = list(range(self.n))
        if self.n_equality:
            rs = self.rows.evaluate(self.spec.q0, np.zeros(self.n))
            for row in np.abs(rs.equality.J):
                joints.remove(max(joints, key=lambda j: row[j]))
        T0 = np.zeros((width, self.action_dim))
        T0[joints, np.arange(self.action_dim)] = 1.0
        return T0

    # ------------------------------------------------------------------------------------------ episode
    def reset(self, q: np.ndarray, dq: np.ndarray | None = None) -> None:
        """Start an episode from the observed state: the integrated command restarts there, the filter at 0."""
        q = np.asarray(q, dtype=float)
        dq = np.zeros(self.n) if dq is None else np.asarray(dq, dtype=float)
        if not (np.isfinite(q).all() and np.isfinite(dq).all()):
            raise ValueError("reset needs a finite joint state")
        self._q, self._dq = q.copy(), dq.copy()
        self._a_f = np.zeros(self.action_dim)
        self._pending = None
        self.last_info = None  # the next step's release guess must not come from the last episode
        self._started = True

    @property
    def command_state(self) -> tuple[np.ndarray, np.ndarray]:
        """The controller's own (q, dq) from which the next step integrates (pass it to project_* for skills)."""
        return self._q.copy(), self._dq.copy()

    @property
    def command_observation_size(self) -> int:
        """Length of :meth:`command_observation`: 2 n + action_dim."""
        return 2 * self.n + self.action_dim

    def command_observation(self) -> np.ndarray:
        """What the next step starts from, scaled to [-1, 1] for a learner: the command state q (by the joint
        position limits), dq (by the joint velocity limits) and the smoothed last action.

        An ATACOM action is a coordinate of the tangent space at the *command* state, which lags the observed joints
        while the arm moves; a learner that sees only the observed joints cannot tell what its action will do there
        (docs/training.md, "Command observation").
        """
        low, high = self.spec.joint_pos_limit
        q = 2.0 * (self._q - low) / (high - low) - 1.0
        dq = self._dq / self.spec.joint_vel_limit[1]
        return np.clip(np.concatenate([q, dq, self._a_f]), -1.0, 1.0).astype(np.float32)

    def discard_pending_projection(self) -> None:
        """Forget the projection a ``project_*`` call keeps for the next step (its action will not be sent: the next
        step solves for the action it gets, as if no projection had been asked)."""
        self._pending = None

    def copy_state_from(self, other: AtacomController) -> None:
        """Take over ``other``'s episode state (command state, smoothed action, last solve, pending projection), so
        that an action given here means what it means there. Both must have the same robot and config."""
        if other.robot != self.robot or other.cfg != self.cfg:
            raise ValueError("copy_state_from needs a controller of the same robot and ATACOM config")
        self._q, self._dq, self._a_f = other._q.copy(), other._dq.copy(), other._a_f.copy()
        self._started, self.last_info, self._pending = other._started, other.last_info, other._pending

    def step(self, action: np.ndarray, q_obs: np.ndarray, dq_obs: np.ndarray) -> np.ndarray:
        """One 20 ms control step: the (2, n) [q; dq] command at the end of the step for interpolation order 3."""
        a = self._sanitize_action(action)
        q_obs = np.asarray(q_obs, dtype=float)
        dq_obs = np.asarray(dq_obs, dtype=float)
        observed_ok = np.isfinite(q_obs).all() and np.isfinite(dq_obs).all()
        if not observed_ok:
            self.warnings["nonfinite_observation"] += 1
        if not self._started:
            if not observed_ok:
                raise ValueError("the first step needs a finite observation (or call reset first)")
            self.reset(q_obs, dq_obs)
        elif observed_ok and np.abs(self._q - q_obs).max() > self.cfg.resync_threshold:
            # the arm does not follow the integrated command (contact, saturation): restart from what it does
            self._q, self._dq = q_obs.copy(), dq_obs.copy()
            self.warnings["resync"] += 1
        rho = self.cfg.action_smoothing
        self._a_f = (1.0 - rho) * self._a_f + rho * a
        info = self._reuse_projection(self._a_f)
        if info is None:
            # the previous step's basis (continuous between steps) predicts the joint command of this action best
            intended = None if self.last_info is None else self.last_info.B[: self.n] @ self._a_f
            info = self.solve(self._q, self._dq, self._a_f, intended_u=intended)
        q_next, dq_next = self._integrate(self._q, self._dq, info.command)
        if not (np.isfinite(q_next).all() and np.isfinite(dq_next).all()):
            # never hand NaN to the physics: hold the last command at rest
            self.warnings["nonfinite_command"] += 1
            q_next, dq_next = self._q.copy(), np.zeros(self.n)
        self._q, self._dq = q_next, dq_next
        self.last_info = info
        out = np.empty((2, self.n))
        out[0] = q_next
        out[1] = dq_next
        return out

    def _reuse_projection(self, action: np.ndarray) -> StepInfo | None:
        """The step's solve from the last ``project_*`` call when that was at the state the step starts from.

        A skill projects at ``command_state`` and then steps with the projected action, so both would factorise the
        same rows; the projection's solve (rows released for the command the skill meant) is reused unless the
        action would push a released row across its boundary within the step, which needs a fresh solve.
        """
        pending, self._pending = self._pending, None
        if pending is None:
            return None
        q, dq, info = pending
        if not ((q == self._q).all() and (dq == self._dq).all()):
            return None
        u_tan, scale, u = self._tangent_command(info.u_aux, info.B, action, info.low, info.high)
        released = info.released
        if released.any():
            rate = info.drift[released] + info.JG[: self.n_slack][released] @ u
            if (rate * self.dt > info.mu[released]).any():
                return None
        if scale < 1.0:
            self.warnings["tangent_scaled"] += 1
        return StepInfo(info.c_tilde, info.mu, info.residual, info.psi, info.J_u, info.B, info.u_aux, u_tan, scale, u,
                        self.gain * u, info.rank, info.low, info.high, info.released, info.JG, info.drift)

    def _sanitize_action(self, action: np.ndarray) -> np.ndarray:
        try:
            a = np.asarray(action, dtype=float).reshape(self.action_dim)
        except (TypeError, ValueError):
            raise ValueError(f"the action must have {self.action_dim} numbers, got {np.shape(action)}") from None
        if not np.isfinite(a).all():
            self.warnings["nonfinite_action"] += 1
            return np.zeros(self.action_dim)
        if a.size and np.abs(a).max() > 1.0:
            self.warnings["clipped_action"] += 1
            a = np.clip(a, -1.0, 1.0)
        return a

    def _integrate(self, q: np.ndarray, dq: np.ndarray, command: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        dt = self.dt
        if self.acceleration_level:
            # exact for a constant acceleration over the step (ATACOM's zero-order hold)
            return q + dq * dt + 0.5 * command * dt * dt, dq + command * dt
        return q + command * dt, command.copy()

    # ------------------------------------------------------------------------------------------ the method
    def solve(self, q: np.ndarray, dq: np.ndarray, action: np.ndarray,
              intended_u: np.ndarray | None = None) -> StepInfo:
        """ATACOM at the state (q, dq) for an action in [-1, 1]^m' (no integration, no controller state change).

        ``intended_u``: the normalised joint command the caller means (default: the action itself, as the tangent
        basis is aligned to T0 = [I; 0]); it decides which rows are receding (see ``release_receding_rows``).
        """
        if self._fused_rows:
            c_tilde, psi, JG = self.rows.stacked(q, dq, self.gain)
            n_ineq = self.n_slack
        else:
            c_tilde, psi, JG, n_ineq = self._stack_rows(self.rows.evaluate(q, dq), dq)
        cfg = self.cfg
        mu = np.maximum(-c_tilde[:n_ineq], cfg.slack_tol)
        if n_ineq == len(c_tilde):  # no equality rows
            residual = c_tilde + mu
        else:
            residual = c_tilde.copy()
            residual[:n_ineq] += mu  # = max(k_tilde + tol, 0): nonzero only at (or just before) a violation
        satisfied = residual[:n_ineq] == 0.0
        drift = psi[:n_ineq].copy()  # unclipped: the true rate of k_tilde at u = 0
        alpha = slack_gain(mu, cfg)
        if cfg.drift_clipping:
            np.maximum(psi[:n_ineq], 0.0, out=psi[:n_ineq])
        if not cfg.release_receding_rows:
            released = np.zeros(n_ineq, dtype=bool)
        else:
            # A row near its boundary has a tiny slack gain, which also blocks motion *away* from it (a "sticky"
            # boundary): a joint at its limit could never leave. Satisfied rows that the intended command moves away
            # from are decoupled from u for this step.
            if intended_u is None:
                intended_u = np.zeros(self.n)
                intended_u[: self.action_dim] = action
            released = satisfied & (drift + JG[:n_ineq] @ intended_u < 0.0)
        box = self._command_box(q, dq)
        info = self._solve_rows(action, JG, released, alpha, psi, residual, box)
        for _ in range(_MAX_RELEASE_ROUNDS if cfg.release_receding_rows else 0):
            # The intended command is only a guess of the final one (the tangent basis is not T0): a released row
            # that the final command would push across its boundary within the step is bound again. While a
            # correction is under way or the box is tight, joint rows that the final command recedes from are
            # released too (braking a joint at its velocity limit); a released Cartesian row (the narrow height
            # band) would let the tangent part bounce into it.
            rate = drift + JG[:n_ineq] @ info.u
            update = released & ~(rate * self.dt > mu)
            if info.scale < 1.0 or (residual > 0.0).any():
                update |= self._joint_rows & satisfied & (rate < 0.0)
            if (update == released).all():
                break
            released = update
            info = self._solve_rows(action, JG, released, alpha, psi, residual, box)
        info.c_tilde, info.mu, info.drift = c_tilde, mu, drift
        return info

    def _solve_rows(self, action: np.ndarray, JG: np.ndarray, released: np.ndarray, alpha: np.ndarray,
                    psi: np.ndarray, residual: np.ndarray, box: tuple[np.ndarray, np.ndarray]) -> StepInfo:
        """One least-norm solve, null-space basis and tangent scaling inside the command box, for given released rows.

        The box is the action box intersected with the safety bounds (see :meth:`_command_box`), so that the safety
        net never clips the solve's command: a clipped command breaks the rows' linear prediction (the forward
        invariance test with constant actions failed by up to 8 cm that way; docs/atacom.md).
        """
        cfg = self.cfg
        J_u = self._J_u
        J_u[:, : self.n] = JG
        if released.any():
            J_u[: self.n_slack][released, : self.n] = 0.0
        J_u.ravel()[self._slack_flat] = alpha
        JG_used = J_u[:, : self.n]
        rhs = -psi - cfg.error_gain * residual
        u_drift = None
        if cfg.drift_compensation == "enforced":
            # cancel the drift through the joints alone, then let the slack-augmented solve contract the residual
            u_drift = np.linalg.lstsq(JG_used, -psi, rcond=None)[0]
            rhs = -cfg.error_gain * residual - (psi + JG_used @ u_drift)
        if self._structured and alpha.min() > 2.0 * self._rank_eps * np.abs(J_u).max():
            w_u, B = self._structured_solve(JG_used, alpha, rhs)
            rank = J_u.shape[0]
        else:
            w, N, rank = self._least_norm_and_null_space(J_u, rhs)
            B = self._align(N) if cfg.basis_smoothing else N[:, : self.action_dim]
            w_u = w[: self.n]
        u_aux = w_u if u_drift is None else w_u + u_drift
        low, high = box
        if (u_aux < low).any() or (u_aux > high).any():
            # the least-norm correction leaves the box: the best correction inside it (box-constrained least squares)
            self.warnings["box_solve"] += 1
            u_aux = self._box_correction(J_u, rhs, low, high)
        u_tan, scale, u = self._tangent_command(u_aux, B, action, low, high)
        if scale < 1.0:
            self.warnings["tangent_scaled"] += 1
        command = self.gain * u
        return StepInfo(residual, residual, residual, psi, J_u.copy(), B, u_aux, u_tan, scale, u, command, rank,
                        low, high, released, JG, psi)

    def _box_correction(self, J_u: np.ndarray, rhs: np.ndarray, low: np.ndarray, high: np.ndarray) -> np.ndarray:
        """The joint part of the w closest to J_u w = rhs (ridge-regularised) with the joint part inside [low, high]
        and the slack rates free.

        Each slack rate appears in its own row only (J_u's slack block is diagonal, alpha), so it can be solved for:
        min_s (e + alpha s)^2 + r^2 s^2 = e^2 r^2 / (alpha^2 + r^2), with e that row's joint residual. What is left is
        a box-constrained quadratic in the 7 joints (:func:`box_quadratic_minimum`), the same problem exactly.
        """
        n = self.n
        r2 = _BOX_RIDGE * _BOX_RIDGE
        alpha = J_u.ravel()[self._slack_flat]
        weight = np.ones(J_u.shape[0])
        weight[: self.n_slack] = r2 / (alpha * alpha + r2)
        JG = J_u[:, :n]
        H = JG.T @ (weight[:, None] * JG)
        H.ravel()[:: n + 1] += r2
        return _clip(box_quadratic_minimum(H, JG.T @ (weight * rhs), low, high), low, high)

    def _tangent_command(self, u_aux: np.ndarray, B: np.ndarray, action: np.ndarray, low: np.ndarray,
                         high: np.ndarray) -> tuple[np.ndarray, float, np.ndarray]:
        """(u_tan, scale, u): the action's tangent part, scaled so that u = u_aux + scale u_tan stays in the box."""
        if isinstance(action, np.ndarray) and not action.any():  # the projection's solve: no tangent part
            return np.zeros(self.n), 1.0, _clip(u_aux, low, high)
        u_tan = B[: self.n] @ action
        scale = tangent_scale(u_aux, u_tan, low, high)
        return u_tan, scale, _clip(u_aux + scale * u_tan, low, high)

    def _stack_rows(self, rs: RowSet, dq: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
        """Constraint values c_tilde, drift psi and J_G = dc/du of all rows (inequalities first)."""
        pos, eq = rs.inequality, rs.equality
        parts_c, parts_psi, parts_JG = [], [], []
        for rows in (pos, eq):
            Jdq = rows.J @ dq
            if self.acceleration_level:
                # viability rows k_tilde = zeta k + J dq; d/dt = (zeta J dq + J_dot dq) + J ddq
                parts_c.append(rows.zeta * rows.k + Jdq)
                parts_psi.append(rows.zeta * Jdq + rows.b)
            else:
                parts_c.append(rows.k)
                parts_psi.append(np.zeros_like(rows.k))
            parts_JG.append(rows.J * self.gain)
            if rows is pos and self.acceleration_level:
                # joint velocity rows: relative degree 1, used directly
                parts_c.append(rs.vel_k)
                parts_psi.append(np.zeros(self.n))
                parts_JG.append(np.diag(rs.vel_grad * self.gain))
        n_ineq = self.n_slack
        return np.concatenate(parts_c), np.concatenate(parts_psi), np.vstack(parts_JG), n_ineq

    def _structured_solve(self, A: np.ndarray, alpha: np.ndarray, rhs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The joint part of the least-norm solution of J_u w = rhs and the aligned tangent basis B, for
        J_u = [A | diag(alpha)] (every row has its own slack, alpha > 0: full row rank).

        The same quantities as :meth:`_least_norm_and_null_space` and :meth:`_align`, from one thin QR of the
        (n + K) x n matrix M = [I; C] with C = diag(alpha)^-1 A instead of a full QR of J_u^T:

        - J_u w = rhs  <=>  s = r - C x (r = rhs / alpha), so the least-norm w minimises |x|^2 + |r - C x|^2: the least
          squares solution of M x = [0; r], x = R^-1 Q^T [0; r] with M = Q R;
        - the null space is {(x, -C x)}, spanned by Q_N = diag(I, -I) Q, and Q_N^T T0 = Q[:n]^T = R^-T; with
          R = U S V^T the Procrustes rotation is U V^T, so B = Q_N U V^T.
        """
        n = self.n
        M = self._M
        M[n:] = A / alpha[:, None]
        r = rhs / alpha
        factors, tau, _, _ = lapack.dgeqrf(M)
        R = factors[:n] * self._upper
        Q = lapack.dorgqr(factors, tau, overwrite_a=1)[0]
        x = lapack.dtrtrs(R, Q[n:].T @ r)[0]
        U, _, Vt, _ = lapack.dgesdd(R)
        B = Q @ (U @ Vt)
        B[n:] *= -1.0
        return x, B

    def _least_norm_and_null_space(self, J_u: np.ndarray, rhs: np.ndarray) -> tuple[np.ndarray, np.ndarray, int]:
        """Least-norm solution of J_u w = rhs and an orthonormal null-space basis, from one full QR of J_u^T."""
        rows, width = J_u.shape
        # LAPACK directly: numpy's wrappers cost more than the factorisation at this size (29 x 22)
        factors, tau, _, _ = lapack.dgeqrf(J_u.T)
        R = factors[:rows]  # below its diagonal the Householder vectors, which dtrtrs (uplo 'U') never reads
        padded = np.zeros((width, width))
        padded[:, :rows] = factors
        Q = lapack.dorgqr(padded, tau)[0]
        diag = np.abs(R.diagonal())
        rank = int(np.sum(diag > np.abs(J_u).max() * np.finfo(float).eps * max(J_u.shape)))
        if rank == rows:
            # J_u^T = Q1 R1  =>  w = Q1 R1^-T rhs is the least-norm solution
            w = Q[:, :rows] @ lapack.dtrtrs(R, rhs, trans=1)[0]
            return w, Q[:, rows:], rank
        # rank loss (only possible through equality rows): SVD least squares, and the whole null space
        self.warnings["rank_deficient"] += 1
        _, sv, Vt = np.linalg.svd(J_u)
        rank = int(np.sum(sv > sv[0] * 1e-10))
        w = np.linalg.lstsq(J_u, rhs, rcond=1e-10)[0]
        return w, Vt[rank:].T, rank

    def _align(self, N: np.ndarray) -> np.ndarray:
        """Procrustes step: the orthonormal basis of span(N) closest to T0 = [I; 0] (continuous in N)."""
        U, _, Vt, _ = lapack.dgesdd(N.T @ self._T0, full_matrices=False)
        return N @ (U @ Vt)

    def _command_box(self, q: np.ndarray, dq: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Per-joint bounds on the normalised command u: the action box [-1, 1] intersected with the safety bounds.

        The safety bounds are the last net (ROS soft-limit scheme): a velocity bound toward each joint limit
        (gain ``safety_kp``) and, at acceleration level, an acceleration bound that tracks it (gain ``safety_kv``).
        """
        kp = self.cfg.safety_kp
        v_lo = _clip(-kp * (q - self.q_low), self._neg_vel_bar, self.vel_bar)
        v_hi = _clip(-kp * (q - self.q_high), self._neg_vel_bar, self.vel_bar)
        if not self.acceleration_level:
            return v_lo / self.vel_bar, v_hi / self.vel_bar
        kv = self.cfg.safety_kv
        a_lo = _clip(-kv * (dq - v_lo), self._neg_acc_bar, self.acc_bar)
        a_hi = _clip(-kv * (dq - v_hi), self._neg_acc_bar, self.acc_bar)
        return a_lo / self.acc_bar, a_hi / self.acc_bar

    # ------------------------------------------------------------------------------------------ skills
    def joint_acceleration_bounds(self, q: np.ndarray, dq: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The joint accelerations (rad/s^2) the command box allows at (q, dq): the action box and the safety net
        (:meth:`_command_box`), at velocity level as the acceleration that reaches its velocity bounds in one step.
        :meth:`solve` keeps its command in this box, scaling the tangent part where it would leave it: a skill that
        allocates its own acceleration inside it leaves that scaling to the rows' own correction alone."""
        low, high = self._command_box(np.asarray(q, dtype=float), np.asarray(dq, dtype=float))
        if self.acceleration_level:
            return low * self.acc_bar, high * self.acc_bar
        dq = np.asarray(dq, dtype=float)
        return (low * self.vel_bar - dq) / self.dt, (high * self.vel_bar - dq) / self.dt

    def project_joint_acceleration(self, q: np.ndarray, dq: np.ndarray, ddq_desired: np.ndarray) -> np.ndarray:
        """The action whose safe command at (q, dq) is nearest (least squares) to a desired joint acceleration."""
        ddq_desired = np.asarray(ddq_desired, dtype=float)
        if self.acceleration_level:
            u_desired = ddq_desired / self.acc_bar
        else:
            u_desired = (np.asarray(dq, dtype=float) + ddq_desired * self.dt) / self.vel_bar
        return self._project_u(q, dq, u_desired)

    def project_ee_velocity(self, q: np.ndarray, dq: np.ndarray, v_xy_desired: np.ndarray,
                            posture: np.ndarray | None = None, posture_gain: float | None = None,
                            posture_scaling: bool | None = None) -> np.ndarray:
        """The action that best reaches a desired planar EE velocity (robot frame, m/s) at the table height.

        Resolved-rate: dq_d = J^+ [v_x, v_y, k_h (h - z)] + (I - J^+ J) k_p (q_p - q) (posture term against elbow and
        wrist drift), reached with the time constant ``ee_velocity_time_constant``, then projected like
        :meth:`project_joint_acceleration`. ``posture`` (default q0) is the null-space target q_p, ``posture_gain``
        (default the config's ``posture_gain``) its gain k_p in 1/s; ``posture_scaling`` (default the config's)
        whether the posture term yields to the EE motion at the joint-velocity bound.
        """
        q = np.asarray(q, dtype=float)
        dq = np.asarray(dq, dtype=float)
        v_xy = np.asarray(v_xy_desired, dtype=float).reshape(2)
        if not (np.isfinite(v_xy).all() and np.isfinite(q).all() and np.isfinite(dq).all()):
            self.warnings["nonfinite_action"] += 1
            return np.zeros(self.action_dim)
        pos, jac, _ = self.rows.cartesian(q, dq)
        J = jac[0]
        v = np.array([v_xy[0], v_xy[1], self.cfg.height_gain * (self.rows.height - pos[0, 2])])
        # right pseudo-inverse J^+ = J^T (J J^T + eps I)^-1 (the damping only matters at a singularity), applied to
        # v and to J error through one 3 x 3 Cholesky solve with two right-hand sides
        q_p = self.spec.q0 if posture is None else np.asarray(posture, dtype=float).reshape(self.n)
        k_p = self.cfg.posture_gain if posture_gain is None else float(posture_gain)
        error = k_p * (q_p - q)
        rhs = np.empty((3, 2))
        rhs[:, 0] = v
        rhs[:, 1] = J @ error
        z = _spd_solve(J @ J.T + _PINV_DAMPING * _EYE3, rhs)  # positive definite through the damping
        # dq_d = J^+ v + (I - J^+ J) error
        if self.cfg.posture_scaling if posture_scaling is None else posture_scaling:
            dq_desired = self._posture_within_bound(J.T @ z[:, 0], error - J.T @ z[:, 1])
        else:
            dq_desired = J.T @ (z[:, 0] - z[:, 1]) + error
        if self.acceleration_level:
            return self._project_u(q, dq, (dq_desired - dq) / (self.cfg.ee_velocity_time_constant * self.acc_bar),
                                   checked=True)
        return self._project_u(q, dq, dq_desired / self.vel_bar, checked=True)

    def _posture_within_bound(self, task: np.ndarray, posture_term: np.ndarray) -> np.ndarray:
        """``task + s posture_term`` with the largest s in [0, 1] that keeps every joint within the velocity bound
        (the task's joint velocities scaled down too if they alone are beyond it). A posture far from its target
        (after a planned strike, q - q0 reaches 1.4 rad) otherwise drives joints into the bound, where the rows clip
        the EE motion with it: the mallet wandered 0.45 m off a puck coming at the goal centre."""
        over = float(np.max(np.abs(task) / self.vel_bar))
        if over > 1.0:
            return task / over
        moving = np.abs(posture_term) > 1e-12
        room = (np.sign(posture_term[moving]) * self.vel_bar[moving] - task[moving]) / posture_term[moving]
        scale = min(1.0, float(room.min())) if room.size else 1.0
        return task + max(scale, 0.0) * posture_term

    def ee_velocity_action(self, action: np.ndarray, speed_max: float) -> np.ndarray:
        """A learner's planar EE velocity action as an ATACOM action: ``action`` in [-1, 1]^2 (clipped) asks for the
        robot-frame EE velocity ``speed_max * action``, its norm capped at ``speed_max`` (m/s), projected
        (:meth:`project_ee_velocity`) at the command state; a non-finite action asks for rest. The training env's
        wrapper (``control.atacom.envs.EeVelocityAction``) and every agent that plays such a policy map it here."""
        a = np.asarray(action, dtype=float).reshape(2)
        if not np.isfinite(a).all():
            self.warnings["nonfinite_action"] += 1
            a = np.zeros(2)
        return self.project_ee_velocity(self._q, self._dq, _planar_velocity(a, speed_max))

    def ee_velocity_posture_action(self, action: np.ndarray, speed_max: float, posture_joints: tuple[int, ...],
                                   posture_range: float) -> np.ndarray:
        """A learner's planar EE velocity and posture action as an ATACOM action: ``action`` = [v_x, v_y, p_1..p_k]
        in [-1, 1]^(2 + k) (clipped), k = len(``posture_joints``). The first two entries are the EE velocity as in
        :meth:`ee_velocity_action`; the null-space target of :meth:`project_ee_velocity` is q0 with joint
        ``posture_joints[i]`` moved by ``posture_range * p_i`` (rad), clipped into ATACOM's joint position bounds,
        so that the learner chooses the redundant posture the arm strikes from. A non-finite action asks for rest
        (zero velocity, the target q0). The training env's wrapper (``EeVelocityAction`` with a posture) and every
        agent that plays such a policy map it here."""
        joints = list(posture_joints)
        a = np.asarray(action, dtype=float).reshape(2 + len(joints))
        if not np.isfinite(a).all():
            self.warnings["nonfinite_action"] += 1
            a = np.zeros(a.shape)
        posture = self.spec.q0.copy()
        posture[joints] += posture_range * _clip(a[2:], -1.0, 1.0)
        posture = _clip(posture, self.q_low, self.q_high)
        return self.project_ee_velocity(self._q, self._dq, _planar_velocity(a[:2], speed_max), posture=posture)

    def brake_action(self) -> np.ndarray:
        """The ATACOM action toward zero EE velocity at the command state: how a judged hit plays on after the hit
        (curricula.wrappers.JudgedHit) and how a skill trained on such episodes stops (agent.policy_agent)."""
        return self.ee_velocity_action(np.zeros(2), 1.0)

    def _project_u(self, q: np.ndarray, dq: np.ndarray, u_desired: np.ndarray, checked: bool = False) -> np.ndarray:
        q = np.asarray(q, dtype=float)
        dq = np.asarray(dq, dtype=float)
        if not (np.isfinite(u_desired).all() and (checked or (np.isfinite(q).all() and np.isfinite(dq).all()))):
            self.warnings["nonfinite_action"] += 1
            return np.zeros(self.action_dim)
        info = self.solve(q, dq, np.zeros(self.action_dim), intended_u=_clip(u_desired, -1.0, 1.0))
        self._pending = (q.copy(), dq.copy(), info)
        B_u = info.B[: self.n]
        # least squares through the (7 x 7) normal equations; the ridge bounds the coordinate of a direction that
        # barely moves the joints (the pinned height direction), which the clip would cut anyway
        gram = B_u.T @ B_u
        gram.ravel()[self._proj_diag] += _PROJECTION_RIDGE
        rhs = B_u.T @ (u_desired - info.u_aux)
        return _clip(_spd_solve(gram, rhs), -1.0, 1.0)  # positive definite through the ridge
