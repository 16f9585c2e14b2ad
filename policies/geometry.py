"""Task-space geometry the skills share (robot frame), and the one motion primitive every skill drives with.

Own goal line x = 0.536, centre line 1.51; the EE is kept inside ``REACH`` (a little inside ATACOM's own rows,
x in [0.604, 1.3], |y| <= 0.45) so that targets are reachable and the projection does not have to fight them.
Contact distance between mallet and puck centres is ``R_CONTACT``.
"""

from __future__ import annotations

import math

import numpy as np

from arena.specs import MALLET, PUCK
from control.puck_filter import GOAL_HALF, X_CENTER, X_OPP_RIM, X_OWN_RIM, PuckFilter, PuckModel, predict_state
from policies.skill import SkillContext

R_CONTACT = MALLET.radius + PUCK.radius
#: EE box the skills plan in (x_min, x_max, |y| max)
REACH = (0.62, 1.27, 0.44)
#: the centre of the opponent's goal mouth, where the puck centre crosses it
GOAL = np.array([X_OPP_RIM + PUCK.radius, 0.0])
#: the arena's nominal puck motion model (a filter's may carry a damping estimate)
NOMINAL_PUCK = PuckModel()


def norm(v: np.ndarray) -> float:
    """Euclidean length of a short vector (math.hypot: a tenth of np.linalg.norm's overhead at this size)."""
    return math.hypot(*v)


def unit(v: np.ndarray) -> np.ndarray:
    """``v`` scaled to length 1 (+x for a zero vector)."""
    n = norm(v)
    return v / n if n > 1e-9 else np.array([1.0, 0.0])


def clamp_reach(p: np.ndarray, x_max: float = REACH[1]) -> np.ndarray:
    """The nearest point of the planning box ``REACH`` (its far x bound moved to ``x_max``: strokes that run on
    toward the centre line, inside ATACOM's own bound)."""
    return np.array([np.clip(p[0], REACH[0], x_max), np.clip(p[1], -REACH[2], REACH[2])])


def in_reach(p: np.ndarray, tol: float = 1e-6, x_max: float = REACH[1]) -> bool:
    """Whether ``p`` lies inside ``REACH`` (far x bound ``x_max``) grown by ``tol``."""
    return bool(REACH[0] - tol <= p[0] <= x_max + tol and abs(p[1]) <= REACH[2] + tol)


def points_in_reach(points: np.ndarray, tol: float = 1e-6, x_max: float = REACH[1]) -> np.ndarray:
    """:func:`in_reach` of each row of ``points`` (N, 2), as a boolean array."""
    x, y = points[:, 0], points[:, 1]
    return (REACH[0] - tol <= x) & (x <= x_max + tol) & (np.abs(y) <= REACH[2] + tol)


#: a way that passes the puck closer than this (centre to centre) goes around it (``detour``): contact distance
#: plus room for the projection bending the EE's path
DETOUR_MARGIN = R_CONTACT + 0.04
#: how far beside the puck (centre to centre) the detour's waypoint lies
DETOUR_CLEARANCE = R_CONTACT + 0.07


def detour(ee: np.ndarray, puck: np.ndarray, target: np.ndarray, x_max: float = REACH[1]) -> np.ndarray:
    """Where to head for ``target`` without running into the puck: ``target`` itself when the straight way from
    ``ee`` passes the puck by at least ``DETOUR_MARGIN`` (or leads away from it), else a waypoint
    ``DETOUR_CLEARANCE`` beside the puck, across the way, on the mallet's side (the other side when that one is out
    of reach), a little on toward the target. Recomputed every step, the waypoint turns around the puck until the
    way is clear."""
    way = target - ee
    length2 = float(way @ way)
    t = float(np.clip((puck - ee) @ way / length2, 0.0, 1.0)) if length2 > 1e-12 else 0.0
    # t = 0: the way leads away from the puck (a mallet backing off to its run-up point), nothing to go around
    if t <= 0.0 or norm(puck - (ee + t * way)) >= DETOUR_MARGIN:
        return target
    along = unit(way)
    across = np.array([-along[1], along[0]])
    if float((ee - puck) @ across) < 0.0:
        across = -across
    for side in (across, -across):
        waypoint = puck + side * DETOUR_CLEARANCE + along * 0.03
        if in_reach(waypoint, x_max=x_max):
            return waypoint
    return target


