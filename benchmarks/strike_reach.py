"""The iiwa14's strike reach: how fast can the mallet move toward the opponent's goal at a contact point of the hit
zone, with every joint inside the velocity bound ATACOM enforces, the EE at table height and the joints inside
their position limits? And what puck speed would that give?

    nice -n 19 python benchmarks/strike_reach.py [--nx 6] [--ny 7] [--starts 8] [--seed 0] [--json PATH]

The grid is of puck centres in the hit zone (world x in [-0.7, -0.2], |y| <= 0.39, robot 1's frame); the shot
direction d runs from the puck to the centre of the opponent's goal (``policies.geometry.GOAL``) and the mallet
(the EE, at ``ee_desired_height``) touches the puck ``R_CONTACT`` behind it on that line. At each point:

* **script posture**: the posture the shipped controller settles in there: the resolved-rate law of
  ``AtacomController.project_ee_velocity`` (J^+ with the height term, null-space pull toward q0 at
  ``posture_gain``) integrated from q0 while a P law (the skills' ``move``) takes the EE to the contact point;
* **LP max** at a posture q: max s over (dq, s) subject to J_xy dq = s d, J_z dq = 0 and the joint-velocity box the
  controller allows at q (:func:`velocity_box`: ATACOM's v_bar = ``vel_fraction`` x ``LIMIT_FRACTION`` x
  ``joint_vel_limit``, i.e. 0.9 x 0.95 = 0.855 of the spec's limit, narrowed near a joint limit by the viability of
  the joint rows and the safety net), and the elbow/wrist height rows' viability (``scipy.optimize.linprog``);
* **best posture**: the LP max over the redundant postures with the EE at the contact point (SLSQP over (q, dq, s)
  from seeded IK starts, then from the neighbours' and the mirror point's best postures), joints within ATACOM's
  position bound and elbow/wrist above its height bound;
* **line / clipped**: the resolved-rate request at the script posture, dq_d = J^+ [v d, 0] + the posture and
  height terms (what the hit skill's stroke asks for): the largest v it keeps inside the velocity box (the
  speed the stroke reaches on its line), and for a 3 m/s request (``hit_speed``'s bound) the EE velocity that
  clipping it joint by joint gives: its speed along d, its angle from d and its vertical part (which ATACOM's
  height rows do not allow, so the arm gets less than this along d);
* **x cap**: the speed along d that ATACOM's EE x-upper row allows there (its viability: v_x <= zeta_ee
  (ee_x_upper - x)), a bound of the controller's config, not of the arm.

A 1-D collision (puck at rest, mallet much heavier, restitution e of the mallet-puck contact read from the scene's
MJCF, :func:`contact_restitution`) turns a mallet speed v into a puck speed (1 + e) v. The run is deterministic
(seeded starts, HiGHS, SLSQP) and takes well under a minute on one core.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
from scipy.optimize import minimize

if not __package__:  # run as a script: benchmarks/arena.py would shadow the arena package, so the root goes first
    sys.path[0] = str(Path(__file__).resolve().parents[1])

from arena.frames import Frame  # noqa: E402
from arena.kinematics import inverse_kinematics  # noqa: E402
from arena.mjcf import scene_xml  # noqa: E402
from arena.specs import CONTROL_DT, robot_spec  # noqa: E402
from policies.geometry import GOAL, R_CONTACT  # noqa: E402
from policies.strike import (  # noqa: E402, F401  (re-exported: the bounds and the LP live in policies.strike)
    MIRROR,
    ROBOT,
    ArmKinematics,
    KinState,
    ReachBounds,
    SpeedLimit,
    max_ee_speed,
    reach_bounds,
    velocity_box,
)

#: the hit task's puck start region in the world frame (arena.tasks.ranges.HIT_IIWA: x in [-0.7, -0.2], |y| <= 0.39105)
WORLD_X_RANGE = (-0.7, -0.2)
Y_MAX = 0.39
#: the resolved-rate request of the clipped stroke (m/s; the hit skill's hit_speed is bounded by 3.0)
MAX_REQUEST = 3.0
#: the skills' approach law (policies.geometry.move as the hit skill calls it: gain 5 1/s, approach_speed 1 m/s)
APPROACH_GAIN, APPROACH_SPEED = 5.0, 1.0
#: the damping of project_ee_velocity's pseudo-inverse (it only matters at a singularity)
PINV_DAMPING = 1e-8
#: the puck speeds issue 31 asks of a trained strike (m/s): median, p90
TARGET_PUCK_SPEEDS = (2.0, 2.5)


def resolved_rate(kin: ArmKinematics, b: ReachBounds, q: np.ndarray, v_xy: np.ndarray) -> np.ndarray:
    """project_ee_velocity's desired joint velocity: J^+ [v_x, v_y, k_h (h - z)] + (I - J^+ J) k_p (q0 - q)."""
    st = kin.at(q)
    J = st.J
    v = np.array([v_xy[0], v_xy[1], b.height_gain * (b.height - st.ee[2])])
    error = b.posture_gain * (b.q0 - q)
    z = np.linalg.solve(J @ J.T + PINV_DAMPING * np.eye(3), np.stack([v, J @ error], axis=1))
    return J.T @ (z[:, 0] - z[:, 1]) + error


