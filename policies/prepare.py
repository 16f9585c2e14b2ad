"""The prepare skill: push a puck stuck at a side rim or in a corner back into the hit zone, slow."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from control.params import check_fields, number, param
from control.puck_filter import GOAL_HALF, X_CENTER, X_OWN_RIM, rollout_many
from policies.geometry import R_CONTACT, REACH, clamp_reach, in_reach, move, norm, unit
from policies.skill import Skill, SkillContext


@dataclass(frozen=True)
class PrepareParams:
    """Settings of :class:`PrepareSkill` (the ``skills.prepare`` section of a version file)."""

    section: ClassVar[str] = "skills.prepare"

    push_ratio: float = param(1.3, number(0.5, 3.0), "puck speed after a push / mallet speed (measured ~1.3)")
    backoff: float = param(0.06, number(0.0, 0.3), "[m] the approach stops this far behind the contact point")
    settle_speed: float = param(0.15, number(0.0, 1.0), "[m/s] a path ending in the zone slower than this succeeds")
    max_vx: float = param(0.07, number(0.0, 1.0), "[m/s] a path crossing y = 0 in the zone succeeds below this vx")
    zone_margin: float = param(0.04, number(0.0, 0.2), "[m] the zone shrinks by this on every side")
    horizon: float = param(4.0, number(0.5, 10.0), "[s] how far ahead the planner rolls the puck")
    speed_spread: float = param(1.3, number(1.0, 3.0), "planned puck speed factor of the perturbed outcomes")
    angle_spread: float = param(0.08, number(0.0, 0.5), "[rad] direction offset of the perturbed outcomes")
    rest_speed: float = param(0.05, number(0.0, 1.0), "[m/s] the retreat hands over once the puck is slower")
    max_time: float = param(6.0, number(0.1, 30.0), "[s] gives up after this long")

    def __post_init__(self) -> None:
        check_fields(self)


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

    def __init__(self, params: PrepareParams | None = None) -> None:
        super().__init__()
        self.p = params or PrepareParams()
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
        self.push_speed = float(np.clip(speed / self.p.push_ratio, 0.12, 0.8))

    @property
    def stroke_active(self) -> bool:
        return self.phase in ("push", "retreat") and not self._done

    def _successes(self, ps: np.ndarray, vs: np.ndarray) -> np.ndarray:
        """Which sampled paths (T, M, 2) succeed (see the class docstring); (M,) booleans."""
        m = self.p.zone_margin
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
        cross_ok = (first_cross < T) & in_x[k, cols] & (vs[k, cols, 0] < self.p.max_vx)
        end_ok = (in_x[-1] & (np.abs(y[-1]) < 0.391 - m) & (np.linalg.norm(vs[-1], axis=1) < self.p.settle_speed))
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
        offsets = np.array([-self.p.angle_spread, 0.0, self.p.angle_spread])
        # the puck leaves a push faster rather than slower than planned (the mallet follows it for a moment)
        factors = np.array([1.0 / self.p.speed_spread, 1.0, self.p.speed_spread, self.p.speed_spread**2])
        # candidates (direction, speed) x perturbations (offset, factor)
        a = angles[:, None, None, None] + offsets[None, None, :, None]
        v = speeds[None, :, None, None] * factors[None, None, None, :]
        a, v = np.broadcast_arrays(a, v)
        vel = np.stack([np.cos(a) * v, np.sin(a) * v], axis=-1).reshape(-1, 2)
        ps, vs = rollout_many(np.repeat(puck[None, :], len(vel), axis=0), vel, self.p.horizon)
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
        if self.elapsed > self.p.max_time:
            self._done = True
        if self.phase == "approach":
            pre = pos - d * (R_CONTACT + self.p.backoff)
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
        if self.phase_steps > 150 or (self.phase_steps > 20 and norm(vel) < self.p.rest_speed):
            self._done = True
        return move(ctx, self.retreat_to, gain=4.0, v_max=0.6)
