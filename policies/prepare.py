"""The prepare skill: push a puck stuck at a side rim or in a corner back into the hit zone, slow; or, once the
puck has been on our side for ``clear_time`` seconds, clear it over the centre line before the referee's 15 s fault."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from arena.specs import CONTROL_DT
from control.params import check_fields, integer, number, param
from control.puck_filter import GOAL_HALF, X_CENTER, X_OWN_RIM, Y_RIM, PuckRollout
from policies.geometry import R_CONTACT, REACH, clamp_reach, detour, in_reach, move, norm, unit
from policies.skill import Skill, SkillContext

#: candidate puck speeds (m/s) and directions of the planner
SPEEDS = (0.25, 0.4, 0.55, 0.75, 0.95)
ANGLES = 40
#: perturbed outcomes rolled out per candidate: 3 direction offsets x 4 puck speed factors
PERTURBATIONS = 12
#: the most paths one plan rolls out (every direction reachable)
MAX_CANDIDATE_PATHS = ANGLES * len(SPEEDS) * PERTURBATIONS
#: [m] a puck centre this close to a side rim or our end rim is pressed against it: a push into that rim does not
#: bounce the puck off it (the mallet squeezes it against the rim), it slides along the rim (benchmarks/rim_pucks.py)
PRESSED_GAP = 0.01
#: [m] a push toward our end and into a side rim the puck centre is this close to squeezes it along the rim as well
#: (two games' faults: planned as bounces off the rim, such pushes slid pucks 1.5 and 3.7 cm off it into our corner;
#: the second was planned 6.6 cm off, the puck rolling toward the rim while the plan was made)
SQUEEZE_GAP_TOWARD_OUR_END = 0.08
#: [m/s] the fastest mallet push; one toward our end runs the mallet toward the robot's base, where the projection
#: bends a faster stroke off its direction and past the puck (benchmarks/rim_pucks.py --start corner)
MAX_PUSH_SPEED = 0.8
MAX_PUSH_SPEED_TOWARD_OUR_END = 0.45
#: [m] near our end rim (the puck centre within RETREAT_END_BAND of touching it), the retreat backs straight away
#: from a puck closer than RETREAT_CLEARANCE (beyond contact) before it turns
RETREAT_CLEARANCE = 0.02
RETREAT_END_BAND = 0.06


def pressed_against_side_rim(puck: np.ndarray) -> bool:
    """Whether a puck at ``puck`` (robot frame) touches a side rim (within ``PRESSED_GAP``)."""
    return abs(float(puck[1])) > Y_RIM - PRESSED_GAP


def pressed_velocities(puck: np.ndarray, velocities: np.ndarray) -> np.ndarray:
    """The puck velocities (N, 2) after pushes of a puck at ``puck`` that may be pressed against a rim: the component
    into a rim the puck touches (within ``PRESSED_GAP``) is dropped, and so is that of a push toward our end into a
    side rim within ``SQUEEZE_GAP_TOWARD_OUR_END``; the rest is kept."""
    out = np.array(velocities, dtype=float)
    if puck[1] > Y_RIM - PRESSED_GAP:
        out[:, 1] = np.minimum(out[:, 1], 0.0)
    elif puck[1] < -Y_RIM + PRESSED_GAP:
        out[:, 1] = np.maximum(out[:, 1], 0.0)
    elif abs(float(puck[1])) > Y_RIM - SQUEEZE_GAP_TOWARD_OUR_END:
        toward_end = out[:, 0] < 0.0
        sign = math.copysign(1.0, float(puck[1]))
        out[toward_end, 1] = sign * np.minimum(sign * out[toward_end, 1], 0.0)
    if puck[0] < X_OWN_RIM + PRESSED_GAP:
        out[:, 0] = np.maximum(out[:, 0], 0.0)
    return out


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
    clear_time: float = param(5.0, number(0.0, 15.0), "[s] a prepare that starts with the puck on our side this "
                                                      "long clears it over the centre line instead (a fault "
                                                      "costs more than a puck given away)")
    clear_x_max: float = param(1.40, number(0.7, 1.45), "[m] a clearance may reach and push up to this x (the "
                                                        "agent's ATACOM EE bound is 1.45; REACH stops at 1.27)")
    plan_samples: int = param(5, integer(1, 250), "samples of every candidate path the planner rolls out per "
                                                  "control step (at most 2400 paths): the plan takes horizon / "
                                                  "0.04 s / this steps")
    plan_standoff: float = param(0.1, number(0.0, 1.0), "[m] while planning, the mallet closes in on the puck up to "
                                                        "this much farther out than where the approach stops")
    clear_below: float = param(0.1, number(0.0, 1.0), "a prepare whose best push succeeds in fewer than this share "
                                                      "of its perturbed outcomes and heads toward our end clears "
                                                      "the puck at once (a puck pressed against a side rim only "
                                                      "slides along it, into our corner); 0: never")

    def __post_init__(self) -> None:
        check_fields(self)


def near_own_goal(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Puck samples near our goal mouth (robot frame): a path through there is lost, since a near miss there is a
    conceded goal in reality."""
    return (x < X_OWN_RIM + 0.12) & (np.abs(y) < GOAL_HALF + 0.06)