def settled_posture(kin: ArmKinematics, b: ReachBounds, target: np.ndarray, steps: int = 600) -> np.ndarray:
    """The posture the shipped controller settles in with the EE at ``target``: from q0, the skills' P law toward
    the point (gain 5 1/s, at most 1 m/s) through :func:`resolved_rate`, clipped to the velocity box, integrated at
    the control step until the EE and the null-space pull are at rest."""
    q = b.q0.copy()
    for _ in range(steps):
        v = APPROACH_GAIN * (target[:2] - kin.at(q).ee[:2])
        speed = float(np.hypot(*v))
        if speed > APPROACH_SPEED:
            v *= APPROACH_SPEED / speed
        lo, hi = velocity_box(b, q)
        q = q + CONTROL_DT * np.clip(resolved_rate(kin, b, q, v), lo, hi)
    return q


@dataclass(frozen=True)
class ClippedStroke:
    """The resolved-rate stroke at one posture: the speed it keeps on its line, and what clipping a larger request
    joint by joint gives (speed along d, direction error, vertical EE speed)."""

    line_speed: float
    request: float
    speed: float
    direction_error_deg: float
    vertical_speed: float


def clipped_resolved_rate(kin: ArmKinematics, b: ReachBounds, q: np.ndarray, d: np.ndarray,
                          request: float = MAX_REQUEST) -> ClippedStroke:
    """The resolved-rate request dq_d(v) = a + v u at q (a: the posture and height terms): the largest v whose
    request stays inside the velocity box (the stroke keeps its line), and the EE velocity w = J clip(dq_d(request))
    that clipping joint by joint gives: its speed along d, its angle from d and its vertical part."""
    st = kin.at(q)
    lo, hi = velocity_box(b, q)
    a = resolved_rate(kin, b, q, np.zeros(2))
    u = resolved_rate(kin, b, q, np.asarray(d, dtype=float)) - a
    safe_u = np.where(u == 0.0, 1.0, u)
    room = np.where(u > 0.0, (hi - a) / safe_u, np.where(u < 0.0, (lo - a) / safe_u, np.inf))
    w = st.J @ np.clip(a + request * u, lo, hi)
    along = float(w[:2] @ d)
    across = float(w[0] * d[1] - w[1] * d[0])
    return ClippedStroke(float(max(room.min(), 0.0)), float(request), along,
                         math.degrees(math.atan2(abs(across), along)), float(w[2]))


def x_cap(b: ReachBounds, contact: np.ndarray, d: np.ndarray) -> float:
    """The speed along d that ATACOM's EE x-upper row allows at the contact point (inf without that row)."""
    if b.ee_x_upper is None or d[0] <= 0.0:
        return math.inf
    return b.zeta_ee * (b.ee_x_upper - float(contact[0])) / float(d[0])


def _feasible(kin: ArmKinematics, b: ReachBounds, q: np.ndarray, target: np.ndarray) -> bool:
    st = kin.at(q)
    return bool(np.linalg.norm(st.ee - target) < 1e-6 and (q >= b.q_low - 1e-9).all() and (q <= b.q_high + 1e-9).all()
                and (st.link_z >= b.link_min - 1e-9).all())


