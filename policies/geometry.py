"""Task-space geometry the skills share (robot frame), and the one motion primitive every skill drives with.

Own goal line x = 0.536, centre line 1.51; the EE is kept inside ``REACH`` (a little inside ATACOM's own rows,
x in [0.604, 1.3], |y| <= 0.45) so that targets are reachable and the projection does not have to fight them.
Contact distance between mallet and puck centres is ``R_CONTACT``.
"""

from __future__ import annotations

import math

import numpy as np

from arena.specs import MALLET, PUCK
from control.puck_filter import X_OPP_RIM, PuckModel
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


def move(ctx: SkillContext, target: np.ndarray, v_ff: np.ndarray | None = None, gain: float = 6.0,
         v_max: float = 1.0, x_max: float = REACH[1]) -> np.ndarray:
    """ATACOM action that drives the EE toward ``target`` (clamped into reach, far x bound ``x_max``) with a
    feed-forward velocity: a P law saturated at ``v_max``, made safe by the shared controller's projection."""
    target = clamp_reach(np.asarray(target, dtype=float), x_max)
    v = gain * (target - ctx.ee[:2])
    if v_ff is not None:
        v = v + v_ff
    speed = norm(v)
    if speed > v_max:
        v *= v_max / speed
    return ctx.ctrl.project_ee_velocity(ctx.q, ctx.dq, v)