#: [m] a puck centre within this of both our end rim and a side rim is in our corner, which keeps it: the two rims
#: take most of its speed, and the mallet, held inside the EE box, touches it only from the field side, so every push
#: drives it deeper in (docs/agent.md, "Pucks in our corner"). The planner's rim model would bounce it out again.
#: 3 cm cost the prepare task 0.01 against 1.5 cm, which removes the same faults.
CORNER_GAP = 0.015


def in_own_corner(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Puck samples in one of our corners (robot frame): a path through there is lost (``CORNER_GAP``)."""
    return (x < X_OWN_RIM + CORNER_GAP) & (np.abs(y) > Y_RIM - CORNER_GAP)


class PathJudge:
    """Which sampled puck paths succeed, fed a run of samples at a time (T samples of M paths in all): a path
    succeeds when, within its T samples, it never leaves our half, nears our goal mouth or enters one of our
    corners (``in_own_corner``), and either crosses the table's long axis (y = 0) inside the zone moving toward the
    centre line at less than ``max_vx`` m/s, or ends inside the zone slower than ``settle_speed``. Zone (robot
    frame): 0.2 to 0.8 m from the centre line, |y| < 0.391 m, shrunk by ``zone_margin``. With ``clear`` a path
    succeeds instead when it crosses the centre line (by 5 cm) before it nears our goal mouth or enters one of our
    corners. The verdict does not depend on how the samples are split over :meth:`update` calls."""

    def __init__(self, params: PrepareParams, paths: int, samples: int, clear: bool = False,
                 corner: bool = True) -> None:
        """``corner``: paths into our corners are lost (False for a puck pressed against a side rim, whose slide
        along the rim into the end rim comes back off it: benchmarks/rim_pucks.py)."""
        self.p = params
        self.samples = samples
        self.clear = clear
        self.corner = corner
        m = params.zone_margin
        self.x_lo, self.x_hi = X_CENTER - 0.8 + m, X_CENTER - 0.2 - m
        #: index of each path's first sample past y = 0 / first lost sample (``samples`` while none yet)
        self.first_cross = np.full(paths, samples)
        self.first_lost = np.full(paths, samples)
        #: the zone and vx test at the first crossing
        self.cross_ok = np.zeros(paths, dtype=bool)
        #: clearing: index of each path's first sample past the centre line / near our goal mouth
        self.first_exit = np.full(paths, samples)
        self.first_danger = np.full(paths, samples)
        self._start_sign: np.ndarray | None = None
        self._seen = 0

    def update(self, ps: np.ndarray, vs: np.ndarray) -> None:
        """Take the next run of samples (K, M, 2) of the positions and velocities."""
        if ps.shape != vs.shape or ps.ndim != 3 or ps.shape[1] != len(self.first_cross):
            raise ValueError(f"samples {ps.shape} / {vs.shape} do not fit {len(self.first_cross)} paths")
        if self._seen + len(ps) > self.samples:
            raise ValueError(f"{self._seen + len(ps)} samples given, the paths have {self.samples}")
        offset, self._seen = self._seen, self._seen + len(ps)
        if len(ps) == 0:
            return
        x, y = ps[..., 0], ps[..., 1]
        if self.clear:
            self._first(self.first_exit, x > X_CENTER + 0.05, offset)
            self._first(self.first_danger, self._near_own_end(x, y), offset)
            return
        if self._start_sign is None:
            self._start_sign = np.signbit(y[0])
        crossed = np.signbit(y) != self._start_sign
        new = np.flatnonzero(crossed.any(axis=0) & (self.first_cross == self.samples))
        if len(new):
            k = crossed[:, new].argmax(axis=0)
            xk = x[k, new]
            self.first_cross[new] = offset + k
            self.cross_ok[new] = (xk > self.x_lo) & (xk < self.x_hi) & (vs[k, new, 0] < self.p.max_vx)
        # leaving our half, coming near our goal mouth, or into our corner
        self._first(self.first_lost, (x > X_CENTER - 0.05) | self._near_own_end(x, y), offset)

    def _near_own_end(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Samples near our goal mouth, or in one of our corners when the corner rule is on: a path there is lost."""
        near = near_own_goal(x, y)
        return near | in_own_corner(x, y) if self.corner else near

    def _first(self, first: np.ndarray, hit: np.ndarray, offset: int) -> None:
        """Record, for the paths not yet recorded in ``first``, the index of their first sample where ``hit``."""
        new = np.flatnonzero(hit.any(axis=0) & (first == self.samples))
        if len(new):
            first[new] = offset + hit[:, new].argmax(axis=0)

    def successes(self, last_position: np.ndarray, last_velocity: np.ndarray) -> np.ndarray:
        """The verdict (M,) booleans once all samples are in; the last sample's positions and velocities (M, 2)."""
        if self._seen != self.samples:
            raise ValueError(f"{self._seen} of {self.samples} samples seen")
        if self.clear:
            return (self.first_exit < self.samples) & (self.first_exit < self.first_danger)
        m = self.p.zone_margin
        x, y = last_position[:, 0], last_position[:, 1]
        end_ok = ((x > self.x_lo) & (x < self.x_hi) & (np.abs(y) < 0.391 - m)
                  & (np.linalg.norm(last_velocity, axis=1) < self.p.settle_speed))
        crossed = self.first_cross < self.samples
        return np.where(crossed, self.cross_ok & (self.first_lost > self.first_cross),
                        end_ok & (self.first_lost == self.samples))


def path_successes(params: PrepareParams, ps: np.ndarray, vs: np.ndarray, clear: bool = False) -> np.ndarray:
    """Which sampled paths (T, M, 2) succeed (see :class:`PathJudge`); (M,) booleans."""
    judge = PathJudge(params, ps.shape[1], len(ps), clear)
    judge.update(ps, vs)
    return judge.successes(ps[-1], vs[-1])


#: the reach box of the EE (x, y) that a contact point must lie in
REACH_LOW = np.array([REACH[0], -REACH[2]])
REACH_HIGH = np.array([REACH[1], REACH[2]])


class PushCandidates:
    """The planner's candidate pushes for a set of parameters, made once: :data:`ANGLES` unit directions (ANGLES, 2)
    and, per direction, the puck velocities of its candidates x perturbed outcomes (ANGLES, 60, 2): speeds
    :data:`SPEEDS`, direction offsets (-, 0, +) ``angle_spread`` and speed factors ``speed_spread``^{-1,0,1,2}."""

    def __init__(self, params: PrepareParams) -> None:
        self.p = params
        self.angles = np.linspace(-math.pi, math.pi, ANGLES, endpoint=False)
        self.dirs = np.stack([np.cos(self.angles), np.sin(self.angles)], axis=1)
        speeds = np.array(SPEEDS)
        offsets = np.array([-params.angle_spread, 0.0, params.angle_spread])
        # the puck leaves a push faster rather than slower than planned (the mallet follows it for a moment)
        factors = np.array([1.0 / params.speed_spread, 1.0, params.speed_spread, params.speed_spread**2])
        # candidates (direction, speed) x perturbations (offset, factor)
        a = self.angles[:, None, None, None] + offsets[None, None, :, None]
        v = speeds[None, :, None, None] * factors[None, None, None, :]
        a, v = np.broadcast_arrays(a, v)
        self.velocities = np.stack([np.cos(a) * v, np.sin(a) * v], axis=-1).reshape(ANGLES, -1, 2)


class PushPlanner:
    """The push (unit direction, puck speed after the push) for a puck at ``puck`` that succeeds under most
    perturbed outcomes, among those whose contact point the mallet can reach; ties go to the slower push.

    Candidates: :data:`ANGLES` directions x :data:`SPEEDS`, each rolled out on the puck model (bounces included,
    :class:`control.puck_filter.PuckRollout`) under perturbed outcomes (puck speed x ``speed_spread``^{-1,0,1,2},
    direction +-``angle_spread``) and judged by :class:`PathJudge`. Score: the share of successful outcomes, minus
    0.3 x the distance of the outcomes' mean end x from the middle of the zone's x range, minus a small penalty for
    speed. With ``clear`` the judge counts paths over the centre line (see :class:`PathJudge`), and the score is
    the share of them plus 0.1 x the push's component toward the centre line, ties going to the faster push.
    :meth:`advance` rolls out a few samples of every path per call, so that a skill can spread the plan over control
    steps; the result does not depend on the split."""

    def __init__(self, params: PrepareParams, puck: np.ndarray, candidates: PushCandidates | None = None,
                 buffer: np.ndarray | None = None, clear: bool = False) -> None:
        """``candidates``: the table for ``params`` (made here when None); ``buffer``: memory for the rollout's
        samples (see :class:`control.puck_filter.PuckRollout`; a plan into the same buffer overwrites this one's
        samples, the chosen path is a copy); ``clear``: plan a clearance over the centre line."""
        self.p = params
        self.clear = clear
        puck = np.array(puck, dtype=float).reshape(-1)
        if puck.shape != (2,) or not np.isfinite(puck).all():
            raise ValueError(f"the puck position must be a finite (x, y), got {puck}")
        if candidates is None:
            candidates = PushCandidates(params)
        elif candidates.p != params:
            raise ValueError("the candidate table was made for other parameters")
        #: the puck position planned for
        self.puck = puck
        contacts = puck[None, :] - candidates.dirs * (R_CONTACT + 0.02)
        high = np.array([params.clear_x_max, REACH[2]]) if clear else REACH_HIGH
        excess = np.linalg.norm(contacts - np.clip(contacts, REACH_LOW, high), axis=1)
        reachable = excess < 1e-6
        #: the chosen push (unit direction, puck speed) and its nominal path (N, 2), once :attr:`finished`
        self.direction: np.ndarray | None = None
        self.speed = 0.0
        self.path = puck[None, :].copy()
        #: the chosen push's share of successful perturbed outcomes, once :attr:`finished` (0 when none reachable)
        self.success_share = 0.0
        self.rollout: PuckRollout | None = None
        if not reachable.any():
            # nothing to plan: push from the closest contact point at a middling speed
            self.direction, self.speed = candidates.dirs[int(np.argmin(excess))], 0.5
            return
        self.dirs = candidates.dirs[reachable]
        vel = pressed_velocities(puck, candidates.velocities[reachable].reshape(-1, 2))
        self.rollout = PuckRollout(np.broadcast_to(puck, vel.shape), vel, params.horizon, buffer=buffer)
        # a puck pressed against a side rim slides along it into the end rim and back: no corner rule for it
        self.judge = PathJudge(params, self.rollout.count, self.rollout.steps, clear,
                               corner=not pressed_against_side_rim(puck))

    @property
    def finished(self) -> bool:
        """The push is chosen."""
        return self.direction is not None

    def calls_needed(self, samples: int) -> int:
        """How many :meth:`advance` calls of ``samples`` finish the plan from here (0 once finished)."""
        if samples < 1:
            raise ValueError(f"samples must be at least 1, got {samples}")
        if self.finished or self.rollout is None:
            return 0
        return -(-(self.rollout.steps - self.rollout.filled) // samples)

    def advance(self, samples: int) -> int:
        """Roll out the next ``samples`` samples of every path, and choose the push after the last ones; returns the
        puck-samples rolled out (paths x samples)."""
        if samples < 1:
            raise ValueError(f"samples must be at least 1, got {samples}")
        if self.finished or self.rollout is None:
            return 0
        r = self.rollout
        done = r.advance(samples)
        self.judge.update(r.positions[done.start:done.stop], r.velocities[done.start:done.stop])
        if r.finished:
            self._choose()
        return len(done) * r.count

    def run(self) -> tuple[np.ndarray, float]:
        """The whole plan at once: (unit direction, puck speed)."""
        while not self.finished:
            self.advance(self.rollout.steps if self.rollout is not None else 1)
        assert self.direction is not None
        return self.direction, self.speed

    def _choose(self) -> None:
        r = self.rollout
        assert r is not None
        n_dirs, n_speeds = len(self.dirs), len(SPEEDS)
        ok = self.judge.successes(r.positions[-1], r.velocities[-1]).reshape(n_dirs, n_speeds, -1)
        # most robust first; then ends near the middle of the zone's x range (the puck travels farther than
        # planned more often than not), then slower
        end_x = r.positions[-1, :, 0].reshape(n_dirs, n_speeds, -1).mean(axis=2)
        if self.clear:
            # toward the centre line first: the model lets a puck pushed steeply into a rim slide along it, but
            # a pinned puck barely moves
            score = (ok.mean(axis=2) + 0.1 * self.dirs[:, :1] + 0.01 * np.arange(n_speeds)[None, :] / n_speeds)
        else:
            score = (ok.mean(axis=2) - 0.3 * np.abs(end_x - (X_CENTER - 0.5))
                     - 0.01 * np.arange(n_speeds)[None, :] / n_speeds)
        i, j = np.unravel_index(int(np.argmax(score)), score.shape)
        # the nominal path (offset 0, factor 1) of the chosen push: the retreat keeps clear of it (a copy: the
        # buffer may be reused by the next plan)
        self.path = r.positions.reshape(r.steps, n_dirs, n_speeds, 3, 4, 2)[:, i, j, 1, 1].copy()
        self.direction, self.speed = self.dirs[i], float(SPEEDS[j])
        self.success_share = float(ok[i, j].mean())


class PrepareSkill(Skill):
    """Get a puck stuck at a side rim or in a corner back into the hit zone, slow: choose a push (direction and
    puck speed) whose predicted path ends slow inside the zone, robustly (:class:`PushPlanner`); approach, push,
    then back off. The mallet pushes at the puck speed divided by ``push_ratio`` (puck speed after a push / mallet
    speed, measured ~1.3).

    The plan is spread over the first control steps (``plan_samples`` of every path each, so that no step costs much
    more than the others), made for where the filter predicts the puck when the plan is done (the puck is slow
    when prepare starts). Meanwhile the mallet closes in on the puck from where it is, up to ``plan_standoff``
    farther out than the approach's stop point: most pushes start on the mallet's side of the puck, and the gap
    keeps it clear of the puck whichever push the plan picks.

    A start with the puck on our side for ``clear_time`` seconds or more plans a clearance instead (``clearing``):
    the push that most robustly sends the puck over the centre line, often along the rim it is pressed against;
    the skill is done once the puck is over the line."""

    name = "prepare"

    def __init__(self, params: PrepareParams | None = None) -> None:
        super().__init__()
        self.p = params or PrepareParams()
        self.push_speed = 0.4
        self.phase = "plan"
        self.phase_steps = 0
        self.direction = np.array([0.0, 1.0])
        self.retreat_to = np.array(REACH[:2])
        self.path = np.zeros((1, 2))
        self.planner: PushPlanner | None = None
        #: this start clears the puck over the centre line (``clear_time``)
        self.clearing = False
        # made once here, so that a plan's first step does not pay for them: the candidate table, and the rollout's
        # memory, written through now (its first touch would cost a page fault per 4 KiB)
        self.candidates = PushCandidates(self.p)
        self.buffer = np.full(PuckRollout.buffer_size(MAX_CANDIDATE_PATHS, self.p.horizon), np.nan)

    def start(self, ctx: SkillContext) -> None:
        super().start(ctx)
        self.phase, self.phase_steps = "plan", 0
        self.clearing = ctx.side_timer >= self.p.clear_time
        pos, vel = ctx.puck.state()
        planner = PushPlanner(self.p, pos, self.candidates, self.buffer, self.clearing)
        calls = planner.calls_needed(self.p.plan_samples)
        if calls > 1 and norm(vel) > 0.0:
            # the last share runs at step ``calls``: plan for where the puck will be then
            planner = PushPlanner(self.p, ctx.puck.predict((calls - 1) * CONTROL_DT).position, self.candidates,
                                  self.buffer, self.clearing)
        self.planner = planner

    @property
    def x_max(self) -> float:
        """The far x bound of the approach and the push: a clearance's ``clear_x_max``, else the planning box's."""
        return self.p.clear_x_max if self.clearing else REACH[1]

    @property
    def stroke_active(self) -> bool:
        return self.phase in ("push", "retreat") and not self._done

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

    def _advance_plan(self, puck: np.ndarray) -> bool:
        """One share of the plan for the puck now at ``puck``; True once the push is chosen (the skill then
        approaches)."""
        if self.planner is None:
            raise RuntimeError("PrepareSkill.act before start: the plan needs the puck")
        self.planner.advance(self.p.plan_samples)
        if not self.planner.finished:
            return False
        assert self.planner.direction is not None
        if not self.clearing and self.planner.success_share < self.p.clear_below and self.planner.direction[0] < 0.0:
            # no push brings the puck into the zone (it is pressed against a rim) and the best one slides it along
            # toward our corner, where no clearance reaches it in time: clear it over the centre line now, not
            # after clear_time (pressed pucks slid toward the centre line still come off the rim often enough)
            self.clearing = True
            self.planner = PushPlanner(self.p, puck, self.candidates, self.buffer, clear=True)
            return False
        self.direction, self.path = self.planner.direction, self.planner.path
        top = MAX_PUSH_SPEED if self.direction[0] >= 0.0 else MAX_PUSH_SPEED_TOWARD_OUR_END
        self.push_speed = float(np.clip(self.planner.speed / self.p.push_ratio, 0.12, top))
        self.phase, self.phase_steps = "approach", 0
        return True

    def act(self, ctx: SkillContext) -> np.ndarray:
        self.steps += 1
        pos, vel = ctx.puck.state()
        if self.elapsed > self.p.max_time:
            self._done = True
        if self.phase == "plan":
            if norm(vel) > 0.3:
                self._done = True  # something else moved it: the plan is for a puck that is not there
            if not self._advance_plan(pos):
                standoff = R_CONTACT + self.p.backoff + self.p.plan_standoff
                return move(ctx, pos - unit(pos - ctx.ee[:2]) * standoff, gain=5.0, v_max=0.8)
        self.phase_steps += 1
        ee = ctx.ee[:2]
        d = self.direction
        if self.phase == "approach":
            pre = pos - d * (R_CONTACT + self.p.backoff)
            if norm(vel) > 0.3:
                self._done = True  # something else moved it
            err = norm(clamp_reach(pre, self.x_max) - ee)
            if err < 0.015 or (self.phase_steps > 100 and err < 0.05):
                self.phase, self.phase_steps = "push", 0
            # a push from the puck's far side: go around the puck, not through it toward our own corner
            return move(ctx, detour(ee, pos, clamp_reach(pre, self.x_max), self.x_max), gain=5.0, v_max=0.8,
                        x_max=self.x_max)
        if self.phase == "push":
            rel = ee - pos
            lateral = rel - d * float(rel @ d)
            # a clearance pushes through (a puck pinned at a rim starts slowly) and may run along the rim (ATACOM
            # holds the EE's y bound); a prepare stops at the first touch
            if self.clearing:
                ended = float(vel @ d) > self.push_speed or ee[0] + d[0] * 0.02 > self.x_max
            else:
                ended = float(vel @ d) > 0.1 or not in_reach(ee + d * 0.02, tol=0.0)
            if ended or self.phase_steps > 40:
                self.phase, self.phase_steps = "retreat", 0
                self.retreat_to = self._retreat_target(ee, d)
            v = d * self.push_speed - 6.0 * lateral
            if self.clearing and abs(ee[1]) > REACH[2] - 0.01 and v[1] * ee[1] > 0:
                # at the EE's y bound, beside a puck pressed against the rim: run along the bound (pressing into
                # it stalls the projection) and let the contact push the puck along the rim
                v = np.array([self.push_speed * math.copysign(1.0, d[0]), 0.0])
            return ctx.ctrl.project_ee_velocity(ctx.q, ctx.dq, v)
        # retreat: back away, out of the rebound's path, and let the puck come to rest before handing over (a plan
        # for a puck still rolling would run into it)
        if self.phase_steps > 150 or (self.phase_steps > 20 and norm(vel) < self.p.rest_speed):
            self._done = True
        if pos[0] < X_OWN_RIM + RETREAT_END_BAND and norm(ee - pos) < R_CONTACT + RETREAT_CLEARANCE:
            # still touching a puck at our end rim: straight away from it first (a sideways retreat in contact
            # dragged such a puck along the rim into our goal mouth, benchmarks/rim_pucks.py --start end; elsewhere
            # the same rule slowed pucks sliding along a side rim, which a touch in the retreat helps on)
            return move(ctx, clamp_reach(ee + unit(ee - pos) * 0.1), gain=4.0, v_max=0.6)
        if pos[0] > X_CENTER:
            # over the centre line (cleared, or a push that ran on): nothing left to wait for, and the retreat's
            # stroke flag must not hold the machine while the opponent plays it back (a goal against us in a full
            # game: the mallet waited 3 s at the retreat point, 1 m from our goal, and defend came 0.8 s late)
            self._done = True
        return move(ctx, self.retreat_to, gain=4.0, v_max=0.6)