def refine_posture(kin: ArmKinematics, b: ReachBounds, target: np.ndarray, d: np.ndarray, q_start: np.ndarray,
                   near: np.ndarray | None = None, speed_floor: float = 0.0) -> np.ndarray | None:
    """A local maximum of the LP speed over postures with the EE at ``target``, from ``q_start``: SLSQP over
    x = (q, dq, s) (maximise s; EE position, J_xy dq = s d and J_z dq = 0 as equalities; the velocity box's
    limit-side bounds, the link heights and their viability as inequalities). With ``near``: instead the posture
    nearest to it (least |q - near|^2) whose LP speed is at least ``speed_floor``. None where it ends infeasible
    (or, with ``near``, below the floor)."""
    n = kin.n
    d3 = np.array([d[0], d[1], 0.0])
    eye = np.eye(n)
    h = 1e-7

    def split(x: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
        return x[:n], x[n:2 * n], float(x[-1])

    def jdq_derivatives(q: np.ndarray, dq: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        st = kin.at(q)
        base, base_l = st.J @ dq, st.J_link @ dq
        dJ, dJl = np.empty((3, n)), np.empty((len(st.link_z), n))
        for i in range(n):
            sp = kin.at(q + h * eye[i])
            dJ[:, i] = (sp.J @ dq - base) / h
            dJl[:, i] = (sp.J_link @ dq - base_l) / h
        return dJ, dJl

    def eq(x: np.ndarray) -> np.ndarray:
        q, dq, s = split(x)
        st = kin.at(q)
        return np.r_[st.ee - target, st.J @ dq - s * d3]

    def eq_jac(x: np.ndarray) -> np.ndarray:
        q, dq, _ = split(x)
        st = kin.at(q)
        dJ, _ = jdq_derivatives(q, dq)
        out = np.zeros((6, 2 * n + 1))
        out[:3, :n] = st.J
        out[3:, :n] = dJ
        out[3:, n:2 * n] = st.J
        out[3:, -1] = -d3
        return out

    def ineq(x: np.ndarray) -> np.ndarray:
        q, dq, _ = split(x)
        st = kin.at(q)
        xn = (q - b.q_center) / b.q_half
        return np.r_[b.safety_kp * (b.q_high - q) - dq, dq - b.safety_kp * (b.q_low - q),
                     b.zeta_joint * (1.0 - xn * xn) - 2.0 * xn * dq / b.q_half,
                     st.link_z - b.link_min, b.zeta_link * (st.link_z - b.link_min) + st.J_link @ dq]

    def ineq_jac(x: np.ndarray) -> np.ndarray:
        q, dq, _ = split(x)
        st = kin.at(q)
        _, dJl = jdq_derivatives(q, dq)
        xn = (q - b.q_center) / b.q_half
        nl = len(st.link_z)
        out = np.zeros((3 * n + 2 * nl, 2 * n + 1))
        out[:n, :n], out[:n, n:2 * n] = -b.safety_kp * eye, -eye
        out[n:2 * n, :n], out[n:2 * n, n:2 * n] = b.safety_kp * eye, eye
        out[2 * n:3 * n, :n] = np.diag((-2.0 * b.zeta_joint * xn - 2.0 * dq / b.q_half) / b.q_half)
        out[2 * n:3 * n, n:2 * n] = np.diag(-2.0 * xn / b.q_half)
        out[3 * n:3 * n + nl, :n] = st.J_link
        out[3 * n + nl:, :n] = b.zeta_link * st.J_link + dJl
        out[3 * n + nl:, n:2 * n] = st.J_link
        return out

    q_start = np.clip(q_start, b.q_low, b.q_high)
    start = max_ee_speed(kin, b, q_start, d)
    x0 = np.r_[q_start, start.dq, start.speed]
    bounds = [*zip(b.q_low, b.q_high, strict=True), *zip(-b.v_bar, b.v_bar, strict=True), (speed_floor, 10.0)]
    if near is None:
        def objective(x: np.ndarray) -> float:
            return -float(x[-1])

        def gradient(x: np.ndarray) -> np.ndarray:
            return np.r_[np.zeros(2 * n), -1.0]
    else:
        def objective(x: np.ndarray) -> float:
            return float(np.sum((x[:n] - near) ** 2))

        def gradient(x: np.ndarray) -> np.ndarray:
            return np.r_[2.0 * (x[:n] - near), np.zeros(n + 1)]
    res = minimize(objective, x0, jac=gradient, method="SLSQP", bounds=bounds,
                   constraints=[{"type": "eq", "fun": eq, "jac": eq_jac},
                                {"type": "ineq", "fun": ineq, "jac": ineq_jac}],
                   options={"maxiter": 300, "ftol": 1e-10})
    q = np.clip(res.x[:n], b.q_low, b.q_high)
    if not _feasible(kin, b, q, target):
        # SLSQP's last iterate may sit a little off the point: one IK polish from there, then the check again
        q, _ = inverse_kinematics(kin.model, target, q, iterations=50, tolerance=1e-9)
        q = np.clip(q, b.q_low, b.q_high)
        if not _feasible(kin, b, q, target):
            return None
    if near is not None and max_ee_speed(kin, b, q, d).speed < speed_floor - 1e-6:
        return None
    return q


def nearest_posture(kin: ArmKinematics, b: ReachBounds, target: np.ndarray, d: np.ndarray, reference: np.ndarray,
                    speed: float, starts: Sequence[np.ndarray]) -> np.ndarray | None:
    """The posture nearest to ``reference`` (joint-space distance) among those found from ``starts`` with the EE
    at ``target`` and an LP speed of at least ``speed`` along d; None where no start gets there."""
    found = [q for q in (refine_posture(kin, b, target, d, q0, near=reference, speed_floor=speed) for q0 in starts)
             if q is not None]
    return min(found, key=lambda q: float(np.linalg.norm(q - reference))) if found else None


def least_norm_line_speed(kin: ArmKinematics, b: ReachBounds, q: np.ndarray, d: np.ndarray) -> float:
    """The speed along d of the least-norm joint velocity J^+ [v d, 0] (no posture term) kept inside the velocity
    box: what a resolved-rate stroke at posture q would reach on its line."""
    st = kin.at(q)
    lo, hi = velocity_box(b, q)
    u = st.J.T @ np.linalg.solve(st.J @ st.J.T + PINV_DAMPING * np.eye(3), np.array([d[0], d[1], 0.0]))
    safe_u = np.where(u == 0.0, 1.0, u)
    room = np.where(u > 1e-12, hi / safe_u, np.where(u < -1e-12, lo / safe_u, np.inf))
    return float(room.min())


def rod_tilt_deg(kin: ArmKinematics, q: np.ndarray) -> float:
    """The striker rod's angle from straight down (link 7's z axis, along which the rod runs to the EE), degrees."""
    kin.model.set_state(np.asarray(q, dtype=float))
    axis = kin.model.data.xmat[kin.model.link_ids[0]].reshape(3, 3)[:, 2]
    return math.degrees(math.acos(float(np.clip(-axis[2], -1.0, 1.0))))


def narrowed_joints(b: ReachBounds, q: np.ndarray) -> list[int]:
    """The joints (1-based) whose velocity box at q is narrower than v_bar on some side (near a position limit)."""
    lo, hi = velocity_box(b, q)
    return [int(i) + 1 for i in np.flatnonzero((hi < b.v_bar - 1e-9) | (lo > -b.v_bar + 1e-9))]


def ik_seeds(kin: ArmKinematics, b: ReachBounds, target: np.ndarray, rng: np.random.Generator,
             count: int) -> list[np.ndarray]:
    """Up to ``count`` postures with the EE at ``target``: the repository's IK from random postures (uniform in
    the inner 80 % of the position bound), kept where it converges inside the position bound and the link rows."""
    seeds: list[np.ndarray] = []
    for _ in range(6 * count):
        if len(seeds) >= count:
            break
        q_init = b.q_center + 0.8 * b.q_half * rng.uniform(-1.0, 1.0, kin.n)
        q, ok = inverse_kinematics(kin.model, target, q_init, iterations=100, tolerance=1e-9)
        if ok and _feasible(kin, b, q, target):
            seeds.append(q)
    return seeds


@dataclass(frozen=True)
class ContactPoint:
    """One grid point: the puck (world and robot frame), the shot direction and the EE target at contact."""

    puck_world: np.ndarray
    puck: np.ndarray
    direction: np.ndarray
    ee: np.ndarray


def contact_points(b: ReachBounds, nx: int = 6, ny: int = 7, x_range: tuple[float, float] = WORLD_X_RANGE,
                   y_range: tuple[float, float] = (-Y_MAX, Y_MAX)) -> list[ContactPoint]:
    """The grid of puck centres (``nx`` x ``ny``, the ends included, y fastest; world x in ``x_range``, y in
    ``y_range``: by default the hit zone)."""
    frame = Frame(1)
    xs = np.linspace(*x_range, nx) if nx > 1 else np.array([float(np.mean(x_range))])
    ys = np.linspace(*y_range, ny) if ny > 1 else np.array([float(np.mean(y_range))])
    points = []
    for xw in xs:
        for yw in ys:
            world = np.array([float(xw), float(yw)])
            puck = frame.point_to_robot(world)
            d = (GOAL - puck) / np.linalg.norm(GOAL - puck)
            ee = np.r_[puck - R_CONTACT * d, b.height]
            points.append(ContactPoint(world, puck, d, ee))
    return points


def contact_restitution() -> float:
    """The normal restitution of the mallet-puck contact in the scene's MJCF: both geoms' solref (time constant,
    damping ratio zeta), mixed by their solmix (equal priorities), as a damped spring's e = exp(-pi zeta / sqrt(1 -
    zeta^2)); the mallet-puck contact has no solimp override, so the impedance scales stiffness and damping alike."""
    model = mujoco.MjModel.from_xml_string(scene_xml(ROBOT))
    ids = [model.geom(robot_spec(ROBOT).prefix(1) + "mallet").id, model.geom("puck").id]
    if model.geom_priority[ids[0]] != model.geom_priority[ids[1]]:
        solref = model.geom_solref[ids[int(model.geom_priority[ids[1]] > model.geom_priority[ids[0]])]]
    else:
        mix = model.geom_solmix[ids]
        weight = mix / mix.sum() if mix.sum() > 0 else np.full(2, 0.5)
        solref = weight @ model.geom_solref[ids]
    if solref[0] <= 0.0:
        raise ValueError(f"solref {solref} is in stiffness/damping form; the damping ratio is not read from it")
    zeta = float(solref[1])
    if zeta >= 1.0:
        return 0.0
    return math.exp(-math.pi * zeta / math.sqrt(1.0 - zeta * zeta))


def puck_speed(mallet_speed: float, restitution: float) -> float:
    """The 1-D collision: puck at rest, mallet much heavier: the puck leaves at (1 + e) x the mallet's speed."""
    return (1.0 + restitution) * mallet_speed


def _rounded(q: np.ndarray) -> list[float]:
    return [round(float(v), 6) for v in q]


def quantiles(values: Sequence[float]) -> dict[str, float]:
    """min, p10, median, p90 and max (finite values only)."""
    v = np.asarray([x for x in values if math.isfinite(x)], dtype=float)
    if v.size == 0:
        return {}
    return {k: round(float(np.quantile(v, p)), 4)
            for k, p in (("min", 0.0), ("p10", 0.1), ("median", 0.5), ("p90", 0.9), ("max", 1.0))}


def grid_neighbours(points: Sequence[ContactPoint]) -> list[tuple[list[int], int | None]]:
    """For each grid point: the indices of its (up to 4) grid neighbours and of its mirror point (y -> -y)."""
    def key(p: ContactPoint) -> tuple[float, float]:
        return round(float(p.puck_world[0]), 6), round(float(p.puck_world[1]), 6) + 0.0

    index = {key(p): i for i, p in enumerate(points)}
    xs = sorted({k[0] for k in index})
    ys = sorted({k[1] for k in index})
    out = []
    for p in points:
        x, y = key(p)
        kx, ky = xs.index(x), ys.index(y)
        others = [index[(xs[a], ys[c])] for a, c in ((kx - 1, ky), (kx + 1, ky), (kx, ky - 1), (kx, ky + 1))
                  if 0 <= a < len(xs) and 0 <= c < len(ys)]
        out.append((others, index.get((x, round(-y, 6) + 0.0))))
    return out


def best_postures(kin: ArmKinematics, b: ReachBounds, points: Sequence[ContactPoint], starts: int,
                  rng: np.random.Generator) -> tuple[list[np.ndarray], list[np.ndarray], list[float]]:
    """Per point: the script posture, the best posture found (:func:`refine_posture` from the script posture and
    ``starts`` seeded IK starts, then from the grid neighbours' and the mirror point's best postures) and its LP
    speed along the point's direction."""
    around = grid_neighbours(points)
    script_q = [settled_posture(kin, b, p.ee) for p in points]
    best_q = list(script_q)
    best_speed = [max_ee_speed(kin, b, q, p.direction).speed for q, p in zip(script_q, points, strict=True)]

    def improve(i: int, candidates: Sequence[np.ndarray]) -> None:
        p = points[i]
        for q_start in candidates:
            q = refine_posture(kin, b, p.ee, p.direction, q_start)
            if q is None:
                continue
            s = max_ee_speed(kin, b, q, p.direction).speed
            if s > best_speed[i] + 1e-9:
                best_q[i], best_speed[i] = q, s

    for i, p in enumerate(points):
        improve(i, [script_q[i], *ik_seeds(kin, b, p.ee, rng, starts)])
    # continuation: each point also starts from its grid neighbours' and its mirror point's best postures (a local
    # search from a random start may miss the family its neighbour found); two sweeps reach two cells away
    for _ in range(2):
        for i in range(len(points)):
            others, mirror = around[i]
            candidates = [best_q[j] for j in others if best_speed[j] > best_speed[i] + 1e-9]
            if mirror is not None and best_speed[mirror] > best_speed[i] + 1e-9:
                candidates.append(MIRROR * best_q[mirror])
            improve(i, candidates)
    return script_q, best_q, best_speed


def nearest_fast_postures(kin: ArmKinematics, b: ReachBounds, points: Sequence[ContactPoint],
                          script_q: Sequence[np.ndarray], best_q: Sequence[np.ndarray], best_speed: Sequence[float],
                          floors: Sequence[float], sweeps: int, mirror: bool) -> list[np.ndarray | None]:
    """Per point: the posture nearest to its script posture whose LP speed is at least ``floors[i]`` (None where
    none is found, or where the best posture is slower than the floor). Searched from the best posture, the script
    posture and three points between them, then in ``sweeps`` sweeps from the grid neighbours' answers (with
    ``mirror``, the mirror point's too)."""
    around = grid_neighbours(points)
    found: list[np.ndarray | None] = [None] * len(points)

    def closer(i: int, candidates: Sequence[np.ndarray]) -> None:
        if best_speed[i] < floors[i] or not candidates:
            return
        p = points[i]
        q = nearest_posture(kin, b, p.ee, p.direction, script_q[i], floors[i], candidates)
        current = found[i]
        if q is not None and (current is None or np.linalg.norm(q - script_q[i])
                              < np.linalg.norm(current - script_q[i]) - 1e-9):
            found[i] = q

    for i in range(len(points)):
        closer(i, [best_q[i], *(script_q[i] + t * (best_q[i] - script_q[i]) for t in (0.25, 0.5, 0.75)),
                   script_q[i]])
    for _ in range(sweeps):
        for i in range(len(points)):
            others, twin = around[i]
            candidates = [q for q in (found[j] for j in others) if q is not None]
            if mirror and twin is not None and found[twin] is not None:
                candidates.append(MIRROR * found[twin])
            closer(i, candidates)
    return found


def strike_reach(nx: int = 6, ny: int = 7, starts: int = 8, seed: int = 0) -> dict[str, Any]:
    """The reach of every grid point and the summary (JSON-ready; see the module docstring)."""
    b = reach_bounds()
    kin = ArmKinematics()
    e = contact_restitution()
    rng = np.random.default_rng(seed)
    points = contact_points(b, nx, ny)
    script_q, best_q, best_speed = best_postures(kin, b, points, starts, rng)

    # the postures nearest to the script posture that allow issue 31's puck speeds
    near = {target: nearest_fast_postures(kin, b, points, script_q, best_q, best_speed,
                                          [target / (1.0 + e)] * len(points), sweeps=2, mirror=True)
            for target in TARGET_PUCK_SPEEDS}

    rows = []
    for i, p in enumerate(points):
        script = max_ee_speed(kin, b, script_q[i], p.direction)
        best = max_ee_speed(kin, b, best_q[i], p.direction)
        clipped = clipped_resolved_rate(kin, b, script_q[i], p.direction)
        cap = x_cap(b, p.ee, p.direction)
        nearest: dict[str, Any] = {}
        for target in TARGET_PUCK_SPEEDS:
            q_near = near[target][i]
            nearest[str(target)] = None if q_near is None else {
                "q": _rounded(q_near), "lp_speed": round(max_ee_speed(kin, b, q_near, p.direction).speed, 4),
                "distance": round(float(np.linalg.norm(q_near - script_q[i])), 4),
                "max_joint_change": round(float(np.abs(q_near - script_q[i]).max()), 4)}
        rows.append({
            "puck_world": _rounded(p.puck_world), "puck_robot": _rounded(p.puck), "ee_robot": _rounded(p.ee),
            "direction": _rounded(p.direction),
            "direction_deg": round(math.degrees(math.atan2(p.direction[1], p.direction[0])), 3),
            "script": {"q": _rounded(script_q[i]), "lp_speed": round(script.speed, 4), "binding": list(script.binding),
                       "dq": _rounded(script.dq), "rod_tilt_deg": round(rod_tilt_deg(kin, script_q[i]), 2),
                       "narrowed": narrowed_joints(b, script_q[i])},
            "best": {"q": _rounded(best_q[i]), "lp_speed": round(best.speed, 4), "binding": list(best.binding),
                     "dq": _rounded(best.dq),
                     "distance_from_script": round(float(np.linalg.norm(best_q[i] - script_q[i])), 4),
                     "link_z": _rounded(kin.at(best_q[i]).link_z),
                     "rod_tilt_deg": round(rod_tilt_deg(kin, best_q[i]), 2), "narrowed": narrowed_joints(b, best_q[i]),
                     "least_norm_line_speed": round(least_norm_line_speed(kin, b, best_q[i], p.direction), 4)},
            "nearest_for_puck_speed": nearest,
            "line_speed": round(clipped.line_speed, 4),
            "clipped": {"speed": round(clipped.speed, 4), "request": clipped.request,
                        "direction_error_deg": round(clipped.direction_error_deg, 3),
                        "vertical_speed": round(clipped.vertical_speed, 4)},
            "x_cap": round(cap, 4) if math.isfinite(cap) else None,
            "best_capped": round(min(best.speed, cap), 4),
            "puck_speed": {"script": round(puck_speed(script.speed, e), 4),
                           "best": round(puck_speed(best.speed, e), 4),
                           "best_capped": round(puck_speed(min(best.speed, cap), e), 4),
                           "line": round(puck_speed(clipped.line_speed, e), 4)},
        })
    return {"robot": ROBOT, "grid": {"nx": nx, "ny": ny, "world_x": list(WORLD_X_RANGE), "y_max": Y_MAX},
            "starts": starts, "seed": seed, "restitution": round(e, 6),
            "bounds": {"v_bar": _rounded(b.v_bar), "v_bar_fraction_of_spec": round(float(
                b.v_bar[0] / robot_spec(ROBOT).joint_vel_limit[1][0]), 6), "q_low": _rounded(b.q_low),
                "q_high": _rounded(b.q_high), "link_min": b.link_min, "ee_x_upper": b.ee_x_upper,
                "zeta_ee": b.zeta_ee},
            "rows": rows, "summary": summarize(rows, e)}


def summarize(rows: Sequence[dict[str, Any]], restitution: float) -> dict[str, Any]:
    """Quantiles over the grid of each speed and the shares of points where a best-posture (or x-capped) stroke
    sends the puck at issue 31's speeds; the mirror gap (|best(x, y) - best(x, -y)|, 0 for an exact search)."""
    def column(get: Any) -> list[float]:
        return [float(get(r)) if get(r) is not None else math.nan for r in rows]

    out: dict[str, Any] = {
        "script_lp": quantiles(column(lambda r: r["script"]["lp_speed"])),
        "best_lp": quantiles(column(lambda r: r["best"]["lp_speed"])),
        "line": quantiles(column(lambda r: r["line_speed"])),
        "clipped": quantiles(column(lambda r: r["clipped"]["speed"])),
        "best_capped": quantiles(column(lambda r: r["best_capped"])),
        "best_over_script": quantiles([r["best"]["lp_speed"] / r["script"]["lp_speed"] for r in rows
                                       if r["script"]["lp_speed"] > 0]),
    }
    for target in TARGET_PUCK_SPEEDS:
        mallet = target / (1.0 + restitution)
        out[f"share_best_for_{target}"] = round(float(np.mean([r["best"]["lp_speed"] >= mallet for r in rows])), 4)
        out[f"share_best_capped_for_{target}"] = round(float(np.mean([r["best_capped"] >= mallet for r in rows])), 4)
        out[f"share_script_for_{target}"] = round(float(np.mean([r["script"]["lp_speed"] >= mallet for r in rows])), 4)
        out[f"mallet_for_{target}"] = round(mallet, 4)
        found = [r["nearest_for_puck_speed"][str(target)] for r in rows]
        found = [f for f in found if f is not None]
        out[f"nearest_for_{target}"] = {"points": len(found),
                                         "distance": quantiles([f["distance"] for f in found]),
                                         "max_joint_change": quantiles([f["max_joint_change"] for f in found])}
    lookup = {tuple(r["puck_world"]): r["best"]["lp_speed"] for r in rows}
    mirrors = {(x, y): (x, round(-y, 6) + 0.0) for x, y in lookup}
    gaps = [abs(s - lookup[mirrors[k]]) for k, s in lookup.items() if mirrors[k] in lookup]
    out["mirror_gap_max"] = round(max(gaps), 4) if gaps else None
    return out


def table(result: dict[str, Any]) -> str:
    """The printed table: one line per grid point, then the quantiles and the puck speeds."""
    head = (f"{'puck x':>6} {'y':>6} {'dir°':>6} | {'script LP':>9} {'best LP':>7} {'line':>6} | "
            f"{'clipped':>7} {'err°':>5} {'vz':>6} | {'x cap':>6} {'best∧cap':>8} | {'puck line':>9} {'best':>6} "
            f"{'best∧cap':>8} | best binds")
    lines = [head, "-" * len(head)]
    for r in result["rows"]:
        cap = r["x_cap"] if r["x_cap"] is not None else math.inf
        c, ps = r["clipped"], r["puck_speed"]
        lines.append(
            f"{r['puck_world'][0]:6.2f} {r['puck_world'][1]:6.2f} {r['direction_deg']:6.1f} | "
            f"{r['script']['lp_speed']:9.3f} {r['best']['lp_speed']:7.3f} {r['line_speed']:6.3f} | "
            f"{c['speed']:7.3f} {c['direction_error_deg']:5.1f} {c['vertical_speed']:6.3f} | {cap:6.2f} "
            f"{r['best_capped']:8.3f} | {ps['line']:9.3f} {ps['best']:6.3f} {ps['best_capped']:8.3f} | "
            f"{r['best']['binding']}")
    s = result["summary"]
    lines.append("")
    lines.append(f"{'quantiles over the grid (m/s)':<30} {'min':>6} {'p10':>6} {'median':>6} {'p90':>6} {'max':>6}")
    for key, label in (("script_lp", "script-posture LP"), ("best_lp", "best-posture LP"),
                       ("line", "resolved-rate line"), ("clipped", "clipped 3 m/s request, along d"),
                       ("best_capped", "best LP within ATACOM's x cap"), ("best_over_script", "best / script (ratio)")):
        q = s[key]
        lines.append(f"{label:<30} " + " ".join(f"{q[k]:6.3f}" for k in ("min", "p10", "median", "p90", "max")))
    e = result["restitution"]
    lines.append("")
    lines.append(f"restitution e = {e:.4f}: puck speed = {1 + e:.4f} x mallet speed")
    for target in TARGET_PUCK_SPEEDS:
        lines.append(f"puck {target} m/s needs mallet {s[f'mallet_for_{target}']:.3f} m/s: share of points, script "
                     f"posture {s[f'share_script_for_{target}']:.3f}, best posture "
                     f"{s[f'share_best_for_{target}']:.3f}, best within the x cap "
                     f"{s[f'share_best_capped_for_{target}']:.3f}")
    for target in TARGET_PUCK_SPEEDS:
        near = s[f"nearest_for_{target}"]
        if near["points"]:
            lines.append(f"nearest posture for a {target} m/s puck ({near['points']} points): joint-space distance "
                         f"from the script posture median {near['distance']['median']:.3f} rad (max "
                         f"{near['distance']['max']:.3f}), largest joint change median "
                         f"{near['max_joint_change']['median']:.3f} rad (max {near['max_joint_change']['max']:.3f})")
    lines.append(f"mirror gap of the best-posture search (max |best(x, y) - best(x, -y)|): {s['mirror_gap_max']}")
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--nx", type=int, default=6, help="grid points along world x in [-0.7, -0.2]")
    parser.add_argument("--ny", type=int, default=7, help="grid points along y in [-0.39, 0.39]")
    parser.add_argument("--starts", type=int, default=8, help="seeded IK starts of the posture search per point")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", default=None)
    args = parser.parse_args(argv)
    if args.nx < 1 or args.ny < 1 or args.starts < 0:
        raise SystemExit("--nx and --ny must be positive, --starts non-negative")
    start = time.perf_counter()
    result = strike_reach(args.nx, args.ny, args.starts, args.seed)
    wall = time.perf_counter() - start
    print(f"{ROBOT} strike reach: {args.nx} x {args.ny} contact points, {args.starts} starts, seed {args.seed}; "
          f"{wall:.0f} s")
    print(table(result))
    if args.json:
        write_json(result, args.json)


def write_json(result: dict[str, Any], path: str | Path) -> None:
    """Write the result as indented JSON (no timing in it: a rerun writes the same file)."""
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w") as fh:
        json.dump(result, fh, indent=2)
        fh.write("\n")


if __name__ == "__main__":
    main()
