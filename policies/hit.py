"""The hit skill: approach a slow puck from behind its shot line and strike through it toward the goal, the shot
timed against the opponent's mallet."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from arena.specs import CONTROL_DT
from control.params import check_fields, choice, flag, integer, number, param
from policies.geometry import GOAL, NOMINAL_PUCK, R_CONTACT, REACH, detour, in_reach, move, norm, points_in_reach, unit
from policies.opponent import OpponentTracker
from policies.shots import Shot, bank_direction, direct_shot_clearances, plan_shot, shot_clearance
from policies.skill import Skill, SkillContext
from policies.strike import JointStroke, SpeedLimit, StrikePlanner, prioritised_acceleration, reach_bounds

#: the planned stroke's accelerations stay within this share of ATACOM's joint-acceleration bound (the rest is the
#: tracking's margin; 1.0 and 1.3 were no faster and scored less: docs/experiments/strike-planned.md)
ACCELERATION_SHARE = 0.9
#: the planned stroke's durations tried, x distance / speed: 2 is uniform acceleration, beyond 3 the cubic backs up
DURATION_FACTORS = (2.0, 2.2, 2.4, 2.6, 2.8)
#: [m] the planned stroke's path shifts across the shot by at most this to follow the puck's latest prediction
STROKE_CORRECTION = 0.08
#: the share of the command box (ATACOM's action box and safety net) the stroke's tracking allocates its
#: acceleration in: a little room for the rows' own correction, so that ATACOM need not scale the command
BOX_SHARE = 0.98
#: [m] the planned approach's posture pull yields to the EE motion this close to the puck (beyond contact), short of
#: the pre-hit point (backoff 0.2 behind contact)
NEAR_PUCK = 0.1


@dataclass(frozen=True)
class HitParams:
    """Settings of :class:`HitSkill` (the ``skills.hit`` section of a version file)."""

    section: ClassVar[str] = "skills.hit"

    hit_speed: float = param(0.8, number(0.1, 3.0), "[m/s] EE speed of the stroke")
    approach_speed: float = param(1.0, number(0.1, 3.0), "[m/s] EE speed toward the pre-hit point")
    backoff: float = param(0.20, number(0.02, 0.4), "[m] run-up: the pre-hit point lies this far behind contact")
    align_tolerance: float = param(0.006, number(0.0005, 0.1),
                                   "[m] the stroke starts once the EE is this close to the shot line (and slow)")
    bank: bool = param(False, flag(), "bank shots are candidates (they lose half their speed at the rim)")
    approach_patience: int = param(30, integer(0, 500), "steps after which the alignment may be late_factor looser")
    late_factor: float = param(1.5, number(1.0, 10.0), "after approach_patience steps: align_tolerance times this")
    max_time: float = param(6.0, number(0.5, 30.0), "[s] gives up after this long")
    timing: bool = param(True, flag(), "time the shot against the opponent tracker's predicted mallet")
    shot_speed: float = param(1.1, number(0.1, 5.0), "[m/s] puck speed assumed after the strike (timing)")
    clearance: float = param(0.04, number(0.0, 0.3), "[m] a timed shot waits until it passes the mallet this wide")
    max_wait: float = param(4.0, number(0.0, 15.0), "[s] waits for a clear shot at most this long")
    aim_offset: float = param(0.05, number(0.0, 0.095),
                              "[m] timed direct shots aim at the goal centre, +-this and +-twice this (<= 0.095)")
    aim_penalty: float = param(0.15, number(0.0, 5.0), "score cost (m of clearance per m) of aiming off centre")
    lateral_gain: float = param(10.0, number(0.0, 50.0), "[1/s] stroke: correction toward the line through the puck")
    fault_deadline: float = param(12.5, number(0.0, 14.9),
                                  "[s] the puck on our side this long: stop waiting (the referee faults at 15 s)")
    velocity_compensation: bool = param(True, flag(), "strike along the normal that sends a rolling puck along "
                                                      "the shot line")
    compensation_scale: float = param(0.5, number(0.0, 1.0),
                                      "share of the puck's motion across the line that the compensation cancels")
    speed_spread: float = param(0.03, number(0.0, 0.3),
                                "the clearance must hold for shot_speed x (1 +- this) too")
    strike_x_max: float = param(1.42, number(0.7, 1.5),
                                "[m] the stroke ends when the EE passes this x (ATACOM's ee_x_upper lies above)")
    urgent_time: float = param(0.6, number(0.0, 3.0), "[s] a puck leaving the strike zone within this is struck "
                                                      "without waiting (0: never)")
    closing_distance: float = param(0.25, number(0.0, 1.0),
                                    "[m] a puck coming at the mallet from closer triggers the strike")
    closing_tolerance: float = param(0.02, number(0.0, 1.0), "[m] ... if it is within this of the shot line")
    incoming_gain: float = param(0.45, number(0.0, 2.0), "a puck coming at the mallet leaves faster: shot_speed - "
                                                         "this x its velocity along the shot")
    strike: str = param("line", choice("line", "planned"),
                        "line: resolved-rate stroke at hit_speed from the settled posture; planned: a joint-space "
                        "stroke into a fast posture at the contact (policies.strike)")
    planned_speed: float = param(2.5, number(0.2, 3.0), "[m/s] planned strike: the mallet's speed along the shot at "
                                                        "contact, at most planned_fraction of the posture's limit")
    planned_fraction: float = param(0.95, number(0.1, 1.0),
                                    "planned strike: share of the posture's joint-velocity limit the stroke uses")
    planned_posture_gain: float = param(5.0, number(0.0, 30.0),
                                        "[1/s] planned strike: the approach's null-space pull toward the stroke's "
                                        "start posture")
    planned_posture_tolerance: float = param(0.15, number(0.01, 3.0),
                                             "[rad] planned strike: the stroke starts once every joint is this close "
                                             "to the start posture (or after approach_patience steps)")
    short_run_up: bool = param(False, flag(), "a shorter run-up at once where the full one's pre-hit point is out of "
                                                "reach (else only after max_wait s)")
    planned_tracking: float = param(15.0, number(1.0, 100.0),
                                    "[1/s] planned strike: bandwidth of the joint-space tracking of the stroke")
    timing_interval: int = param(1, integer(1, 10),
                                 "the timed shot is chosen every this many approach steps (kept in between): it "
                                 "is a third of an approach step's time")

    def __post_init__(self) -> None:
        check_fields(self)


@dataclass(frozen=True)
class StrikeTrigger:
    """Why a stroke started: aligned on the line, a puck closing in, or late (after approach_patience); and the
    timed shot's clearance (nan when untimed)."""

    aligned: bool
    closing: bool
    late: bool
    clearance: float


