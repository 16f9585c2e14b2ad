"""Scripted (model-based) base skills: home, defend, counter-attack, hit, prepare.

Every skill computes a target in task space (the EE's planar position and a feed-forward velocity, robot frame),
turns it into a desired EE velocity with a saturated P law, and asks the shared ATACOM controller for the nearest
safe action (``ctrl.project_ee_velocity``): the constraint handling stays in one place, the skills only plan.

Geometry (robot frame): own goal line x = 0.536, centre line 1.51; the EE is kept inside ``REACH`` (a little inside
ATACOM's own rows, x in [0.604, 1.3], |y| <= 0.45) so that targets are reachable and the projection does not have
to fight them. Contact distance between mallet and puck centres is ``R_CONTACT``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from arena.specs import MALLET, PUCK
from control.puck_filter import (
    GOAL_HALF,
    X_CENTER,
    X_OPP_RIM,
    X_OWN_RIM,
    Y_RIM,
    PuckModel,
    predict_positions,
    rollout_many,
    time_to_line,
)
from policies.skill import Skill, SkillContext

R_CONTACT = MALLET.radius + PUCK.radius
#: EE box the skills plan in (x_min, x_max, |y| max)
REACH = (0.62, 1.27, 0.44)
GOAL = np.array([X_OPP_RIM + PUCK.radius, 0.0])
#: the arena's nominal puck motion model (a filter's may carry a damping estimate)
NOMINAL_PUCK = PuckModel()


def norm(v: np.ndarray) -> float:
    """Euclidean length of a short vector (math.hypot: a tenth of np.linalg.norm's overhead at this size)."""
    return math.hypot(*v)


def unit(v: np.ndarray) -> np.ndarray:
    n = norm(v)
    return v / n if n > 1e-9 else np.array([1.0, 0.0])


def clamp_reach(p: np.ndarray) -> np.ndarray:
    return np.array([np.clip(p[0], REACH[0], REACH[1]), np.clip(p[1], -REACH[2], REACH[2])])


def in_reach(p: np.ndarray, tol: float = 1e-6) -> bool:
    return bool(REACH[0] - tol <= p[0] <= REACH[1] + tol and abs(p[1]) <= REACH[2] + tol)


def move(ctx: SkillContext, target: np.ndarray, v_ff: np.ndarray | None = None, gain: float = 6.0,
         v_max: float = 1.0, posture: np.ndarray | None = None, posture_gain: float | None = None) -> np.ndarray:
    """ATACOM action that drives the EE toward ``target`` (clamped into reach) with a feed-forward velocity."""
    target = clamp_reach(np.asarray(target, dtype=float))
    v = gain * (target - ctx.ee[:2])
    if v_ff is not None:
        v = v + v_ff
    speed = norm(v)
    if speed > v_max:
        v *= v_max / speed
    return ctx.ctrl.project_ee_velocity(ctx.q, ctx.dq, v, posture=posture, posture_gain=posture_gain)


def strike_velocity(ctx: SkillContext, v_xy: np.ndarray, headroom: float) -> np.ndarray:
    """ATACOM action for a planar EE velocity that keeps its direction at speed: the joint velocity is the
    limit-weighted least-norm solution (each joint moves in proportion to its velocity bound, so no single joint
    saturates first), scaled as a whole to at most ``headroom`` of the bounds. The plain resolved rate lets the
    projection clip the saturated joint, which bends the stroke off its line at 0.8 m/s and above."""
    q, dq = ctx.q, ctx.dq
    ctrl = ctx.ctrl
    pos, jac, _ = ctrl.rows.cartesian(q, dq)
    J = jac[0]
    v = np.array([v_xy[0], v_xy[1], ctrl.cfg.height_gain * (ctrl.rows.height - pos[0, 2])])
    w = ctrl.vel_bar**2
    dq_d = (w[:, None] * J.T) @ np.linalg.solve((J * w) @ J.T + 1e-8 * np.eye(3), v)
    ratio = float(np.max(np.abs(dq_d) / ctrl.vel_bar))
    if ratio > headroom:
        dq_d *= headroom / ratio
    ddq = (dq_d - dq) / ctrl.cfg.ee_velocity_time_constant
    return ctrl.project_joint_acceleration(q, dq, ddq)


def posture_pull(q: np.ndarray, target: np.ndarray, gain: float, rate: float) -> dict:
    """``project_ee_velocity`` keyword arguments for a null-space pull toward ``target`` with ``gain`` (1/s), the
    gain lowered so that the pull asks no joint for more than ``rate`` rad/s (0: no limit). A fast null-space motion
    needs large joint accelerations, and the projection then loses the EE height (measured: 2-4 cm off the table
    height when switching between the q0 family and the strike postures at full gain)."""
    err = float(np.abs(np.asarray(target) - q).max())
    if rate > 0.0 and gain * err > rate:
        gain = rate / err
    return {"posture": target, "posture_gain": gain}


def bank_direction(start: np.ndarray, target: np.ndarray, side: float, e_n: float = 0.76,
                   e_t: float = 0.84) -> np.ndarray:
    """Direction to shoot from ``start`` so that, after one bounce on the long rim at y = side * Y_RIM, the puck
    reaches ``target``. The rim keeps e_t of the tangential and e_n of the normal velocity, so the path's slope
    after the bounce is (e_n / e_t) times the slope before."""
    ratio = e_n / e_t
    wall = side * Y_RIM
    dx = float(target[0] - start[0])
    if dx <= 1e-6:
        return unit(target - start)
    slope = (abs(wall - start[1]) + abs(wall - target[1]) / ratio) / dx
    return unit(np.array([1.0, side * slope]))


@dataclass
class Shot:
    """A planned shot: unit direction from the puck and the kind ('direct', 'bank+', 'bank-'); ``aim_y``: the point
    of the goal mouth a direct shot aims at."""

    direction: np.ndarray
    kind: str
    aim_y: float = 0.0


class OpponentTracker:
    """History of the opponent's observed EE (x, y) and a periodic fit of its y for a short look-ahead.

    ``predict(dt)`` fits y(t) = c + a cos(w t) + b sin(w t) over the last ``window`` samples for w on a grid and
    keeps the best fit; when the fit is poor (RMS residual > ``fit_tolerance``) or there is too little history, it
    extrapolates the last velocity for at most 0.3 s. x is the recent mean (an opponent guarding its goal), or with
    ``fit_x`` fitted the same way when that fit is good.
    """

    OMEGAS = np.linspace(1.0, 6.0, 21)

    def __init__(self, window: int = 40, fit_tolerance: float = 0.005, fit_x: bool = True,
                 min_samples: int = 20) -> None:
        #: samples needed before a fit is tried (at 50 Hz: 0.4 s)
        self.min_samples = min_samples
        #: fit x the same way (an opponent that also moves along the table); else x is the recent mean
        self.fit_x = fit_x
        self.window = window
        self.fit_tolerance = fit_tolerance
        #: [s] age of the observations: predictions are made this much further ahead
        self.latency = 0.0
        #: least-squares operators by window sample times (kept across resets: they depend on the times only)
        self._design_cache: dict[bytes, tuple[np.ndarray, np.ndarray]] = {}
        self.reset()

    def reset(self) -> None:
        self.t: list[float] = []
        self.xy: list[np.ndarray] = []
        self._fit: tuple | None = None
        self._fit_x_cache: tuple | None = None
        self._recent: tuple | None = None

    def update(self, t: float, xy: np.ndarray | None) -> None:
        if xy is None or not np.isfinite(xy).all():
            return
        self.t.append(float(t))
        self.xy.append(np.asarray(xy, dtype=float)[:2].copy())
        if len(self.t) > self.window:
            del self.t[0], self.xy[0]
        self._fit = None
        self._fit_x_cache = None
        self._recent = None

    @property
    def known(self) -> bool:
        return bool(self.t)

    @property
    def reliable(self) -> bool:
        """The periodic fit explains the recent history (``predict`` is more than an extrapolation)."""
        w, rms, _ = self._fit_y()
        return w is not None and rms < self.fit_tolerance

    def _fit_y(self) -> tuple:
        if self._fit is None:
            self._fit, self._fit_x_cache = self._periodic_fits()
        return self._fit

    def _fit_x(self) -> tuple:
        if self._fit_x_cache is None:
            self._fit, self._fit_x_cache = self._periodic_fits()
        return self._fit_x_cache

    def _designs(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The (k, n, 3) designs [1, cos wt, sin wt] for all frequencies and their lightly damped least-squares
        operators (k, 3, n), cached by sample times: the agent samples every control step, so the relative times of
        a full window repeat and the operators are computed once."""
        key = np.round(t, 9).tobytes()
        cached = self._design_cache.get(key)
        if cached is None:
            wt = self.OMEGAS[:, None] * t[None, :]
            A = np.stack([np.ones_like(wt), np.cos(wt), np.sin(wt)], axis=2)
            AtA = np.einsum("kni,knj->kij", A, A) + 1e-9 * np.eye(3)
            cached = (A, np.linalg.solve(AtA, A.transpose(0, 2, 1)))
            if len(self._design_cache) > 64:
                self._design_cache.clear()
            self._design_cache[key] = cached
        return cached

    def _periodic_fits(self) -> tuple[tuple, tuple]:
        """For y and x: (w, rms, coef) of the best fit c + a cos(w t) + b sin(w t) over the grid OMEGAS (all
        frequencies and both coordinates in one batched least-squares solve)."""
        none: tuple = (None, np.inf, None)
        if len(self.t) < self.min_samples:
            return none, none
        t = np.asarray(self.t) - self.t[-1]
        values = np.asarray(self.xy)  # (n, 2)
        A, op = self._designs(t)
        coef = op @ values  # (k, 3, 2)
        rms = np.sqrt(np.mean((A @ coef - values) ** 2, axis=1))  # (k, 2)
        fits = []
        for axis in (1, 0):
            k = int(np.argmin(rms[:, axis]))
            fits.append((float(self.OMEGAS[k]), float(rms[k, axis]), coef[k, :, axis]))
        return fits[0], fits[1]

    def _recent_motion(self) -> tuple:
        """(mean x of the last 10 samples, last y, last y velocity), cached until the next sample."""
        if self._recent is None:
            xy = np.asarray(self.xy)
            vy = 0.0
            if len(self.t) >= 2:
                vy = float((xy[-1, 1] - xy[-2, 1]) / max(self.t[-1] - self.t[-2], 1e-3))
            self._recent = (float(xy[-10:, 0].mean()), float(xy[-1, 1]), vy)
        return self._recent

    def predict(self, dt: float) -> np.ndarray:
        """Opponent (x, y) ``dt`` seconds after the last sample."""
        return self.predict_many(np.array([dt]))[0]

    def predict_many(self, dts: np.ndarray) -> np.ndarray:
        """Opponent (x, y) at each of ``dts`` (s after the last sample, plus ``latency``), shape (k, 2)."""
        dts = np.asarray(dts, dtype=float) + self.latency
        x, y_last, vy = self._recent_motion()
        w, rms, coef = self._fit_y()
        out = np.empty((len(dts), 2))
        out[:, 0] = x
        if self.fit_x:
            wx, rms_x, cx = self._fit_x()
            if wx is not None and rms_x < self.fit_tolerance:
                out[:, 0] = cx[0] + cx[1] * np.cos(wx * dts) + cx[2] * np.sin(wx * dts)
        if w is not None and rms < self.fit_tolerance:
            out[:, 1] = coef[0] + coef[1] * np.cos(w * dts) + coef[2] * np.sin(w * dts)
        else:
            out[:, 1] = y_last + vy * np.minimum(dts, 0.3)
        return out


def shot_clearance(puck: np.ndarray, d: np.ndarray, speed: float, tracker: OpponentTracker, delay: float,
                   min_speed: float = 0.15, model: PuckModel = NOMINAL_PUCK) -> float:
    """Distance (m) by which a puck shot from ``puck`` along ``d`` at ``speed`` m/s, ``delay`` s from now, passes
    the opponent's mallet (its predicted position), minus the contact distance (< 0: blocked). The passage is
    checked at several points from 0.15 m before the mallet's x to the goal line: a slow puck (about 0.5 m/s
    there) takes 0.3-0.4 s over that stretch, time enough for the mallet to come across. -1 when the shot does
    not reach the mallet's x within 2.5 s or the goal line at ``min_speed`` (too slow)."""
    opp_now = tracker.predict(0.0)
    line = float(opp_now[0]) - R_CONTACT
    pred = time_to_line(puck, d * speed, line, horizon=2.5, model=model)
    if pred is None:
        return -1.0
    # a shot that dies before the goal line (long banks) is no shot either
    end = time_to_line(puck, d * speed, X_OPP_RIM - 0.05, horizon=3.0, model=model)
    if end is None or norm(end.velocity) < min_speed:
        return -1.0
    start = time_to_line(puck, d * speed, line - 0.15, horizon=2.5, model=model)
    t0 = pred.t if start is None else start.t
    times = np.sort(np.linspace(t0, end.t, 6))
    gaps = predict_positions(puck, d * speed, times, model=model) - tracker.predict_many(delay + times)
    return float(np.sqrt((gaps**2).sum(axis=1)).min()) - R_CONTACT


def direct_shot_clearances(puck: np.ndarray, directions: np.ndarray, speeds: np.ndarray, tracker: OpponentTracker,
                           delays: np.ndarray, min_speed: float = 0.15, damping: float = NOMINAL_PUCK.damping
                           ) -> np.ndarray:
    """:func:`shot_clearance` of K shots at once (directions (K, 2), speeds and delays (K,)) for paths that meet
    no rim before the goal line, i.e. direct shots at the goal mouth: closed-form flight times and positions, one
    batched opponent prediction. The timed hit evaluates 15 of them every approach step."""
    c = damping
    x, y = float(puck[0]), float(puck[1])
    vx, vy = directions[:, 0] * speeds, directions[:, 1] * speeds
    moving = vx > 1e-9
    safe_vx = np.where(moving, vx, 1.0)

    def reach(line: float, horizon: float) -> tuple[np.ndarray, np.ndarray]:
        gap = line - x
        if abs(gap) < 1e-12:
            return np.zeros(len(vx)), np.ones(len(vx), dtype=bool)
        arg = 1.0 - c * gap / safe_vx
        ok = moving & (gap > 0.0) & (arg > 1e-12)
        t = -np.log(np.where(ok, arg, 1.0)) / c
        return t, ok & (t <= horizon)

    line = float(tracker.predict(0.0)[0]) - R_CONTACT
    t_pred, ok_pred = reach(line, 2.5)
    t_end, ok_end = reach(X_OPP_RIM - 0.05, 3.0)
    ok = ok_pred & ok_end & (speeds * np.exp(-c * t_end) >= min_speed)
    t_start, ok_start = reach(line - 0.15, 2.5)
    t0 = np.where(ok_start, t_start, t_pred)
    lo, hi = np.minimum(t0, t_end), np.maximum(t0, t_end)
    times = lo[:, None] + (hi - lo)[:, None] * np.linspace(0.0, 1.0, 6)[None, :]  # (K, 6)
    travel = (1.0 - np.exp(-c * times)) / c
    opp = tracker.predict_many((delays[:, None] + times).ravel()).reshape(len(vx), 6, 2)
    dist = np.hypot(x + vx[:, None] * travel - opp[..., 0], y + vy[:, None] * travel - opp[..., 1])
    return np.where(ok, dist.min(axis=1) - R_CONTACT, -1.0)


def plan_shot(puck: np.ndarray, ee: np.ndarray, opponent: np.ndarray | None, bank: bool = True,
              block_margin: float = 0.02, bank_cost: float = 0.6) -> Shot:
    """Pick direct or bank shot at the goal: feasible pre-hit point, small turn from the EE's side, not blocked by
    the opponent's mallet (its current position)."""
    options = [Shot(unit(GOAL - puck), "direct")]
    if bank:
        options += [Shot(bank_direction(puck, GOAL, 1.0), "bank+"), Shot(bank_direction(puck, GOAL, -1.0), "bank-")]
    best, best_cost = options[0], math.inf
    for shot in options:
        d = shot.direction
        pre = puck - d * (R_CONTACT + 0.08)
        cost = 0.0 if shot.kind == "direct" else bank_cost
        if not in_reach(pre, tol=0.02):
            cost += 2.0 + norm(pre - clamp_reach(pre)) * 10
        # coming from the wrong side costs a detour around the puck
        approach = unit(puck - ee[:2])
        cost += 0.3 * (1.0 - float(approach @ d))
        if opponent is not None and shot.kind == "direct":
            # distance of the opponent mallet from the straight path
            rel = opponent - puck
            along = float(rel @ d)
            if along > 0:
                lateral = abs(float(rel[0] * d[1] - rel[1] * d[0]))
                if lateral < R_CONTACT + block_margin:
                    cost += 1.0
        if cost < best_cost:
            best, best_cost = shot, cost
    return best


# ---------------------------------------------------------------------------------------------------- strike postures
#: Grid of the strike-posture table: shot angle (rad, from +x), EE x, EE y (robot frame)
POSTURE_ANGLES = (-0.5, 0.0, 0.5)
POSTURE_XS = (0.75, 0.95, 1.15)
POSTURE_YS = (-0.3, 0.0, 0.3)
#: iiwa14 postures (joint 1 negative family) with a high EE speed along the shot direction: per grid point, the
#: best of seeded null-space IK restarts by the LP max of the EE speed along the direction (planar normal and z
#: velocity 0, |dq| <= ATACOM's joint velocity bound), taken as the minimum over the point and +-0.1 m along the
#: line, all of ATACOM's position rows satisfied. At the q0 family the same LP gives 0.6-1.1 m/s along +x, here
#: 1.2-1.9 m/s. Ordered [angle][x][y]; the other family is the mirror image (y, angle and joints 1/3/5/7 negated).
STRIKE_POSTURES = np.array([
    [-0.993, 0.772, -0.163, -1.007, 0.991, 1.582, -0.299],
    [-0.749, 0.776, 0.028, -0.994, 0.843, 1.632, -0.26],
    [-0.479, 0.904, 0.164, -1.018, 0.909, 1.539, -0.26],
    [-0.89, 0.877, 0.072, -0.881, 0.914, 1.243, -0.166],
    [-0.629, 0.882, 0.058, -0.885, 0.932, 1.344, -0.26],
    [-0.398, 0.986, 0.178, -0.899, 0.995, 1.261, -0.26],
    [-0.702, 1.043, 0.137, -0.704, 0.902, 0.906, -0.059],
    [-0.551, 1.057, 0.225, -0.751, 0.925, 0.979, -0.059],
    [-0.325, 1.147, 0.322, -0.736, 0.974, 0.902, -0.059],
    [-0.84, 0.752, -0.279, -0.853, 0.915, 1.63, -0.448],
    [-0.664, 0.819, -0.151, -0.931, 0.958, 1.715, -0.448],
    [-0.479, 0.904, 0.164, -1.018, 0.909, 1.539, -0.26],
    [-0.701, 0.933, -0.193, -0.562, 0.889, 1.419, -0.328],
    [-0.617, 0.927, 0.065, -0.767, 0.885, 1.398, -0.331],
    [-0.398, 0.986, 0.178, -0.899, 0.995, 1.261, -0.26],
    [-0.702, 1.043, 0.137, -0.704, 0.902, 0.906, -0.059],
    [-0.551, 1.057, 0.225, -0.751, 0.925, 0.979, -0.059],
    [-0.325, 1.147, 0.322, -0.736, 0.974, 0.902, -0.059],
    [-0.584, 0.7, -0.64, -0.916, 1.025, 1.644, -0.159],
    [-0.195, 0.723, -0.551, -0.69, 0.83, 1.783, -0.173],
    [-0.299, 0.99, -0.032, -0.637, 0.922, 1.736, -0.106],
    [-0.174, 0.781, -0.899, -0.888, 1.106, 1.312, -0.067],
    [-0.158, 0.832, -0.531, -0.598, 0.904, 1.493, -0.173],
    [-0.251, 1.057, -0.037, -0.544, 0.977, 1.448, -0.106],
    [-0.702, 1.043, 0.137, -0.704, 0.902, 0.906, -0.059],
    [-0.551, 1.057, 0.225, -0.751, 0.925, 0.979, -0.059],
    [-0.325, 1.147, 0.322, -0.736, 0.974, 0.902, -0.059],
]).reshape(3, 3, 3, 7)
_MIRROR = np.array([-1.0, 1.0, -1.0, 1.0, -1.0, 1.0, -1.0])


def _interp_weights(grid: tuple[float, ...], v: float) -> tuple[int, float]:
    v = float(np.clip(v, grid[0], grid[-1]))
    i = min(int(np.searchsorted(grid, v, side="right")) - 1, len(grid) - 2)
    return i, (v - grid[i]) / (grid[i + 1] - grid[i])


def strike_posture(point: np.ndarray, direction: np.ndarray, family: float = 1.0) -> np.ndarray:
    """Null-space posture target for a strike from ``point`` along ``direction`` (trilinear in the table, clipped
    to its grid); ``family`` +1: joint 1 negative (best for y >= 0), -1: the mirror image."""
    y = float(point[1]) * family
    ang = math.atan2(float(direction[1]), float(direction[0])) * family
    ia, wa = _interp_weights(POSTURE_ANGLES, ang)
    ix, wx = _interp_weights(POSTURE_XS, float(point[0]))
    iy, wy = _interp_weights(POSTURE_YS, y)
    q = np.zeros(7)
    for da, fa in ((0, 1 - wa), (1, wa)):
        for dx, fx in ((0, 1 - wx), (1, wx)):
            for dy, fy in ((0, 1 - wy), (1, wy)):
                q += fa * fx * fy * STRIKE_POSTURES[ia + da, ix + dx, iy + dy]
    return q if family > 0 else q * _MIRROR


# ---------------------------------------------------------------------------------------------------- skills
class HomeSkill(Skill):
    """Return to the ready pose (x_home) and wait there; done when close and slow."""

    name = "home"

    def __init__(self, x_home: float = 0.68, y_home: float = 0.0, speed: float = 0.8, tolerance: float = 0.03,
                 posture_rate: float = 0.0) -> None:
        super().__init__()
        #: > 0: the pull back toward q0 asks no joint for more than this (rad/s); 0: the controller's default pull
        self.posture_rate = posture_rate
        self.target = np.array([x_home, y_home])
        self.speed = speed
        self.tolerance = tolerance

    def act(self, ctx: SkillContext) -> np.ndarray:
        self.steps += 1
        if norm(ctx.ee[:2] - self.target) < self.tolerance and norm(ctx.ee_velocity) < 0.1:
            self._done = True
        pull = {}
        if self.posture_rate > 0.0:
            pull = posture_pull(ctx.q, ctx.ctrl.spec.q0, ctx.ctrl.cfg.posture_gain, self.posture_rate)
        return move(ctx, self._clear_target(ctx), gain=4.0, v_max=self.speed, **pull)

    def _clear_target(self, ctx: SkillContext) -> np.ndarray:
        """The home target, unless a slow puck lies on the way there: then hold (or step back from a puck that is
        too close) instead of sweeping it along, e.g. a puck just prepared and still rolling."""
        pos, vel = ctx.puck.state()
        ee = ctx.ee[:2]
        if norm(vel) > 1.0:
            return self.target
        path = self.target - ee
        length = norm(path)
        if length < 1e-6:
            return self.target
        along = float(np.clip((pos - ee) @ path / (length * length), 0.0, 1.0))
        if norm(ee + along * path - pos) > R_CONTACT + 0.05:
            return self.target
        away = ee - pos
        if norm(away) < R_CONTACT + 0.04:
            return ee + unit(away) * 0.05
        return ee


class DefendSkill(Skill):
    """Intercept on the defence line and take the speed out of the puck: at arrival the mallet gives way along
    the puck's direction (a soft catch), then holds; done when the puck is slow or leaves."""

    name = "defend"

    def __init__(self, line_x: float = 0.80, catch_time: float = 0.1, catch_ratio: float = 0.35,
                 done_speed: float = 0.15, leave_speed: float = 0.6, max_time: float = 3.0,
                 speed: float = 1.2) -> None:
        super().__init__()
        self.leave_speed = leave_speed
        self.line_x = line_x
        self.catch_time = catch_time
        self.catch_ratio = catch_ratio
        self.done_speed = done_speed
        self.max_time = max_time
        self.speed = speed
        self.contact = False

    def start(self, ctx: SkillContext) -> None:
        super().start(ctx)
        self.contact = False

    @property
    def stroke_active(self) -> bool:
        return not self._done

    def act(self, ctx: SkillContext) -> np.ndarray:
        self.steps += 1
        pos, vel = ctx.puck.state()
        gap = norm(pos - ctx.ee[:2]) - R_CONTACT
        if gap < 0.01:
            self.contact = True
        speed = norm(vel)
        if (self.contact and (speed < self.done_speed or vel[0] > self.leave_speed)) or self.elapsed > self.max_time:
            self._done = True
        if self.contact or vel[0] > -0.05:
            # after the catch: stay put (a moving mallet would re-launch the puck)
            return move(ctx, ctx.ee[:2], gain=2.0, v_max=0.3)
        # the puck centre meets the mallet one contact distance in front of the defence line
        pred = ctx.puck.time_to_line(self.line_x + R_CONTACT, horizon=2.5)
        if pred is None:
            return move(ctx, np.array([self.line_x, pos[1]]), v_max=self.speed)
        meet = np.array([self.line_x, float(pred.position[1])])
        if pred.t < self.catch_time:
            # give way: at contact the mallet moves with catch_ratio of the puck velocity (less relative speed,
            # less rebound); now it must be that far ahead of the meeting point
            v_ff = self.catch_ratio * pred.velocity
            return move(ctx, meet - v_ff * pred.t, v_ff=v_ff, gain=8.0, v_max=self.speed)
        return move(ctx, meet - self.catch_ratio * pred.velocity * self.catch_time, v_max=self.speed)


class CounterAttackSkill(Skill):
    """Intercept the incoming puck and shoot it back at the opponent's goal (direct or bank): the contact normal
    is chosen so that the deflected velocity points at the aim, and the mallet moves along it at contact."""

    name = "counter_attack"

    def __init__(self, line_x: float = 0.85, strike_time: float = 0.15, strike_speed: float = 1.0,
                 bank: bool = True, speed: float = 1.2, max_time: float = 2.5) -> None:
        super().__init__()
        self.line_x = line_x
        self.strike_time = strike_time
        self.strike_speed = strike_speed
        self.bank = bank
        self.speed = speed
        self.max_time = max_time
        self.contact_step: int | None = None

    def start(self, ctx: SkillContext) -> None:
        super().start(ctx)
        self.contact_step = None

    @property
    def stroke_active(self) -> bool:
        return not self._done

    def act(self, ctx: SkillContext) -> np.ndarray:
        self.steps += 1
        pos, vel = ctx.puck.state()
        if self.contact_step is None and norm(pos - ctx.ee[:2]) - R_CONTACT < 0.01:
            self.contact_step = self.steps
        if self.contact_step is not None:
            if self.steps - self.contact_step > 10 or vel[0] > 0.3:
                self._done = True
            return move(ctx, ctx.ee[:2], gain=2.0, v_max=0.5)
        if self.elapsed > self.max_time or vel[0] > 0.1:
            self._done = True
        pred = ctx.puck.time_to_line(self.line_x, horizon=2.0)
        if pred is None:
            return move(ctx, np.array([self.line_x - 0.05, pos[1]]), v_max=self.speed)
        p = pred.position
        d = plan_shot(p, ctx.ee, ctx.opponent_ee, self.bank).direction
        # outgoing v' = v - (1 + e)((v - v_m).n) n: for v' along d the normal bisects -v and d
        n = unit(d * (0.6 * norm(pred.velocity) + self.strike_speed) - pred.velocity)
        contact = p - n * R_CONTACT
        if pred.t < self.strike_time:
            v_ff = n * self.strike_speed
            return move(ctx, contact - v_ff * pred.t, v_ff=v_ff, gain=8.0, v_max=self.speed)
        return move(ctx, contact - n * self.strike_speed * self.strike_time, v_max=self.speed)


class HitSkill(Skill):
    """Approach a slow puck from behind its shot line, then strike through it toward the goal (direct or bank,
    chosen once at the start and re-aimed every step); done after the stroke or when the puck is gone."""

    name = "hit"

    def __init__(self, hit_speed: float = 1.2, approach_speed: float = 1.0, backoff: float = 0.10,
                 align_tolerance: float = 0.012, bank: bool = True, approach_patience: int = 30,
                 max_time: float = 4.0, posture_gain: float = 0.0, speed_fraction: float = 0.0,
                 min_hit_speed: float = 0.8, posture_tolerance: float = 0.3, posture_rate: float = 0.6,
                 timing: bool = False, shot_speed: float = 1.5, clearance: float = 0.015, max_wait: float = 2.5,
                 aim_offset: float = 0.07, lateral_gain: float = 8.0, late_factor: float = 3.0,
                 fault_deadline: float = 12.5, strike_headroom: float = 0.0,
                 velocity_compensation: bool = False, speed_spread: float = 0.0,
                 strike_x_max: float = REACH[1] - 0.01, urgent_time: float = 0.0,
                 strike_accel: float = 0.0, closing_tolerance: float = 1.0, closing_distance: float = 0.12,
                 aim_penalty: float = 0.15, short_runup_after: float | None = None,
                 incoming_gain: float = 0.0, compensation_scale: float = 1.0) -> None:
        super().__init__()
        #: share of the puck's motion across the shot line that velocity_compensation cancels
        self.compensation_scale = compensation_scale
        #: the puck speed after the strike is shot_speed - incoming_gain * (puck velocity along the shot): a puck
        #: coming at the mallet leaves faster (about 0.64 per m/s, fitted on 323 first strikes), and a shot timed
        #: at the plain shot_speed meets the opponent early
        self.incoming_gain = incoming_gain
        #: [s] of approach after which an out-of-reach run-up is shortened (None: max_wait)
        self.short_runup_after = short_runup_after
        #: score cost (m of clearance per m of aim offset) of aiming off the goal centre
        self.aim_penalty = aim_penalty
        #: [m] gap between mallet and a puck coming at it below which the strike starts without full alignment
        self.closing_distance = closing_distance
        #: [m] a puck closing in on the mallet triggers the strike only within this distance of the line
        self.closing_tolerance = closing_tolerance
        #: [m/s^2] > 0: the contact-time model ramps the stroke up at this acceleration (see _contact_time)
        self.strike_accel = strike_accel
        #: > 0: no waiting for clearance when the puck's predicted position this many s ahead leaves the zone the
        #: strike works in (x from REACH's lower bound + 0.1 to strike_x_max - 0.1, |y| <= REACH's bound - 0.04)
        self.urgent_time = urgent_time
        #: the stroke ends when the EE passes this x (robot frame); beyond the planning box when ATACOM's EE x
        #: bound allows it, so that a puck near the centre line is struck through instead of nudged
        self.strike_x_max = strike_x_max
        #: the clearance must hold for puck speeds shot_speed * (1 +- speed_spread) too (the outgoing speed varies
        #: by about 5 %, which moves the puck 5 cm along its path by the time it reaches the opponent)
        self._speed_factors = (1.0,) if speed_spread <= 0.0 else (1.0 - speed_spread, 1.0, 1.0 + speed_spread)
        #: strike along the contact normal that sends a moving puck along the shot line (see :meth:`_aim`)
        self.velocity_compensation = velocity_compensation
        #: > 0: the strike uses :func:`strike_velocity` with this share of the joint velocity bounds (0: the plain
        #: resolved-rate projection)
        self.strike_headroom = strike_headroom
        #: [s] on our side this long, the timed shot stops waiting for clearance (the referee faults at 15 s)
        self.fault_deadline = fault_deadline
        #: null-space pull (1/s) toward the strike posture table (0: the controller's default pull toward q0)
        self.posture_gain = posture_gain
        self.family = 1.0
        #: > 0: strike at min(hit_speed, speed_fraction * the EE speed along d that the posture allows), at least
        #: min_hit_speed
        self.speed_fraction = speed_fraction
        self.min_hit_speed = min_hit_speed
        #: with the posture pull on: the strike waits (up to approach_patience) until the arm is this close (rad)
        self.posture_tolerance = posture_tolerance
        #: the posture pull asks no joint for more than this (rad/s; 0: no limit)
        self.posture_rate = posture_rate
        self.strike_speed = hit_speed
        #: time the shot against the opponent's predicted mallet (ctx.extra["opponent"], an OpponentTracker):
        #: pick among direct shots at the goal centre / +-aim_offset / +-2 aim_offset (at most 0.095 m) and the two
        #: banks the one that passes the
        #: mallet widest, and hold the strike (up to max_wait s) until the chosen shot clears it by ``clearance``;
        #: ``shot_speed``: the puck speed assumed after the strike
        self.timing = timing
        self.shot_speed = shot_speed
        self.clearance = clearance
        self.max_wait = max_wait
        self.aim_offset = aim_offset
        #: strike: lateral correction gain (1/s) toward the shot line through the puck
        self.lateral_gain = lateral_gain
        #: after approach_patience steps the strike starts within late_factor * align_tolerance of the line
        self.late_factor = late_factor
        self.approach_patience = approach_patience
        self.hit_speed = hit_speed
        self.approach_speed = approach_speed
        self.backoff = backoff
        self.align_tolerance = align_tolerance
        self.bank = bank
        self.max_time = max_time
        self.phase = "approach"
        self.shot: Shot | None = None
        self.phase_steps = 0
        self.launch: dict = {}

    def start(self, ctx: SkillContext) -> None:
        super().start(ctx)
        self.phase = "approach"
        self.phase_steps = 0
        pos, _ = ctx.puck.state()
        self.shot = plan_shot(pos, ctx.ee, ctx.opponent_ee, self.bank)
        self.family = 1.0 if pos[1] >= 0.0 else -1.0

    @property
    def stroke_active(self) -> bool:
        return self.phase == "strike"

    def _speed_limit(self, ctx: SkillContext, d: np.ndarray) -> float:
        """EE speed along d (planar normal and z velocity 0) of the least-norm joint velocity at ATACOM's joint
        velocity bound: a lower bound of what the posture allows."""
        _, jac, _ = ctx.ctrl.rows.cartesian(ctx.q, ctx.dq)
        dq = np.linalg.pinv(jac[0], rcond=1e-4) @ np.array([d[0], d[1], 0.0])
        return float(1.0 / np.max(np.abs(dq) / ctx.ctrl.vel_bar))

    def _posture(self, ctx: SkillContext, point: np.ndarray, d: np.ndarray) -> dict:
        if self.posture_gain <= 0.0:
            return {}
        return posture_pull(ctx.q, strike_posture(point, d, self.family), self.posture_gain, self.posture_rate)

    def _direction(self, puck: np.ndarray, shot: Shot | None = None) -> np.ndarray:
        shot = shot if shot is not None else self.shot
        kind = shot.kind if shot is not None else "direct"
        if kind == "direct":
            return unit(GOAL + np.array([0.0, shot.aim_y if shot is not None else 0.0]) - puck)
        return bank_direction(puck, GOAL, 1.0 if kind == "bank+" else -1.0)

    def _contact_time(self, dist: float, v0: float) -> float:
        """Time (s) for the stroke to cover ``dist`` m from speed ``v0``: constant speed, or with ``strike_accel``
        a ramp at that acceleration up to the strike speed (the arm starts the stroke at rest: at constant speed
        the contact time of a rolling puck comes out short and the stroke aims behind it)."""
        vs = self.strike_speed
        a = self.strike_accel
        if a <= 0.0 or v0 >= vs:
            return dist / vs
        v0 = max(v0, 0.0)
        t_ramp = (vs - v0) / a
        d_ramp = v0 * t_ramp + 0.5 * a * t_ramp**2
        if dist <= d_ramp:
            return (-v0 + math.sqrt(v0 * v0 + 2.0 * a * dist)) / a
        return t_ramp + (dist - d_ramp) / vs

    def _aim(self, p: np.ndarray, vel: np.ndarray) -> np.ndarray:
        """The direction to strike along for the shot from ``p``: the shot line itself, or with
        ``velocity_compensation`` the contact normal that cancels the puck's own motion across the line. A contact
        changes only the normal part of the puck's velocity, so the part across the line (0.1-0.2 m/s for a puck
        still rolling) survives the strike and turns the shot by 5-8 degrees."""
        d = self._direction(p)
        if not self.velocity_compensation:
            return d
        along = float(vel @ d)
        across = vel - d * along
        return unit(d * self._shot_speed(along) - self.compensation_scale * across)

    def _shot_speed(self, along: float | np.ndarray) -> float | np.ndarray:
        """The puck speed after the strike for a puck moving at ``along`` m/s along the shot (see incoming_gain)."""
        return self.shot_speed - self.incoming_gain * np.minimum(along, 0.0)

    def _timed_shot(self, ctx: SkillContext, p: np.ndarray, tracker: OpponentTracker,
                    vel: np.ndarray) -> tuple[Shot, float]:
        """The candidate shot that passes the opponent widest if struck after the time the arm needs to get there
        (kept unless another one is clearly better), and the clearance of the one returned."""
        ee = ctx.ee[:2]
        wide = min(2.0 * self.aim_offset, 0.095)
        aims = (0.0, -self.aim_offset, self.aim_offset, -wide, wide)
        candidates = [Shot(np.zeros(2), "direct", a) for a in aims]
        if self.bank:
            candidates += [Shot(np.zeros(2), "bank+"), Shot(np.zeros(2), "bank-")]
        dirs = np.array([self._direction(p, shot) for shot in candidates])
        pres = p - dirs * (R_CONTACT + self.backoff)
        delays = np.linalg.norm(pres - ee, axis=1) / self.approach_speed + self.backoff / self.strike_speed + 0.1
        factors = np.asarray(self._speed_factors)
        speeds = self._shot_speed(dirs @ vel)
        n_direct = len(aims)
        # direct shots meet no rim: all of them at every speed in one batch; banks one by one
        k = len(factors)
        model = getattr(ctx.puck, "model", NOMINAL_PUCK)  # the filter's, with its damping estimate
        batch = direct_shot_clearances(p, np.repeat(dirs[:n_direct], k, axis=0),
                                       (speeds[:n_direct, None] * factors[None, :]).ravel(), tracker,
                                       np.repeat(delays[:n_direct], k), damping=model.damping)
        clears = list(batch.reshape(n_direct, k).min(axis=1))
        for i in range(n_direct, len(candidates)):
            clears.append(min(shot_clearance(p, dirs[i], float(speeds[i]) * f, tracker, float(delays[i]), model=model)
                              for f in self._speed_factors))
        best, best_score, current = None, -math.inf, None
        for shot, d, pre, clear in zip(candidates, dirs, pres, clears, strict=True):
            clear = float(clear)
            score = min(clear, 0.05) - (self.aim_penalty * abs(shot.aim_y) if shot.kind == "direct" else 0.01)
            if abs(shot.aim_y) > self.aim_offset:
                score -= 0.04  # the goal-mouth edge leaves no room for aim errors: only when all else is blocked
            score -= 0.02 * (1.0 - float(unit(p - ee) @ d))
            if not in_reach(pre, tol=0.02):
                score -= 1.0
            if self.shot is not None and shot.kind == self.shot.kind and shot.aim_y == self.shot.aim_y:
                current = (shot, clear, score)
            if score > best_score:
                best, best_score = (shot, clear), score
        if current is not None and current[2] > best_score - 0.02:
            return current[0], current[1]
        return best

    def _pre_hit(self, p: np.ndarray, d: np.ndarray) -> np.ndarray:
        """The pre-hit point behind the puck on the shot line: ``backoff`` behind contact; after ``short_runup_after``
        s of approach (default ``max_wait``), less when that is out of reach (a puck near a side rim: the clamped
        point lies off the line and the strike would never start; the shorter run-up makes a weaker shot)."""
        wait = self.max_wait if self.short_runup_after is None else self.short_runup_after
        if self.elapsed <= wait:
            return p - d * (R_CONTACT + self.backoff)
        for backoff in np.linspace(self.backoff, 0.03, 8):
            pre = p - d * (R_CONTACT + backoff)
            if in_reach(pre):
                return pre
        return p - d * (R_CONTACT + self.backoff)

    def act(self, ctx: SkillContext) -> np.ndarray:
        self.steps += 1
        self.phase_steps += 1
        if self.shot is None:
            self.start(ctx)
        pos, vel = ctx.puck.state()
        ee = ctx.ee[:2]
        if self.elapsed > self.max_time:
            self._done = True
        if self.phase == "approach":
            lead = min(1.0, norm(ee - pos) / self.approach_speed + 0.1)
            p = ctx.puck.predict(lead).position
            d = self._aim(p, vel)
            pre = self._pre_hit(p, d)
            if not in_reach(pre, tol=0.03) and self.phase_steps > 5:
                # the shot line starts out of reach (puck moved): re-plan
                self.shot = plan_shot(p, ctx.ee, ctx.opponent_ee, self.bank)
                d = self._aim(p, vel)
                pre = self._pre_hit(p, d)
            tracker = ctx.extra.get("opponent")
            clear_ok, clear = True, math.nan
            if self.timing and isinstance(tracker, OpponentTracker) and tracker.known:
                # without a reliable fit of the opponent's motion yet, wait for one (up to max_wait); and never wait
                # into the referee's 15 s fault (against a still mallet in front of the goal a clear shot is rare)
                clear_ok = self.elapsed > self.max_wait or ctx.side_timer > self.fault_deadline
                if tracker.reliable:
                    self.shot, clear = self._timed_shot(ctx, p, tracker, vel)
                    d = self._aim(p, vel)
                    pre = self._pre_hit(p, d)
                    clear_ok = clear_ok or clear >= self.clearance
                if self.urgent_time > 0.0 and not clear_ok and norm(vel) > 0.05:
                    # a rolling puck about to leave the strike zone is struck now: waiting would lose it to the
                    # prepare skill (or to the other half), and a blocked shot costs no more than a lost puck
                    ahead = ctx.puck.predict(self.urgent_time).position
                    clear_ok = not (REACH[0] + 0.1 <= ahead[0] <= self.strike_x_max - 0.1
                                    and abs(ahead[1]) <= REACH[2] - 0.04)
            # do not run through the puck on the way: pass it on the side of the pre-hit point
            rel = ee - p
            if float(rel @ d) > -R_CONTACT * 0.5 and norm(rel) < R_CONTACT + 0.08:
                side = np.array([-d[1], d[0]])
                side *= 1.0 if float(rel @ side) >= 0 else -1.0
                pre = p + side * (R_CONTACT + 0.06) - d * R_CONTACT
            behind = float((p - ee) @ d)
            lateral = abs(float((ee - p)[0] * d[1] - (ee - p)[1] * d[0]))
            slow = norm(ctx.ee_velocity) < 0.5
            # a puck coming at the mallet does not wait for a perfect alignment: strike before it arrives, if the
            # shot is clear (a blocked shot is worse than letting the puck run into the waiting mallet)
            closing = (norm(pos - ee) < R_CONTACT + self.closing_distance
                       and float(vel @ (ee - pos)) > 0.0)
            closing = closing and lateral < self.closing_tolerance
            late = self.phase_steps > self.approach_patience and lateral < self.late_factor * self.align_tolerance
            ready = True
            if self.posture_gain > 0.0 and self.phase_steps <= self.approach_patience:
                ready = float(np.abs(strike_posture(pre, d, self.family) - ctx.q).max()) < self.posture_tolerance
            aligned = lateral < self.align_tolerance and slow and ready and clear_ok
            if behind > R_CONTACT + 0.01 and (aligned or ((closing or late) and clear_ok)):
                self.phase, self.phase_steps = "strike", 0
                #: why the last strike started (benchmarks/hit_outcomes.py groups outcomes by it)
                self.launch = {"clearance": clear, "aligned": aligned, "closing": closing, "late": late,
                               "elapsed": self.elapsed, "kind": self.shot.kind if self.shot else None}
                self.strike_speed = self.hit_speed
                if self.speed_fraction > 0.0:
                    cap = self.speed_fraction * self._speed_limit(ctx, d)
                    self.strike_speed = float(np.clip(cap, self.min_hit_speed, self.hit_speed))
            return move(ctx, pre, gain=5.0, v_max=self.approach_speed, **self._posture(ctx, pre, d))
        if self.phase == "strike":
            dist = norm(pos - ee) - R_CONTACT
            t_c = self._contact_time(max(0.0, dist), float(ctx.ee_velocity @ unit(pos - ee)))
            p = ctx.puck.predict(min(t_c, 0.5)).position
            d = self._aim(p, vel)
            # follow the line through the puck along d; pass through it by 5 cm
            through = p + d * 0.05
            rel = ee - p
            lateral = rel - d * float(rel @ d)
            v = d * self.strike_speed - self.lateral_gain * lateral
            moving_away = float(vel @ d) > 0.4
            if moving_away or self.phase_steps > 40 or float((ee - through) @ d) > 0 or ee[0] > self.strike_x_max:
                self.phase, self.phase_steps = "follow", 0
            if self.strike_headroom > 0.0:
                return strike_velocity(ctx, v, self.strike_headroom)
            return ctx.ctrl.project_ee_velocity(ctx.q, ctx.dq, v, posture=ctx.q if self.posture_gain > 0 else None)
        # follow-through: brake and hold
        if self.phase_steps > 12:
            self._done = True
        return move(ctx, ee, gain=1.0, v_max=0.2)


class PrepareSkill(Skill):
    """Get a puck stuck at a side rim or in a corner back into the hit zone, slow: choose a push (direction and
    puck speed) whose predicted path ends slow inside the zone, robustly; approach, push, then back off.

    The planner rolls the puck model (bounces included, :func:`control.puck_filter.rollout_many`) for every candidate
    push under perturbed outcomes (puck speed x ``speed_spread``^{-1,0,1,2}, direction +-``angle_spread``) and keeps the
    push that succeeds under most of them. A path succeeds when, within ``horizon`` s, it never leaves our half or
    enters our goal, and either crosses the table's long axis (y = 0) inside the zone moving toward the centre line
    at less than ``max_vx`` m/s, or ends inside the zone slower than ``settle_speed``. Zone (robot frame): 0.2 to
    0.8 m from the centre line, |y| < 0.391 m, shrunk by ``zone_margin``. The mallet pushes at the puck speed
    divided by ``push_ratio`` (puck speed after a push / mallet speed, measured ~1.3)."""

    name = "prepare"

    #: candidate puck speeds (m/s) and directions of the planner
    SPEEDS = (0.25, 0.4, 0.55, 0.75, 0.95)
    ANGLES = 40

    def __init__(self, push_ratio: float = 1.3, backoff: float = 0.06, settle_speed: float = 0.15,
                 max_vx: float = 0.07, zone_margin: float = 0.04, horizon: float = 4.0, speed_spread: float = 1.3,
                 angle_spread: float = 0.08, rest_speed: float = 0.05, max_time: float = 6.0) -> None:
        super().__init__()
        #: the retreat hands over once the puck is slower than this
        self.rest_speed = rest_speed
        self.push_ratio = push_ratio
        self.backoff = backoff
        self.settle_speed = settle_speed
        self.max_vx = max_vx
        self.zone_margin = zone_margin
        self.horizon = horizon
        self.speed_spread = speed_spread
        self.angle_spread = angle_spread
        self.max_time = max_time
        self.push_speed = 0.4
        self.phase = "approach"
        self.phase_steps = 0
        self.direction = np.array([0.0, 1.0])
        self.retreat_to = np.array(REACH[:2])
        self.path = np.zeros((1, 2))

    def start(self, ctx: SkillContext) -> None:
        super().start(ctx)
        self.phase, self.phase_steps = "approach", 0
        self.direction, speed = self.plan(ctx.puck.state()[0])
        self.push_speed = float(np.clip(speed / self.push_ratio, 0.12, 0.8))

    @property
    def stroke_active(self) -> bool:
        return self.phase in ("push", "retreat") and not self._done

    def _successes(self, ps: np.ndarray, vs: np.ndarray) -> np.ndarray:
        """Which sampled paths (T, M, 2) succeed (see the class docstring); (M,) booleans."""
        m = self.zone_margin
        x_lo, x_hi = X_CENTER - 0.8 + m, X_CENTER - 0.2 - m
        x, y = ps[..., 0], ps[..., 1]
        in_x = (x > x_lo) & (x < x_hi)
        # leaving our half, or coming near our goal mouth (a near miss there is a conceded goal in reality)
        lost = (x > X_CENTER - 0.05) | ((x < X_OWN_RIM + 0.12) & (np.abs(y) < GOAL_HALF + 0.06))
        # first sample after the path crosses y = 0
        crossed = np.signbit(y) != np.signbit(y[:1])
        T = len(ps)
        first_cross = np.where(crossed.any(axis=0), crossed.argmax(axis=0), T)
        first_lost = np.where(lost.any(axis=0), lost.argmax(axis=0), T)
        cols = np.arange(ps.shape[1])
        k = np.minimum(first_cross, T - 1)
        cross_ok = (first_cross < T) & in_x[k, cols] & (vs[k, cols, 0] < self.max_vx)
        end_ok = (in_x[-1] & (np.abs(y[-1]) < 0.391 - m) & (np.linalg.norm(vs[-1], axis=1) < self.settle_speed))
        return np.where(first_cross < T, cross_ok & (first_lost > first_cross), end_ok & (first_lost == T))

    def plan(self, puck: np.ndarray) -> tuple[np.ndarray, float]:
        """The push (unit direction, puck speed after the push) that succeeds under most perturbed outcomes, among
        those whose contact point the mallet can reach; ties go to the slower push."""
        angles = np.linspace(-math.pi, math.pi, self.ANGLES, endpoint=False)
        dirs = np.stack([np.cos(angles), np.sin(angles)], axis=1)
        contacts = puck[None, :] - dirs * (R_CONTACT + 0.02)
        lo = np.array([REACH[0], -REACH[2]])
        hi = np.array([REACH[1], REACH[2]])
        excess = np.linalg.norm(contacts - np.clip(contacts, lo, hi), axis=1)
        reachable = excess < 1e-6
        if not reachable.any():
            d = dirs[int(np.argmin(excess))]
            self.path = puck[None, :].copy()
            return d, 0.5
        dirs, angles = dirs[reachable], angles[reachable]
        speeds = np.array(self.SPEEDS)
        offsets = np.array([-self.angle_spread, 0.0, self.angle_spread])
        # the puck leaves a push faster rather than slower than planned (the mallet follows it for a moment)
        factors = np.array([1.0 / self.speed_spread, 1.0, self.speed_spread, self.speed_spread**2])
        # candidates (direction, speed) x perturbations (offset, factor)
        a = angles[:, None, None, None] + offsets[None, None, :, None]
        v = speeds[None, :, None, None] * factors[None, None, None, :]
        a, v = np.broadcast_arrays(a, v)
        vel = np.stack([np.cos(a) * v, np.sin(a) * v], axis=-1).reshape(-1, 2)
        ps, vs = rollout_many(np.repeat(puck[None, :], len(vel), axis=0), vel, self.horizon)
        ok = self._successes(ps, vs).reshape(len(dirs), len(speeds), -1)
        # most robust first; then ends near the middle of the zone's x range (the puck travels farther than
        # planned more often than not), then slower
        end_x = ps[-1, :, 0].reshape(len(dirs), len(speeds), -1).mean(axis=2)
        score = (ok.mean(axis=2) - 0.3 * np.abs(end_x - (X_CENTER - 0.5))
                 - 0.01 * np.arange(len(speeds))[None, :] / len(speeds))
        i, j = np.unravel_index(int(np.argmax(score)), score.shape)
        # the nominal path (offset 0, factor 1) of the chosen push: the retreat keeps clear of it
        self.path = ps.reshape(len(ps), len(dirs), len(speeds), len(offsets), len(factors), 2)[:, i, j, 1, 1]
        return dirs[i], float(speeds[j])

    def _retreat_target(self, ee: np.ndarray, d: np.ndarray) -> np.ndarray:
        """Where to back off to after the push: the reachable point (back along -d or sideways, 0.15 or 0.25 m)
        that stays farthest from the puck's predicted path (a rebound off a rim comes back toward the mallet)."""
        side = np.array([-d[1], d[0]])
        best, best_gap = clamp_reach(ee - d * 0.15), -math.inf
        for direction in (-d, side, -side, unit(side - d), unit(-side - d)):
            for length in (0.15, 0.25):
                target = clamp_reach(ee + direction * length)
                # the mallet moves there along a straight line: check a few points of the way
                way = ee[None, :] + np.linspace(0.3, 1.0, 4)[:, None] * (target - ee)[None, :]
                gap = float(np.min(np.linalg.norm(self.path[:, None, :] - way[None, :, :], axis=2)))
                if gap > best_gap + 0.01:
                    best, best_gap = target, gap
        return best

    def act(self, ctx: SkillContext) -> np.ndarray:
        self.steps += 1
        self.phase_steps += 1
        pos, vel = ctx.puck.state()
        ee = ctx.ee[:2]
        d = self.direction
        if self.elapsed > self.max_time:
            self._done = True
        if self.phase == "approach":
            pre = pos - d * (R_CONTACT + self.backoff)
            if norm(vel) > 0.3:
                self._done = True  # something else moved it
            err = norm(clamp_reach(pre) - ee)
            if err < 0.015 or (self.phase_steps > 100 and err < 0.05):
                self.phase, self.phase_steps = "push", 0
            return move(ctx, pre, gain=5.0, v_max=0.8)
        if self.phase == "push":
            rel = ee - pos
            lateral = rel - d * float(rel @ d)
            if float(vel @ d) > 0.1 or self.phase_steps > 40 or not in_reach(ee + d * 0.02, tol=0.0):
                self.phase, self.phase_steps = "retreat", 0
                self.retreat_to = self._retreat_target(ee, d)
            return ctx.ctrl.project_ee_velocity(ctx.q, ctx.dq, d * self.push_speed - 6.0 * lateral)
        # retreat: back away, out of the rebound's path, and let the puck come to rest before handing over (a plan
        # for a puck still rolling would run into it)
        if self.phase_steps > 150 or (self.phase_steps > 20 and norm(vel) < self.rest_speed):
            self._done = True
        return move(ctx, self.retreat_to, gain=4.0, v_max=0.6)
