"""The planned strike of the iiwa14: the posture and joint velocities that send the mallet fastest along a shot line
within the bounds ATACOM enforces, and a joint-space stroke that arrives there.

The hit skill's line stroke (resolved rate from the posture the controller settles in) meets the puck at about
0.85 m/s, whatever speed it asks: its joints clip. The arm is redundant, and other postures at the same contact point
allow up to 2.4 m/s along the shot (docs/experiments/strike-reach.md). This module holds

* the bounds (:class:`ReachBounds`, read from ATACOM's own constraint rows) and the linear program
  :func:`max_ee_speed` (max s subject to J_xy dq = s d, J_z dq = 0 and the joint-velocity box ATACOM allows);
* :class:`StrikeTable`, a fast posture per contact point of a grid over the hit zone (within 0.97 of the best, the
  one nearest to the posture the controller settles in), precomputed offline by ``benchmarks/strike_postures.py``
  (an SLSQP search, far too slow for a 20 ms step) and shipped in ``policies/data/strike_postures.json``;
* :class:`StrikePlanner`: at a contact point and direction, the table's nearest posture moved onto the point (IK that
  keeps the null space), the LP's joint velocities there scaled to the wanted speed, and a cubic joint-space stroke
  (:class:`JointStroke`) from the current state to that posture and velocity at the contact time.
"""

from __future__ import annotations

import json
from collections import OrderedDict
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.optimize import linprog

from arena.kinematics import RobotModel, inverse_kinematics
from arena.specs import robot_spec
from control.atacom.config import AtacomConfig, load_atacom_config
from control.atacom.controller import box_quadratic_minimum
from control.atacom.rows import ConstraintRows

ROBOT = "iiwa14"
#: y -> -y maps q to MIRROR * q (joints 1, 3, 5, 7 turn about z)
MIRROR = np.array([-1.0, 1.0, -1.0, 1.0, -1.0, 1.0, -1.0])
#: the shipped table of best strike postures (benchmarks/strike_postures.py writes it)
STRIKE_TABLE = Path(__file__).resolve().parent / "data" / "strike_postures.json"


@dataclass(frozen=True)
class ReachBounds:
    """The bounds ATACOM enforces on the iiwa14, as the strike computations use them."""

    #: ATACOM's joint-velocity bound: vel_fraction x LIMIT_FRACTION x joint_vel_limit (rad/s)
    v_bar: np.ndarray
    #: ATACOM's joint position rows: centre and half range (LIMIT_FRACTION x limit - joint_pos_margin)
    q_center: np.ndarray
    q_half: np.ndarray
    safety_kp: float
    zeta_joint: float
    link_min: float
    zeta_link: float
    height: float
    ee_x_upper: float | None
    zeta_ee: float
    posture_gain: float
    height_gain: float
    q0: np.ndarray

    @property
    def q_low(self) -> np.ndarray:
        return self.q_center - self.q_half

    @property
    def q_high(self) -> np.ndarray:
        return self.q_center + self.q_half


def reach_bounds(cfg: AtacomConfig | None = None) -> ReachBounds:
    """The bounds of the shipped ATACOM config (or ``cfg``), read from the controller's own constraint rows."""
    cfg = cfg if cfg is not None else load_atacom_config()
    rows = ConstraintRows(RobotModel(ROBOT, gravity=False), cfg)
    return ReachBounds(v_bar=rows.v_bar.copy(), q_center=rows.q_center.copy(), q_half=rows.q_half.copy(),
                       safety_kp=cfg.safety_kp, zeta_joint=cfg.zeta_joint, link_min=rows.link_min,
                       zeta_link=cfg.zeta_link, height=rows.height, ee_x_upper=cfg.ee_x_upper, zeta_ee=cfg.zeta_ee,
                       posture_gain=cfg.posture_gain, height_gain=cfg.height_gain, q0=robot_spec(ROBOT).q0.copy())


@dataclass(frozen=True)
class KinState:
    """EE position and Jacobian, elbow/wrist heights and their Jacobians' z rows at one posture."""

    ee: np.ndarray
    J: np.ndarray
    link_z: np.ndarray
    J_link: np.ndarray