class HitSkill(Skill):
    """Approach a slow puck from behind its shot line, then strike through it toward the goal (direct or bank,
    chosen once at the start and re-aimed every step); done after the stroke or when the puck is gone."""

    name = "hit"

    def __init__(self, params: HitParams | None = None) -> None:
        super().__init__()
        self.p = params or HitParams()
        #: the clearance must hold for these multiples of shot_speed (the outgoing speed varies by about 5 %)
        self._speed_factors = ((1.0,) if self.p.speed_spread <= 0.0
                               else (1.0 - self.p.speed_spread, 1.0, 1.0 + self.p.speed_spread))
        #: the points of the goal mouth the timed direct shots aim at: the centre, +-aim_offset, +-twice that
        wide = min(2.0 * self.p.aim_offset, 0.095)
        self._direct_aims = np.array([0.0, -self.p.aim_offset, self.p.aim_offset, -wide, wide])
        self.phase = "approach"
        self.shot: Shot | None = None
        self.phase_steps = 0
        #: the planned strike's planner (built on first use, from the controller's bounds) and current stroke
        self._planner: StrikePlanner | None = None
        self.stroke: JointStroke | None = None
        #: the planned stroke's contact point and direction (robot frame)
        self._stroke_aim: tuple[np.ndarray, np.ndarray] | None = None
        #: the last timed shot's clearance and the approach steps since it was chosen
        self._timed_clear, self._timed_age = math.nan, 0

    def start(self, ctx: SkillContext) -> None:
        super().start(ctx)
        self.phase = "approach"
        self.phase_steps = 0
        self._timed_clear, self._timed_age = math.nan, 0
        pos, _ = ctx.puck.state()
        self.shot = plan_shot(pos, ctx.ee, ctx.opponent_ee, self.p.bank)

    @property
    def stroke_active(self) -> bool:
        return self.phase == "strike"

    def _direction(self, puck: np.ndarray, shot: Shot | None = None) -> np.ndarray:
        """Unit direction of ``shot`` (default: the planned one) from ``puck``: at its point of the goal mouth, or
        off the rim it banks on."""
        shot = shot if shot is not None else self.shot
        kind = shot.kind if shot is not None else "direct"
        if kind == "direct":
            return unit(GOAL + np.array([0.0, shot.aim_y if shot is not None else 0.0]) - puck)
        return bank_direction(puck, GOAL, 1.0 if kind == "bank+" else -1.0)

    def _aim(self, p: np.ndarray, vel: np.ndarray) -> np.ndarray:
        """The direction to strike along for the shot from ``p``: the shot line itself, or with
        ``velocity_compensation`` the contact normal that cancels the puck's own motion across the line. A contact
        changes only the normal part of the puck's velocity, so the part across the line (0.1-0.2 m/s for a puck
        still rolling) survives the strike and turns the shot by 5-8 degrees."""
        d = self._direction(p)
        if not self.p.velocity_compensation:
            return d
        along = float(vel @ d)
        across = vel - d * along
        return unit(d * self._shot_speed(along) - self.p.compensation_scale * across)

    def _shot_speed(self, along: float | np.ndarray) -> float | np.ndarray:
        """The puck speed after the strike for a puck moving at ``along`` m/s along the shot (see incoming_gain)."""
        return self.p.shot_speed - self.p.incoming_gain * np.minimum(along, 0.0)

    def _timed_shot(self, ctx: SkillContext, p: np.ndarray, tracker: OpponentTracker,
                    vel: np.ndarray) -> tuple[Shot, float]:
        """The candidate shot that passes the opponent widest if struck after the time the arm needs to get there
        (kept unless another one is clearly better), and the clearance of the one returned.

        The direct candidates are scored as arrays (each approach step evaluates them: a third of its time as a loop
        over candidates), the banks one by one."""
        ee = ctx.ee[:2]
        aims = self._direct_aims
        kinds = ["direct"] * len(aims) + (["bank+", "bank-"] if self.p.bank else [])
        dirs = np.empty((len(kinds), 2))
        dirs[: len(aims), 0] = GOAL[0] - p[0]
        dirs[: len(aims), 1] = aims - p[1]
        dirs[: len(aims)] /= np.hypot(dirs[: len(aims), 0], dirs[: len(aims), 1])[:, None]
        for i in range(len(aims), len(kinds)):
            dirs[i] = bank_direction(p, GOAL, 1.0 if kinds[i] == "bank+" else -1.0)
        pres = p - dirs * (R_CONTACT + self.p.backoff)
        delays = (np.hypot(pres[:, 0] - ee[0], pres[:, 1] - ee[1]) / self.p.approach_speed
                  + self.p.backoff / self.p.hit_speed + 0.1)
        factors = np.asarray(self._speed_factors)
        speeds = self._shot_speed(dirs @ vel)
        n_direct = len(aims)
        # direct shots meet no rim: all of them at every speed in one batch; banks one by one
        k = len(factors)
        model = getattr(ctx.puck, "model", NOMINAL_PUCK)  # the filter's, with its damping estimate
        batch = direct_shot_clearances(p, np.repeat(dirs[:n_direct], k, axis=0),
                                       (speeds[:n_direct, None] * factors[None, :]).ravel(), tracker,
                                       np.repeat(delays[:n_direct], k), damping=model.damping)
        clears = np.empty(len(kinds))
        clears[:n_direct] = batch.reshape(n_direct, k).min(axis=1)
        for i in range(n_direct, len(kinds)):
            clears[i] = min(shot_clearance(p, dirs[i], float(speeds[i]) * f, tracker, float(delays[i]), model=model)
                            for f in self._speed_factors)
        offsets = np.zeros(len(kinds))
        offsets[:n_direct] = aims
        scores = np.minimum(clears, 0.05)
        scores[:n_direct] -= self.p.aim_penalty * np.abs(aims)
        scores[n_direct:] -= 0.01
        # the goal-mouth edge leaves no room for aim errors: only when all else is blocked
        scores -= 0.04 * (np.abs(offsets) > self.p.aim_offset)
        scores -= 0.02 * (1.0 - dirs @ unit(p - ee))
        scores -= 1.0 * ~points_in_reach(pres, tol=0.02)
        best = int(np.argmax(scores))
        if self.shot is not None:
            for i, (kind, offset) in enumerate(zip(kinds, offsets, strict=True)):
                if kind == self.shot.kind and offset == self.shot.aim_y:
                    if scores[i] > scores[best] - 0.02:
                        best = i
                    break
        return Shot(np.zeros(2), kinds[best], float(offsets[best])), float(clears[best])

    def _start_strike(self, trigger: StrikeTrigger) -> None:
        """The approach is over: the stroke starts (a subclass may record ``trigger``, what made it start)."""
        self.phase, self.phase_steps = "strike", 0

    # ------------------------------------------------------------------------------------------ planned strike
    def bind(self, ctrl: Any) -> None:
        """A planned strike builds its planner with the controller's bounds here, and plans one stroke to warm up
        (the first IK and LP of a process cost several ms more than later ones)."""
        if self.p.strike == "planned" and self._planner is None:
            self._planner = StrikePlanner(reach_bounds(ctrl.cfg))
            puck = np.array([0.95, 0.1])
            d = unit(GOAL - puck)
            self._planner.contact_posture(puck, puck - d * R_CONTACT, d)

    def planner(self, ctx: SkillContext) -> StrikePlanner:
        """The planned strike's planner, with the bounds of the agent's own controller (built by :meth:`bind`, or
        here on first use)."""
        if self._planner is None:
            self.bind(ctx.ctrl)
        assert self._planner is not None
        return self._planner

    def _planned_speed(self, lp_speed: float) -> float:
        return min(self.p.planned_speed, self.p.planned_fraction * lp_speed)

    def _approach_posture(self, ctx: SkillContext, p: np.ndarray) -> np.ndarray:
        """The approach's null-space target for a puck at ``p``: the table's posture for ``p`` moved back along its
        joint velocities by half the stroke's duration (the stroke accelerates uniformly over ``backoff``: duration
        2 backoff / speed). Cheap: no IK, no LP."""
        q_tab, dq_tab, lp = self.planner(ctx).table.nearest(p)
        speed = self._planned_speed(lp)
        duration = 2.0 * self.p.backoff / max(speed, 1e-3)
        scale = speed / lp if lp > 0.0 else 0.0
        return q_tab - 0.5 * duration * scale * dq_tab

    def _plan_stroke(self, ctx: SkillContext) -> JointStroke:
        """The stroke from the command state: contact where the puck will be when the mallet arrives, along the aimed
        direction there, into the table's posture moved onto that point at the LP's joint velocities scaled to the
        speed. The duration is the shortest from 2 distance / speed (uniform acceleration) to 2.8 distance / speed
        (:data:`DURATION_FACTORS`) whose accelerations stay within ``ACCELERATION_SHARE`` of ATACOM's bound; where
        none does, at a speed scaled down until one does."""
        planner = self.planner(ctx)
        _, vel = ctx.puck.state()
        ee = ctx.ee[:2]
        budget = ACCELERATION_SHARE * ctx.ctrl.acc_bar
        duration = 2.0 * self.p.backoff / max(self.p.planned_speed, 1e-3)
        stroke, p_planned = None, None
        for _ in range(3):  # the contact time and the contact point depend on each other
            p = ctx.puck.predict(min(duration, 1.0)).position
            if p_planned is not None and norm(p - p_planned) < 0.002:
                break  # the contact point stands (a still puck): the plan is done (each round costs an IK and an LP)
            p_planned = p
            d = self._aim(p, vel)
            contact = p - d * R_CONTACT
            q_c, limit = planner.contact_posture(p, contact, d)
            speed = self._planned_speed(limit.speed)
            distance = max(norm(contact - ee), 0.02)
            stroke = self._fitted_stroke(ctx, planner, q_c, limit, speed, distance, budget)
            duration = stroke.duration
        assert stroke is not None
        self._stroke_aim = (contact.copy(), d.copy())
        return stroke

    @staticmethod
    def _fitted_stroke(ctx: SkillContext, planner: StrikePlanner, q_c: np.ndarray, limit: SpeedLimit, speed: float,
                       distance: float, budget: np.ndarray) -> JointStroke:
        """The stroke of the shortest duration factor (x distance / speed) whose accelerations fit ``budget``;
        where none does, the speed drops by 10 % and the factors are tried again (six times at most, then the last
        stroke tried)."""
        for _ in range(6):
            for factor in DURATION_FACTORS:
                duration = float(np.clip(factor * distance / max(speed, 1e-3), 0.08, 1.0))
                stroke = planner.stroke(ctx.q, ctx.dq, q_c, limit, speed, duration)
                if stroke.peak_acceleration_ratio(budget) <= 1.0:
                    return stroke
            speed *= 0.9
        return stroke

    def _track_stroke(self, ctx: SkillContext) -> np.ndarray:
        """The ATACOM action that follows the stroke, as a resolved acceleration: in task space the EE tracks the
        stroke's EE path (at the table height: a joint-space cubic rises a few mm, into ATACOM's height band, which
        then bends the stroke), in the null space the joints track the stroke's posture; feed-forward plus PD on the
        command state's error at ``planned_tracking``, allocated inside the command box with the EE's motion across
        the shot first (:func:`policies.strike.prioritised_acceleration`: where ATACOM's safety net caps a joint near
        its velocity bound, the other joints keep the mallet on its line) and projected by the controller (which
        keeps every constraint)."""
        assert self.stroke is not None and self._stroke_aim is not None
        t = (self.phase_steps - 1) * CONTROL_DT
        q_ref, dq_ref, ddq_ref = self.stroke.reference(t)
        if t >= self.stroke.duration:  # past the contact: keep the contact velocity (the follow phase brakes)
            q_ref = self.stroke.q_contact + self.stroke.dq_contact * (t - self.stroke.duration)
            dq_ref, ddq_ref = self.stroke.dq_contact, np.zeros_like(ddq_ref)
        w = self.p.planned_tracking
        ref = self.planner(ctx).kin.at(q_ref)
        pos, jac, bias = ctx.ctrl.rows.cartesian(ctx.q, ctx.dq)
        J = jac[0]
        p_ref = np.array([ref.ee[0], ref.ee[1], ctx.ctrl.rows.height])
        remaining = self.stroke.duration - t
        if remaining > 0.0:
            # the puck as seen now: shift the path across the shot so that it still meets the puck's contact point
            # (the line stroke's lateral_gain does the same); along the shot the timing stays as planned
            contact, d = self._stroke_aim
            offset = ctx.puck.predict(remaining).position - d * R_CONTACT - contact
            across = offset - d * float(offset @ d)
            p_ref[:2] += np.clip(across, -STROKE_CORRECTION, STROKE_CORRECTION)
        v_ref = ref.J @ dq_ref
        a_ref = ref.J @ ddq_ref + bias[0]
        v_ref[2] = a_ref[2] = 0.0
        a_des = a_ref + w * w * (p_ref - pos[0]) + 2.0 * w * (v_ref - J @ ctx.dq)
        joint = ddq_ref + w * w * (q_ref - ctx.q) + 2.0 * w * (dq_ref - ctx.dq)
        # the EE task first (across the shot before along it), the joints' path in what is left, inside the box
        low, high = ctx.ctrl.joint_acceleration_bounds(ctx.q, ctx.dq)
        ddq = prioritised_acceleration(J, a_des - bias[0], joint, self._stroke_aim[1], BOX_SHARE * low,
                                       BOX_SHARE * high)
        return ctx.ctrl.project_joint_acceleration(ctx.q, ctx.dq, ddq)

    def _pre_hit(self, p: np.ndarray, d: np.ndarray) -> np.ndarray:
        """The pre-hit point behind the puck on the shot line: ``backoff`` behind contact, or the longest run-up
        down to 3 cm whose point is in reach when that one is not (a puck near our end or a side rim: the clamped
        point lies off the line, and the stroke never started, 17 of 17 timeouts in 200 ideal hit episodes)."""
        pre = p - d * (R_CONTACT + self.p.backoff)
        if in_reach(pre) or (not self.p.short_run_up and self.elapsed <= self.p.max_wait):
            return pre
        for backoff in np.linspace(self.p.backoff, 0.03, 8):
            short = p - d * (R_CONTACT + backoff)
            if in_reach(short):
                return short
        return pre

    def act(self, ctx: SkillContext) -> np.ndarray:
        self.steps += 1
        self.phase_steps += 1
        if self.shot is None:
            self.start(ctx)
        pos, vel = ctx.puck.state()
        ee = ctx.ee[:2]
        if self.elapsed > self.p.max_time:
            self._done = True
        if self.phase == "approach":
            lead = min(1.0, norm(ee - pos) / self.p.approach_speed + 0.1)
            p = ctx.puck.predict(lead).position
            d = self._aim(p, vel)
            pre = self._pre_hit(p, d)
            if not in_reach(pre, tol=0.03) and self.phase_steps > 5:
                # the shot line starts out of reach (puck moved): re-plan
                self.shot = plan_shot(p, ctx.ee, ctx.opponent_ee, self.p.bank)
                self._timed_clear = math.nan  # the timed shot is chosen again
                d = self._aim(p, vel)
                pre = self._pre_hit(p, d)
            tracker = ctx.extra.get("opponent")
            clear_ok, clear = True, math.nan
            if self.p.timing and isinstance(tracker, OpponentTracker) and tracker.known:
                # without a reliable fit of the opponent's motion yet, wait for one (up to max_wait); and never wait
                # into the referee's 15 s fault (against a still mallet in front of the goal a clear shot is rare)
                clear_ok = self.elapsed > self.p.max_wait or ctx.side_timer > self.p.fault_deadline
                if tracker.reliable:
                    if math.isnan(self._timed_clear) or self._timed_age >= self.p.timing_interval:
                        self.shot, self._timed_clear = self._timed_shot(ctx, p, tracker, vel)
                        self._timed_age = 0
                    self._timed_age += 1
                    clear = self._timed_clear
                    d = self._aim(p, vel)
                    pre = self._pre_hit(p, d)
                    clear_ok = clear_ok or clear >= self.p.clearance
                if self.p.urgent_time > 0.0 and not clear_ok and norm(vel) > 0.05:
                    # a rolling puck about to leave the strike zone is struck now: waiting would lose it to the
                    # prepare skill (or to the other half), and a blocked shot costs no more than a lost puck
                    ahead = ctx.puck.predict(self.p.urgent_time).position
                    clear_ok = not (REACH[0] + 0.1 <= ahead[0] <= self.p.strike_x_max - 0.1
                                    and abs(ahead[1]) <= REACH[2] - 0.04)
            # do not run through the puck on the way to the pre-hit point (a mallet in front of it, after a prepare
            # or a defend, would knock it toward our own goal): go around it
            way_target = detour(ee, p, pre)
            posture_ok, approach_posture = True, None
            if self.p.strike == "planned":
                approach_posture = self._approach_posture(ctx, p)
                posture_ok = (float(np.abs(ctx.q - approach_posture).max()) < self.p.planned_posture_tolerance
                              or self.phase_steps > self.p.approach_patience)
            behind = float((p - ee) @ d)
            lateral = abs(float((ee - p)[0] * d[1] - (ee - p)[1] * d[0]))
            slow = norm(ctx.ee_velocity) < 0.5
            # a puck coming at the mallet does not wait for a perfect alignment: strike before it arrives, if the
            # shot is clear (a blocked shot is worse than letting the puck run into the waiting mallet)
            closing = (norm(pos - ee) < R_CONTACT + self.p.closing_distance
                       and float(vel @ (ee - pos)) > 0.0)
            closing = closing and lateral < self.p.closing_tolerance
            late = self.phase_steps > self.p.approach_patience and lateral < self.p.late_factor * self.p.align_tolerance
            aligned = lateral < self.p.align_tolerance and slow and clear_ok and posture_ok
            # a planned stroke from a moving arm leaves its line (joints near their velocity bound, where ATACOM's
            # safety net caps their acceleration: the rolling pucks' wide shots), so it starts from a slow mallet
            # whatever started it (wide 0.135 -> 0.095 of 200 ideal episodes; docs/experiments/strike-planned.md),
            # unless the referee's 15 s fault is near (as clear_ok stops waiting for a clear shot then)
            ready = slow or self.p.strike != "planned" or ctx.side_timer > self.p.fault_deadline
            if behind > R_CONTACT + 0.01 and (aligned or ((closing or late) and clear_ok and ready)):
                self._start_strike(StrikeTrigger(aligned, closing, late, clear))
                if self.p.strike == "planned":
                    self.stroke = self._plan_stroke(ctx)
                    self.phase_steps = 1
                    return self._track_stroke(ctx)
            if self.p.strike == "planned":
                # the pull into the stroke's start posture must not yield to the EE motion (ATACOM's
                # posture_scaling): scaled, it leaves the posture unreached and hit success fell from 0.68 to 0.44;
                # except going around the puck or near it, where the pull dragged the mallet into it (an own goal)
                going_around = not np.array_equal(way_target, pre)  # detour heads for a waypoint
                near_puck = going_around or norm(ee - p) < R_CONTACT + NEAR_PUCK
                return move(ctx, way_target, gain=5.0, v_max=self.p.approach_speed, posture=approach_posture,
                            posture_gain=self.p.planned_posture_gain, posture_scaling=near_puck)
            return move(ctx, way_target, gain=5.0, v_max=self.p.approach_speed)
        if self.phase == "strike" and self.p.strike == "planned" and self.stroke is not None:
            moving_away = float(vel @ self._direction(pos)) > 0.5 * self.stroke.speed
            past = (self.phase_steps - 1) * CONTROL_DT > self.stroke.duration + 0.06
            if moving_away or past or ee[0] > self.p.strike_x_max:
                self.phase, self.phase_steps = "follow", 0
            else:
                return self._track_stroke(ctx)
        if self.phase == "strike":
            # contact time at the stroke speed
            t_c = max(0.0, norm(pos - ee) - R_CONTACT) / self.p.hit_speed
            p = ctx.puck.predict(min(t_c, 0.5)).position
            d = self._aim(p, vel)
            # follow the line through the puck along d; pass through it by 5 cm
            through = p + d * 0.05
            rel = ee - p
            lateral = rel - d * float(rel @ d)
            v = d * self.p.hit_speed - self.p.lateral_gain * lateral
            moving_away = float(vel @ d) > 0.4
            if moving_away or self.phase_steps > 40 or float((ee - through) @ d) > 0 or ee[0] > self.p.strike_x_max:
                self.phase, self.phase_steps = "follow", 0
            return ctx.ctrl.project_ee_velocity(ctx.q, ctx.dq, v)
        # follow-through: brake and hold
        if self.phase_steps > 12:
            self._done = True
        if self.p.strike == "planned" and self.phase_steps <= 6:
            # the planned stroke leaves at up to 2 m/s with the joints near their bounds: brake in joint space
            return ctx.ctrl.project_joint_acceleration(ctx.q, ctx.dq, -ctx.dq / 0.06)
        return move(ctx, ee, gain=1.0, v_max=0.2)