#: a puck this slow or faster, and slower than ``THREAT_MAX_SPEED``, may creep into our goal unseen by defend (which
#: waits for pucks approaching at 0.5 m/s or faster): ``goal_threat`` looks ahead for it
THREAT_MIN_SPEED = 0.05
THREAT_MAX_SPEED = 1.0
#: [s] how far ahead, and in which steps, ``goal_threat`` follows the predicted path
THREAT_HORIZON = 2.5
THREAT_STEP = 0.1
#: [m] the area in front of our goal mouth (puck centre): within this of the end rim's puck line, and of the mouth's
#: width (``THREAT_MARGIN``, which is also how deep a path must run into the mallet to count as blocked); a
#: threatening path reaches the goal line (within ``THREAT_LINE``) inside the mouth
THREAT_DEPTH = 0.12
THREAT_MARGIN = 0.02
THREAT_LINE = 0.01


def goal_threat(puck: PuckFilter, ee: np.ndarray) -> np.ndarray | None:
    """Where to block a slow puck on our side whose predicted path (rim bounces included) reaches our goal line
    inside the mouth within ``THREAT_HORIZON``: the path's first predicted point in the area in front of the mouth,
    clamped into reach (the mallet then stands between the puck and the goal line). None when the path does not get
    there, or when it runs into the mallet at ``ee`` (x, y) on the way (the mallet already blocks it: a caught puck
    rests against it). Such pucks creep along our end rim or come back off a side rim at a few tenths of a m/s; the
    ready pose at x = 0.68 leaves a gap in front of the end rim for them, and defend waits for faster ones."""
    pos, vel = puck.state()
    speed = norm(vel)
    if not THREAT_MIN_SPEED <= speed < THREAT_MAX_SPEED or pos[0] > X_CENTER:
        return None
    # the farthest x the puck can roll to toward our end (free flight; side bounces only slow vx): most slow pucks
    # on our side never get near the mouth, and need no path
    c = puck.model.damping
    reach_x = pos[0] + min(vel[0], 0.0) / c if c > 0.0 else (pos[0] if vel[0] >= 0.0 else -math.inf)
    if reach_x > X_OWN_RIM + THREAT_DEPTH:
        return None
    # the path in THREAT_STEP links, each rolled on from the last (the model is Markov: the same points as rolling
    # from now, without redoing the whole way per sample)
    entry, p, v = None, pos, vel
    for k in range(int(round(THREAT_HORIZON / THREAT_STEP)) + 1):
        vx_before = v[0]
        if k > 0:
            prediction = predict_state(p, v, THREAT_STEP, puck.model)
            p, v = prediction.position, prediction.velocity
        if math.hypot(p[0] - ee[0], p[1] - ee[1]) < R_CONTACT - THREAT_MARGIN:
            return None
        if abs(p[1]) < GOAL_HALF + THREAT_MARGIN:
            if entry is None and p[0] < X_OWN_RIM + THREAT_DEPTH:
                entry = p
            # at the goal line, or bounced off the end rim (the model has no mouth) since the last sample
            if entry is not None and (p[0] < X_OWN_RIM + THREAT_LINE or vx_before < 0.0 < v[0]):
                return clamp_reach(entry)
    return None


def move(ctx: SkillContext, target: np.ndarray, v_ff: np.ndarray | None = None, gain: float = 6.0,
         v_max: float = 1.0, x_max: float = REACH[1], posture: np.ndarray | None = None,
         posture_gain: float | None = None, posture_scaling: bool | None = None) -> np.ndarray:
    """ATACOM action that drives the EE toward ``target`` (clamped into reach, far x bound ``x_max``) with a
    feed-forward velocity: a P law saturated at ``v_max``, made safe by the shared controller's projection;
    ``posture`` / ``posture_gain`` / ``posture_scaling``: the null-space target, its gain and whether it yields at
    the joint-velocity bound (default the controller's q0 and settings)."""
    target = clamp_reach(np.asarray(target, dtype=float), x_max)
    v = gain * (target - ctx.ee[:2])
    if v_ff is not None:
        v = v + v_ff
    speed = norm(v)
    if speed > v_max:
        v *= v_max / speed
    return ctx.ctrl.project_ee_velocity(ctx.q, ctx.dq, v, posture=posture, posture_gain=posture_gain,
                                        posture_scaling=posture_scaling)