class ArmKinematics:
    """:class:`arena.kinematics.RobotModel` queries at q, the last postures kept (SLSQP asks for the same q in its
    objective, its constraints and their finite differences)."""

    def __init__(self, size: int = 64) -> None:
        self.model = RobotModel(ROBOT, gravity=False)
        self.n = self.model.n
        self._size = size
        self._cache: OrderedDict[bytes, KinState] = OrderedDict()

    def at(self, q: np.ndarray) -> KinState:
        q = np.ascontiguousarray(q, dtype=float)
        key = q.tobytes()
        hit = self._cache.get(key)
        if hit is not None:
            return hit
        m = self.model
        m.set_state(q)
        state = KinState(ee=m.ee_position(), J=m.jacobian(), link_z=m.link_heights(),
                         J_link=np.array([m.jacobian(b)[2] for b in m.link_ids]))
        self._cache[key] = state
        if len(self._cache) > self._size:
            self._cache.popitem(last=False)
        return state


def velocity_box(b: ReachBounds, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The joint velocities ATACOM allows at q: |dq| <= v_bar, and toward a joint limit the tighter of the safety
    net (safety_kp x distance) and the joint row's viability (zeta (x^2 - 1) + 2 x dq / delta <= 0)."""
    q = np.asarray(q, dtype=float)
    x = (q - b.q_center) / b.q_half
    hi = np.minimum(b.v_bar, b.safety_kp * (b.q_high - q))
    lo = np.maximum(-b.v_bar, b.safety_kp * (b.q_low - q))
    ax = np.maximum(np.abs(x), 1e-12)
    viable = b.zeta_joint * b.q_half * (1.0 - x * x) / (2.0 * ax)
    hi = np.where(x > 0.0, np.minimum(hi, viable), hi)
    lo = np.where(x < 0.0, np.maximum(lo, -viable), lo)
    return np.minimum(lo, 0.0), np.maximum(hi, 0.0)


@dataclass(frozen=True)
class SpeedLimit:
    """The LP's answer at one posture: the speed along d, its joint velocities and the joints at a bound."""

    speed: float
    dq: np.ndarray
    binding: tuple[int, ...]


def max_ee_speed(kin: ArmKinematics, b: ReachBounds, q: np.ndarray, d: np.ndarray) -> SpeedLimit:
    """max s s.t. J_xy dq = s d, J_z dq = 0, dq in :func:`velocity_box` and the elbow/wrist rows' viability
    (-J_link_z dq <= zeta_link (z - link_min)); speed 0 where the posture breaks a link row.

    Solved by :func:`_max_speed_active_set` (0.4-0.5 ms against 1.4-2.4 ms for HiGHS through ``scipy.optimize.linprog``,
    which made each stroke's plan the slowest step of a game), by HiGHS where that one does not finish."""
    st = kin.at(q)
    n = kin.n
    lo, hi = velocity_box(b, q)
    b_ub = b.zeta_link * (st.link_z - b.link_min)
    if (b_ub < 0.0).any():
        return SpeedLimit(0.0, np.zeros(n), ())
    # a joint that moves neither the EE nor the links (joint 7 turns the striker about its own axis) is held at 0,
    # so that it is not reported at a bound it does not need
    idle = (np.abs(st.J).max(axis=0) < 1e-12) & (np.abs(st.J_link).max(axis=0) < 1e-12)
    lo, hi = np.where(idle, 0.0, lo), np.where(idle, 0.0, hi)
    d = np.asarray(d, dtype=float)
    solved = _max_speed_active_set(st.J[:, ~idle], st.J_link[:, ~idle], b_ub, lo[~idle], hi[~idle], d)
    if solved is not None:
        speed, dq = solved[0], np.zeros(n)
        dq[~idle] = solved[1]
    else:
        speed, dq = _max_speed_highs(st.J, st.J_link, b_ub, lo, hi, d)
        if speed is None:
            return SpeedLimit(0.0, np.zeros(n), ())
    dq = np.clip(dq, lo, hi)
    scale = np.maximum(np.maximum(hi, -lo), 1e-12)
    binding = tuple(int(i) + 1 for i in np.flatnonzero((np.minimum(hi - dq, dq - lo) < 1e-7 * scale) & ~idle))
    return SpeedLimit(speed, dq, binding)


def _max_speed_highs(J: np.ndarray, J_link: np.ndarray, b_ub: np.ndarray, lo: np.ndarray, hi: np.ndarray,
                     d: np.ndarray) -> tuple[float | None, np.ndarray]:
    """:func:`max_ee_speed`'s LP by HiGHS: (speed, dq), or (None, zeros) where it finds no optimum."""
    n = J.shape[1]
    c = np.zeros(n + 1)
    c[-1] = -1.0
    A_eq = np.zeros((3, n + 1))
    A_eq[:, :n] = J
    A_eq[:2, n] = -d
    A_ub = np.zeros((len(b_ub), n + 1))
    A_ub[:, :n] = -J_link
    res = linprog(c, A_ub=A_ub, b_ub=b_ub, A_eq=A_eq, b_eq=np.zeros(3),
                  bounds=[*zip(lo, hi, strict=True), (0.0, None)], method="highs")
    if res.status != 0:
        return None, np.zeros(n)
    return float(res.x[n]), res.x[:n]


def _max_speed_active_set(J: np.ndarray, J_link: np.ndarray, b_ub: np.ndarray, lo: np.ndarray, hi: np.ndarray,
                          d: np.ndarray, max_iterations: int = 60) -> tuple[float, np.ndarray] | None:
    """:func:`max_ee_speed`'s LP in the joints' own coordinates: dq = s u + N z with J u = (d, 0) (least norm) and N
    a basis of J's null space, so the equalities hold for every (s, z) and what is left is max s s.t. G (s, z) <= h:
    the joint box and the link rows, h >= 0, so (s, z) = 0 is feasible. The primal active-set (simplex) method in
    inequality form walks from there: it moves along the objective projected onto the active rows' null space up to
    the first blocking row, and where the objective lies in the active rows' span it drops the lowest-indexed row
    with a negative multiplier (Bland's rule: no cycling at the degenerate start), or stops there: the optimum.
    (s, dq), or None where J loses rank or the walk does not finish."""
    k = J.shape[1]
    Q, R = np.linalg.qr(J.T, mode="complete")
    if k <= 3 or np.abs(np.diag(R[:3])).min() < 1e-9:
        return None
    u = Q[:, :3] @ np.linalg.solve(R[:3].T, np.array([d[0], d[1], 0.0]))
    N = Q[:, 3:]
    basis = np.hstack([u[:, None], N])  # dq = basis @ (s, z)
    link = -J_link @ basis
    G = np.vstack([basis, -basis, link, -np.eye(1, basis.shape[1])])
    h = np.concatenate([hi, -lo, b_ub, [0.0]])
    norms = np.linalg.norm(G, axis=1)
    keep = norms > 1e-12
    if (h[~keep] < 0.0).any():
        return None
    G, h = G[keep] / norms[keep, None], h[keep] / norms[keep]
    width = G.shape[1]
    c = np.zeros(width)
    c[0] = 1.0
    x = np.zeros(width)
    active: list[int] = []
    inactive = np.ones(len(G), dtype=bool)
    for _ in range(max_iterations):
        if active:
            A = G[active]
            # the active rows stay independent (each one enters with a positive rate along a step that keeps the
            # others), so their Gram matrix is regular
            multipliers = np.linalg.solve(A @ A.T, A @ c)
            step = c - A.T @ multipliers
        else:
            multipliers, step = np.zeros(0), c.copy()
        if float(np.abs(step).max()) <= 1e-10:
            negative = [row for row, m in zip(active, multipliers, strict=True) if m < -1e-10]
            if not negative:
                x = _to_vertex(G, h, x, active, inactive)
                return float(x[0]), basis @ x
            leaving = min(negative)
            active.remove(leaving)
            inactive[leaving] = True
            continue
        blocked = _first_blocking_row(G, h, x, step, inactive)
        if blocked is None:
            return None  # unbounded: the joint box bounds s, so only by round-off
        t, entering = blocked
        x = x + t * step
        active.append(entering)
        inactive[entering] = False
    return None


def _first_blocking_row(G: np.ndarray, h: np.ndarray, x: np.ndarray, step: np.ndarray,
                        inactive: np.ndarray) -> tuple[float, int] | None:
    """The ratio test of a step from x along ``step``: (how far, which inactive row of G x <= h stops it first; of
    rows that stop it at once the lowest-indexed, Bland's rule), or None where no row does."""
    rate = G @ step
    blocking = np.flatnonzero((rate > 1e-12) & inactive)
    if blocking.size == 0:
        return None
    ratios = np.maximum(h[blocking] - G[blocking] @ x, 0.0) / rate[blocking]
    t = float(ratios.min())
    return t, int(blocking[np.flatnonzero(ratios <= t + 1e-14)].min())


def _to_vertex(G: np.ndarray, h: np.ndarray, x: np.ndarray, active: list[int], inactive: np.ndarray) -> np.ndarray:
    """From an optimum on a face of G x <= h (the objective lies in the span of the ``active`` rows), a vertex of
    that face: along the face's null space, whose steps keep the active rows and so the objective, up to the next
    row, until the active rows fix x. A vertex, like the simplex's answer, is where the most joints are at a bound."""
    width = G.shape[1]
    while len(active) < width:
        A = G[active]
        null = np.linalg.svd(A, full_matrices=True)[2][len(active):] if active else np.eye(width)
        step = null[0]
        blocked = _first_blocking_row(G, h, x, step, inactive)
        if blocked is None:
            step = -step
            blocked = _first_blocking_row(G, h, x, step, inactive)
        if blocked is None:
            break
        t, entering = blocked
        x = x + t * step
        active.append(entering)
        inactive[entering] = False
    return x


class StrikeTable:
    """A fast strike posture at each point of a grid of puck centres (robot frame), for the shot toward the
    opponent's goal centre: :meth:`nearest` gives the posture of the grid point nearest to a puck position."""

    def __init__(self, path: str | Path = STRIKE_TABLE) -> None:
        path = Path(path)
        try:
            raw = json.loads(path.read_text())
            rows = raw["rows"]
            self.pucks = np.array([r["puck_robot"] for r in rows], dtype=float).reshape(-1, 2)
            self.postures = np.array([r["q"] for r in rows], dtype=float).reshape(len(rows), -1)
            self.velocities = np.array([r["dq"] for r in rows], dtype=float).reshape(self.postures.shape)
            self.speeds = np.array([r["lp_speed"] for r in rows], dtype=float)
        except (OSError, ValueError, KeyError, TypeError) as exc:
            raise ValueError(f"strike table {path}: not a table of benchmarks/strike_postures.py ({exc})") from None
        if len(rows) == 0 or self.postures.shape[1] != robot_spec(ROBOT).n_joints:
            raise ValueError(f"strike table {path}: no rows, or postures not of the {ROBOT}'s joints")

    def nearest(self, puck: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
        """The posture, the LP's joint velocities and the LP speed of the grid point nearest to ``puck``
        (robot-frame x, y)."""
        i = int(np.argmin(np.sum((self.pucks - np.asarray(puck, dtype=float)[:2]) ** 2, axis=1)))
        return self.postures[i].copy(), self.velocities[i].copy(), float(self.speeds[i])


@dataclass(frozen=True)
class JointStroke:
    """A cubic (Hermite) joint path from (q_start, dq_start) at t = 0 to (q_contact, dq_contact) at t = duration."""

    q_start: np.ndarray
    dq_start: np.ndarray
    q_contact: np.ndarray
    dq_contact: np.ndarray
    duration: float
    #: the EE speed along the shot at the contact (m/s)
    speed: float

    def reference(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q, dq, ddq) of the path at time t (clamped to [0, duration])."""
        T = self.duration
        s = min(max(t / T, 0.0), 1.0)
        p0, m0, p1, m1 = self.q_start, self.dq_start * T, self.q_contact, self.dq_contact * T
        h00, h10, h01, h11 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s, -2 * s**3 + 3 * s**2, s**3 - s**2
        d00, d10, d01, d11 = 6 * s**2 - 6 * s, 3 * s**2 - 4 * s + 1, -6 * s**2 + 6 * s, 3 * s**2 - 2 * s
        a00, a10, a01, a11 = 12 * s - 6, 6 * s - 4, -12 * s + 6, 6 * s - 2
        q = h00 * p0 + h10 * m0 + h01 * p1 + h11 * m1
        dq = (d00 * p0 + d10 * m0 + d01 * p1 + d11 * m1) / T
        ddq = (a00 * p0 + a10 * m0 + a01 * p1 + a11 * m1) / T**2
        return q, dq, ddq

    def peak_acceleration_ratio(self, bound: np.ndarray) -> float:
        """The largest |ddq_i| / bound_i of the path (a cubic's acceleration is linear in t: its ends)."""
        a0 = self.reference(0.0)[2]
        a1 = self.reference(self.duration)[2]
        return float(np.max(np.maximum(np.abs(a0), np.abs(a1)) / np.asarray(bound, dtype=float)))


#: task-space weights of :func:`prioritised_acceleration` against the joints' 1: across the shot and the height
#: first (the shot's direction), along the shot next (its speed and timing)
ACROSS_WEIGHT = 1e6
ALONG_WEIGHT = 1e4


def prioritised_acceleration(J: np.ndarray, task: np.ndarray, joint: np.ndarray, d: np.ndarray, low: np.ndarray,
                             high: np.ndarray) -> np.ndarray:
    """The joint acceleration inside [low, high] that best meets the EE acceleration ``task`` (x, y, z; minus the
    J-dot dq bias) through J, across the shot direction ``d`` and in height before along it, and the joint
    acceleration ``joint`` with what is left.

    Unbounded, this is J^+ task + (I - J^+ J) joint to within the weights. Where a joint would leave the command
    box (ATACOM's safety net caps a joint's acceleration near its velocity bound), ATACOM scales the whole command,
    and the EE leaves its line; here the other joints take over what they can (saturation in the null space) and
    what no joint can give is lost along the shot, where it delays the stroke, not across it, where it turns the
    shot."""
    d = np.asarray(d, dtype=float)
    rotate = np.array([[d[0], d[1], 0.0], [-d[1], d[0], 0.0], [0.0, 0.0, 1.0]])  # rows: along, across, z
    weight = np.array([ALONG_WEIGHT, ACROSS_WEIGHT, ACROSS_WEIGHT])
    A = rotate @ J
    b = rotate @ task
    H = A.T @ (weight[:, None] * A)
    H.ravel()[:: H.shape[0] + 1] += 1.0
    g = A.T @ (weight * b) + joint
    return box_quadratic_minimum(H, g, low, high)


class StrikePlanner:
    """Plans a :class:`JointStroke` for a contact point and shot direction (robot frame), within ``bounds``."""

    def __init__(self, bounds: ReachBounds, table: StrikeTable | None = None) -> None:
        self.b = bounds
        self.table = table if table is not None else StrikeTable()
        self.kin = ArmKinematics()

    def contact_posture(self, puck: np.ndarray, contact: np.ndarray, d: np.ndarray) -> tuple[np.ndarray, SpeedLimit]:
        """The table's posture for ``puck`` moved onto the EE point ``contact`` (x, y; at the table height) and the LP
        limit along ``d`` there."""
        q_seed, _, _ = self.table.nearest(puck)
        target = np.array([contact[0], contact[1], self.b.height])
        # position-only IK from the table's posture keeps its redundant posture (to first order)
        q, _ = inverse_kinematics(self.kin.model, target, q_seed, iterations=20, damping=1e-6, tolerance=1e-5)
        q = np.clip(q, self.b.q_low, self.b.q_high)
        return q, max_ee_speed(self.kin, self.b, q, np.asarray(d, dtype=float))

    def ee(self, q: np.ndarray) -> np.ndarray:
        """The EE position at q (robot frame)."""
        return self.kin.at(q).ee

    def stroke(self, q: np.ndarray, dq: np.ndarray, q_contact: np.ndarray, limit: SpeedLimit, speed: float,
               duration: float) -> JointStroke:
        """The stroke from (q, dq) to ``q_contact`` with the LP's joint velocities scaled to ``speed`` (at most the
        LP's) at ``duration`` s."""
        speed = float(min(speed, limit.speed))
        dq_contact = limit.dq * (speed / limit.speed) if limit.speed > 0.0 else np.zeros_like(limit.dq)
        return JointStroke(np.asarray(q, dtype=float).copy(), np.asarray(dq, dtype=float).copy(),
                           np.asarray(q_contact, dtype=float).copy(), dq_contact, float(duration), speed)
