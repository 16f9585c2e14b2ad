"""Shot planning: which way to shoot a puck at the opponent's goal (direct or off a long rim), and by how much a
shot passes the opponent's mallet.

The rim keeps ``restitution_tangent`` of the puck's tangential and ``restitution_normal`` of its normal velocity
(the arena's 0.84 and 0.76), which sets the path after a bounce.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from control.puck_filter import X_OPP_RIM, Y_RIM, PuckModel, predict_positions, time_to_line
from policies.geometry import GOAL, NOMINAL_PUCK, R_CONTACT, clamp_reach, in_reach, norm, unit
from policies.opponent import OpponentTracker


def bank_direction(start: np.ndarray, target: np.ndarray, side: float, e_n: float = NOMINAL_PUCK.restitution_normal,
                   e_t: float = NOMINAL_PUCK.restitution_tangent) -> np.ndarray:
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

