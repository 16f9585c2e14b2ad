"""Base skills: the shared interface, shot geometry (direct / bank), the opponent tracker and the scripted skills
driving the arm through ATACOM (learned skills: tests/policies/test_learned.py)."""

from __future__ import annotations

import numpy as np
import pytest

from arena.kinematics import RobotModel
from arena.specs import BASE_X, CONTROL_DT, TABLE
from arena.world import AirHockeyWorld
from control.atacom import AtacomController, load_atacom_config
from control.puck_filter import GOAL_HALF, X_OWN_RIM, Y_RIM, PuckFilter, predict_state, time_to_line
from policies.defend import DefendSkill
from policies.geometry import DETOUR_CLEARANCE, GOAL, R_CONTACT, REACH, detour, goal_threat, move
from policies.hit import HitParams, HitSkill, StrikeTrigger
from policies.home import HomeParams, HomeSkill
from policies.opponent import OpponentTracker
from policies.shots import bank_direction, direct_shot_clearances, plan_shot, shot_clearance
from policies.skill import Skill
from tests.policies.context import skill_context


def _play(skill: Skill, ctrl: AtacomController, puck_world: tuple, puck_vel: tuple = (0.0, 0.0, 0.0),
          steps: int = 150) -> tuple[AirHockeyWorld, list[np.ndarray]]:
    world = AirHockeyWorld("iiwa14", 1, seed=0)
    world.reset(puck_position=puck_world, puck_velocity=puck_vel)
    obs = world.observe(1)
    ctrl.reset(obs[6:13], obs[13:20])
    puck, kin = PuckFilter(), RobotModel("iiwa14", gravity=False)
    actions = []
    ctx = skill_context(world, ctrl, puck, kin)
    skill.start(ctx)
    for _ in range(steps):
        action = skill.act(ctx)
        actions.append(action)
        world.step([ctrl.step(action, ctx.obs[6:13], ctx.obs[13:20])])
        ctx = skill_context(world, ctrl, puck, kin)
        if skill.done:
            break
    return world, actions


def test_bank_direction_reaches_the_goal_after_one_bounce():
    start = np.array([1.0, -0.2])
    d = bank_direction(start, GOAL, 1.0)
    assert d[0] > 0 and d[1] > 0
    # follow the ray to the rim, bounce with the slope ratio e_n / e_t, and check the x where y returns to 0
    t_wall = (Y_RIM - start[1]) / d[1]
    hit = start + d * t_wall
    slope_after = (d[1] / d[0]) * (0.76 / 0.84)
    x_goal = hit[0] + Y_RIM / slope_after
    assert x_goal == pytest.approx(GOAL[0], abs=1e-6)


def test_plan_shot_direct_when_free_bank_when_blocked():
    puck, ee = np.array([1.0, 0.0]), np.array([0.7, 0.0, 0.16])
    assert plan_shot(puck, ee, None).kind == "direct"
    blocker = np.array([2.3, 0.0])
    assert plan_shot(puck, ee, blocker).kind.startswith("bank")
    assert plan_shot(puck, ee, blocker, bank=False).kind == "direct"


def test_home_skill_returns_and_finishes(ctrl):
    skill = HomeSkill(HomeParams(x_home=0.75, y_home=0.1))
    world, actions = _play(skill, ctrl, (0.5, 0.0), steps=200)
    assert np.linalg.norm(world.ee_position(1)[:2] - [0.75, 0.1]) < 0.04
    assert skill.done and len(actions) < 200
    assert all(a.shape == (ctrl.action_dim,) for a in actions)


class _RecordingHit(HitSkill):
    """Keeps why each stroke started (the hook benchmarks/hit_outcomes.py uses)."""

    def __init__(self, params: HitParams | None = None) -> None:
        super().__init__(params)
        self.triggers: list[StrikeTrigger] = []

    def _start_strike(self, trigger: StrikeTrigger) -> None:
        self.triggers.append(trigger)
        super()._start_strike(trigger)


def test_hit_skill_strikes_a_resting_puck_forward(ctrl):
    skill = _RecordingHit()
    world, _ = _play(skill, ctrl, (-0.5, 0.0), steps=120)
    _, vel = world.puck_state()
    assert vel[0] > 0.5  # shot toward the opponent
    assert skill.done or skill.phase == "follow"
    # one stroke, started on the line behind a puck at rest; no opponent seen: untimed
    assert len(skill.triggers) == 1
    assert skill.triggers[0].aligned and not skill.triggers[0].closing and np.isnan(skill.triggers[0].clearance)


def test_defend_skill_slows_the_puck(ctrl):
    skill = DefendSkill()
    world, _ = _play(skill, ctrl, (0.4, 0.0), (-2.0, 0.0, 0.0), steps=150)
    pos, vel = world.puck_state()
    assert np.linalg.norm(vel[:2]) < 1.0
    assert pos[0] > -0.974  # not in our goal


def test_project_ee_velocity_posture_argument(ctrl):
    """posture=None is the q0 pull (default behaviour unchanged); an explicit target changes only the null-space
    part."""
    q, dq = ctrl.spec.q0.copy(), np.zeros(7)
    v = np.array([0.3, 0.1])
    a0 = ctrl.project_ee_velocity(q, dq, v)
    assert np.array_equal(a0, ctrl.project_ee_velocity(q, dq, v, posture=ctrl.spec.q0))
    assert np.array_equal(a0, ctrl.project_ee_velocity(q, dq, v, posture_gain=ctrl.cfg.posture_gain))
    a1 = ctrl.project_ee_velocity(q, dq, v, posture=ctrl.spec.q0 + 0.2, posture_gain=3.0)
    assert not np.allclose(a0, a1)


def test_opponent_tracker_predicts_a_periodic_sweep():
    tr = OpponentTracker()
    assert not tr.known
    for i in range(50):
        tr.update(i * 0.02, np.array([2.37, 0.16 * np.cos(3.0 * i * 0.02)]))
    assert tr.reliable
    t_last = 49 * 0.02
    for dt in (0.3, 0.8, 1.2):
        assert abs(tr.predict(dt)[1] - 0.16 * np.cos(3.0 * (t_last + dt))) < 0.01
    tr.reset()
    assert not tr.known


def test_shot_clearance_sees_the_blocking_mallet():
    tr = OpponentTracker()
    for i in range(30):
        tr.update(i * 0.02, np.array([2.37, 0.0]))
    puck = np.array([1.0, 0.0])
    assert shot_clearance(puck, np.array([1.0, 0.0]), 1.1, tr, 0.2) < 0.0  # straight at a still mallet
    d = (GOAL + np.array([0.0, 0.1]) - puck) / np.linalg.norm(GOAL + np.array([0.0, 0.1]) - puck)
    assert shot_clearance(puck, d, 1.1, tr, 0.2) > 0.0
    assert shot_clearance(puck, d, 0.2, tr, 0.2) == -1.0  # too slow to get there


def test_shot_clearance_covers_the_passage_to_the_goal_line():
    # the hit task's opponent sweeps y = 0.16 cos 3t: for some strike delays the mallet is clear when a slow puck
    # reaches the contact line in front of it (the old, one-instant check) but comes across before the puck is past;
    # the passage check sees that
    tr = OpponentTracker()
    for i in range(50):
        t = i * 0.02
        tr.update(t, np.array([2.37, 0.16 * np.cos(3.0 * t)]))
    puck, d = np.array([1.0, 0.0]), np.array([1.0, 0.0])
    opp_x = float(tr.predict(0.0)[0])
    contact_line = time_to_line(puck, d * 1.1, opp_x - R_CONTACT, horizon=2.5)
    beside = time_to_line(puck, d * 1.1, opp_x, horizon=2.5)
    one_instant, alongside, passage = [], [], []
    for delay in np.linspace(0.0, 2.0, 41):
        one_instant.append(abs(float(contact_line.position[1] - tr.predict(delay + contact_line.t)[1])) - R_CONTACT)
        alongside.append(abs(float(beside.position[1] - tr.predict(delay + beside.t)[1])) - R_CONTACT)
        passage.append(shot_clearance(puck, d, 1.1, tr, float(delay)))
    one_instant, alongside, passage = map(np.array, (one_instant, alongside, passage))
    # never clearer than when the puck is alongside the mallet (up to the 6-sample resolution)
    assert (passage <= alongside + 0.02).all()
    assert ((one_instant > 0.02) & (passage < 0.0)).any()


def test_opponent_tracker_fits_x_when_the_mallet_also_moves_along_the_table():
    # the hit task's opponent: x = 0.65 + 0.05 sin 6t in its frame (here 2.37 - that), y = 0.16 cos 3t
    def xy(t: float) -> np.ndarray:
        return np.array([2.37 - 0.05 * np.sin(6.0 * t), 0.16 * np.cos(3.0 * t)])

    fitted, mean_only = OpponentTracker(), OpponentTracker(fit_x=False)
    for i in range(50):
        fitted.update(i * 0.02, xy(i * 0.02))
        mean_only.update(i * 0.02, xy(i * 0.02))
    dts = np.array([0.2, 0.5, 0.9])
    truth = np.array([xy(49 * 0.02 + dt) for dt in dts])
    assert np.abs(fitted.predict_many(dts) - truth).max() < 0.01
    assert np.abs(mean_only.predict_many(dts)[:, 0] - truth[:, 0]).max() > 0.03
    # predict and predict_many agree
    assert np.allclose(fitted.predict(0.5), fitted.predict_many(np.array([0.5]))[0])


@pytest.mark.parametrize("compensate", [False, True])
def test_hit_velocity_compensation_cancels_the_puck_motion_across_the_line(compensate: bool) -> None:
    skill = HitSkill(HitParams(shot_speed=1.1, velocity_compensation=compensate, compensation_scale=1.0))
    p, vel = np.array([1.0, 0.0]), np.array([0.0, 0.2])  # rolling across the shot line at 0.2 m/s
    d = skill._direction(p)
    n = skill._aim(p, vel)
    # a contact changes only the velocity along its normal n: what survives across n plus the strike along it
    outgoing = (vel - n * float(vel @ n)) + n * 1.1
    angle = abs(np.degrees(np.arctan2(d[0] * outgoing[1] - d[1] * outgoing[0], float(d @ outgoing))))
    if compensate:
        assert angle < 0.5
    else:
        assert np.allclose(n, d) and angle > 8.0


def test_hit_compensation_scale_turns_the_strike_by_that_share():
    p, vel = np.array([1.0, 0.0]), np.array([0.0, 0.2])
    full, half = HitSkill(HitParams(compensation_scale=1.0)), HitSkill(HitParams(compensation_scale=0.5))
    d = full._direction(p)

    def turn(n: np.ndarray) -> float:
        return float(np.arctan2(d[0] * n[1] - d[1] * n[0], float(d @ n)))

    assert turn(half._aim(p, vel)) == pytest.approx(0.5 * turn(full._aim(p, vel)), rel=0.02)
    assert np.allclose(HitSkill(HitParams(compensation_scale=0.0))._aim(p, vel), d)


def test_hit_shot_speed_grows_for_a_puck_coming_at_the_mallet():
    skill = HitSkill(HitParams(shot_speed=1.1, incoming_gain=0.45))
    assert skill._shot_speed(-0.2) == pytest.approx(1.19)
    assert skill._shot_speed(0.3) == pytest.approx(1.1)  # moving away: the strike still sets the speed
    assert np.allclose(skill._shot_speed(np.array([-0.4, 0.0])), [1.28, 1.1])
    assert HitSkill(HitParams(shot_speed=1.1, incoming_gain=0.0))._shot_speed(-0.2) == 1.1


@pytest.mark.parametrize("scale", [1.0, 0.5])
def test_hit_strikes_a_puck_rolling_across_its_line_toward_the_goal(ctrl, scale: float):
    skill = HitSkill(HitParams(compensation_scale=scale))
    world, _ = _play(skill, ctrl, (-0.45, -0.05), puck_vel=(0.0, 0.12, 0.0), steps=200)
    pos, vel = world.puck_state()
    assert vel[0] > 0.5
    # heading for the goal mouth: the straight line ahead crosses the goal line inside it
    t = (0.974 - pos[0]) / vel[0]
    assert abs(pos[1] + vel[1] * t) < 0.125


def test_direct_shot_clearances_equal_the_one_by_one_clearance():
    rng = np.random.default_rng(0)
    for _ in range(40):
        tr = OpponentTracker()
        phase = rng.uniform(0.0, 6.0)
        for i in range(40):
            t = i * 0.02
            tr.update(t, np.array([2.37 - 0.05 * np.sin(6 * t + phase), 0.16 * np.cos(3 * t + phase)]))
        p = rng.uniform([0.7, -0.42], [1.4, 0.42])
        aims = rng.uniform(-0.095, 0.095, 5)
        dirs = np.array([(GOAL + [0.0, a] - p) / np.linalg.norm(GOAL + [0.0, a] - p) for a in aims])
        speeds, delays = rng.uniform(0.3, 1.5, 5), rng.uniform(0.1, 0.8, 5)
        expected = [shot_clearance(p, d, s, tr, dl) for d, s, dl in zip(dirs, speeds, delays, strict=True)]
        assert np.abs(direct_shot_clearances(p, dirs, speeds, tr, delays) - expected).max() < 1e-12


def test_detour_keeps_a_clear_way_and_goes_around_a_puck_in_the_way():
    puck = np.array([0.95, -0.2])
    behind = np.array([0.70, -0.22])
    # a clear way, and a way that leads away from the puck (backing off to the run-up point): the target itself
    assert np.array_equal(detour(np.array([0.70, 0.10]), puck, np.array([0.70, -0.05])), np.array([0.70, -0.05]))
    assert np.array_equal(detour(np.array([0.88, -0.2]), puck, behind), behind)
    # from in front of the puck, straight through it: a waypoint beside it, on the mallet's side (below the way)
    ee = np.array([1.20, -0.25])
    waypoint = detour(ee, puck, behind)
    way = (behind - ee) / np.linalg.norm(behind - ee)
    across = np.array([-way[1], way[0]])
    assert float((ee - puck) @ across) > 0.0
    assert float((waypoint - puck) @ across) == pytest.approx(DETOUR_CLEARANCE)
    assert waypoint[1] < puck[1]
    assert float((waypoint - puck) @ way) == pytest.approx(0.03)
    # the mallet's side out of reach (the EE box's y bound): the other side
    near_rim = detour(np.array([1.20, -0.43]), np.array([0.95, -0.38]), np.array([0.70, -0.43]))
    assert near_rim[1] > -0.38 + R_CONTACT


def test_hit_from_in_front_of_the_puck_goes_around_it_and_shoots_forward(ctrl):
    """A hit that starts with the mallet between the puck and the centre line (after a prepare's retreat) must not
    knock the puck toward our own goal on its way to the run-up point."""
    world = AirHockeyWorld("iiwa14", 1, seed=0)
    world.reset(puck_position=(0.6, 0.0))  # out of the way, on the other half
    obs = world.observe(1)
    ctrl.reset(obs[6:13], obs[13:20])
    puck, kin = PuckFilter(), RobotModel("iiwa14", gravity=False)
    ctx = skill_context(world, ctrl, puck, kin)
    for _ in range(100):  # the mallet to robot (1.22, -0.36): in front of where the puck will lie
        action = move(ctx, np.array([1.22, -0.36]), gain=5.0, v_max=1.0)
        world.step([ctrl.step(action, ctx.obs[6:13], ctx.obs[13:20])])
        ctx = skill_context(world, ctrl, puck, kin)
    world.set_puck((-0.525, -0.217), (0.0, 0.05, 0.0))  # still rolling off the rim, slowly
    puck = PuckFilter()
    ctx = skill_context(world, ctrl, puck, kin)
    skill = _RecordingHit(HitParams(timing=False))
    skill.start(ctx)
    first_move = None
    for _ in range(250):
        action = skill.act(ctx)
        world.step([ctrl.step(action, ctx.obs[6:13], ctx.obs[13:20])])
        ctx = skill_context(world, ctrl, puck, kin)
        _, vel = world.puck_state()
        if first_move is None and np.linalg.norm(vel[:2]) > 0.05:
            first_move = (skill.phase, vel.copy())
        if skill.done:
            break
    assert first_move is not None
    phase, vel = first_move
    assert phase in ("strike", "follow")  # untouched until the stroke
    assert vel[0] > 0.5  # and then shot forward


def _tracked(position: tuple[float, float], velocity: tuple[float, float], steps: int = 30) -> PuckFilter:
    """A filter fed ``steps`` observations of a puck moving on the nominal model from ``position`` (robot frame)."""
    puck = PuckFilter()
    for k in range(steps):
        puck.update(predict_state(np.array(position), np.array(velocity), k * CONTROL_DT).position)
    return puck


def test_goal_threat_blocks_a_slow_puck_headed_for_our_mouth_unless_the_mallet_is_in_its_way():
    home = np.array([0.68, 0.0])
    # creeping along our end rim toward the mouth (off a side rim): block where it enters the area before the mouth
    creeping = _tracked((X_OWN_RIM + 0.01, -0.45), (-0.02, 0.35))
    block = goal_threat(creeping, home)
    assert block is not None
    assert block[0] == REACH[0] and -GOAL_HALF - 0.06 < block[1] < -GOAL_HALF
    # once the mallet stands there, the path runs into it: nothing more to do
    assert goal_threat(creeping, block) is None
    # slowly at the goal from the field, with the mallet at home in its way, and with the mallet aside
    straight = _tracked((0.95, 0.05), (-0.5, 0.0))
    assert goal_threat(straight, home) is None
    aside = goal_threat(straight, np.array([0.8, 0.35]))
    assert aside is not None and abs(aside[1] - 0.05) < 0.01 and aside[0] < X_OWN_RIM + 0.13
    # moving away from the mouth, too fast (defend's), or at rest: none
    assert goal_threat(_tracked((X_OWN_RIM + 0.01, -0.2), (0.0, -0.35)), home) is None
    assert goal_threat(_tracked((1.2, 0.05), (-1.5, 0.0)), np.array([0.8, 0.35])) is None
    assert goal_threat(_tracked((0.65, 0.05), (0.0, 0.0)), np.array([0.8, 0.35])) is None


@pytest.mark.parametrize("gap, vx, vy", [(0.06, -0.08, 0.4), (0.09, -0.08, 0.3)])
def test_home_blocks_a_puck_that_creeps_along_our_end_rim_into_the_mouth(ctrl, gap: float, vx: float, vy: float):
    """benchmarks/rim_pucks.py --start corner: a puck back off a side rim crept along our end rim, between the ready
    pose's mallet (x = 0.68) and the goal line, into our goal (3 own goals in 100). Both of these scored against the
    home skill before it blocked."""
    world = AirHockeyWorld("iiwa14", 1, seed=0)
    world.reset(puck_position=(X_OWN_RIM + gap - BASE_X, -0.42), puck_velocity=(vx, vy, 0.0))
    obs = world.observe(1)
    ctrl.reset(obs[6:13], obs[13:20])
    puck, kin = PuckFilter(), RobotModel("iiwa14", gravity=False)
    ctx = skill_context(world, ctrl, puck, kin)
    skill = HomeSkill()
    skill.start(ctx)
    for _ in range(250):  # 5 s: the puck reaches the mouth after about 1 s
        world.step([ctrl.step(skill.act(ctx), ctx.obs[6:13], ctx.obs[13:20])])
        ctx = skill_context(world, ctrl, puck, kin)
        assert world.puck_state()[0][0] > -TABLE.half_length  # never in our goal


class _StartSpeedHit(_RecordingHit):
    """Also keeps the mallet's speed when each stroke started."""

    def __init__(self, params: HitParams | None = None) -> None:
        super().__init__(params)
        self.start_speeds: list[float] = []
        self._ee_speed = 0.0

    def act(self, ctx):  # noqa: ANN001, ANN201 - the Skill interface
        self._ee_speed = float(np.linalg.norm(ctx.ee_velocity))
        return super().act(ctx)

    def _start_strike(self, trigger: StrikeTrigger) -> None:
        self.start_speeds.append(self._ee_speed)
        super()._start_strike(trigger)


def test_planned_stroke_starts_from_a_slow_mallet():
    # a puck rolling at the mallet at 0.6 m/s: the closing trigger used to start the planned stroke while the
    # mallet still moved at 0.59 m/s, and the shot went back toward our own half (vx -0.33); from a slow mallet it
    # goes forward
    ctrl = AtacomController("iiwa14", load_atacom_config(height_mode="equality", posture_scaling=True))
    skill = _StartSpeedHit(HitParams(strike="planned", shot_speed=2.6, aim_offset=0.03, compensation_scale=1.0))
    world, _ = _play(skill, ctrl, (-0.3, 0.0), (-0.6, 0.0, 0.0), steps=150)
    assert skill.start_speeds and max(skill.start_speeds) < 0.5
    assert world.puck_state()[1][0] > 1.0


@pytest.mark.parametrize("short_run_up", [False, True])
def test_a_puck_near_our_end_is_struck_at_once_with_a_short_run_up(short_run_up: bool) -> None:
    # a still puck 0.27 m in front of our end (robot frame x 0.80): the full run-up's pre-hit point (0.28 m behind
    # it) lies beyond the reach box, so the mallet waited at the clamped point, off the line, until max_wait (a
    # striker fault in a full game); with short_run_up it lines up on a shorter run-up and strikes
    ctrl = AtacomController("iiwa14", load_atacom_config(height_mode="equality", posture_scaling=True))
    skill = _RecordingHit(HitParams(strike="planned", shot_speed=2.6, aim_offset=0.02, compensation_scale=1.0,
                                    short_run_up=short_run_up, timing=False))
    world, _ = _play(skill, ctrl, (-0.71, -0.2), steps=125)
    if short_run_up:
        assert len(skill.triggers) == 1
        assert world.puck_state()[1][0] > 0.5
    else:
        assert not skill.triggers
        assert abs(world.puck_state()[1][0]) < 0.05



class _CountingHit(HitSkill):
    """Counts the timed shot's evaluations."""

    def __init__(self, params: HitParams | None = None) -> None:
        super().__init__(params)
        self.evaluations = 0

    def _timed_shot(self, *args):  # noqa: ANN002, ANN202
        self.evaluations += 1
        return super()._timed_shot(*args)


@pytest.mark.parametrize("interval", [1, 3])
def test_the_timed_shot_is_chosen_every_timing_interval_approach_steps(ctrl, interval: int):
    # an opponent sweeping in front of its goal: the approach waits for a clear shot, choosing the timed shot on
    # every interval-th step and keeping it in between
    tracker = OpponentTracker()
    for i in range(50):
        tracker.update(i * 0.02, np.array([2.37, 0.05 * np.cos(3.0 * i * 0.02)]))
    assert tracker.reliable
    world = AirHockeyWorld("iiwa14", 1, seed=0)
    world.reset(puck_position=(-0.5, 0.0), puck_velocity=(0.0, 0.0, 0.0))
    obs = world.observe(1)
    ctrl.reset(obs[6:13], obs[13:20])
    puck, kin = PuckFilter(), RobotModel("iiwa14", gravity=False)
    skill = _CountingHit(HitParams(timing_interval=interval, strike="planned"))
    ctx = skill_context(world, ctrl, puck, kin)
    ctx.extra["opponent"] = tracker
    skill.start(ctx)
    approach_steps, shots = 0, []
    for _ in range(40):
        if skill.phase != "approach":
            break
        before = skill.evaluations
        action = skill.act(ctx)
        approach_steps += 1
        shots.append((skill.evaluations > before, skill.shot))
        world.step([ctrl.step(action, ctx.obs[6:13], ctx.obs[13:20])])
        ctx = skill_context(world, ctrl, puck, kin)
        ctx.extra["opponent"] = tracker
    assert approach_steps >= 12
    assert skill.evaluations == -(-approach_steps // interval)
    assert [chosen for chosen, _ in shots] == [i % interval == 0 for i in range(approach_steps)]
    # between two choices the shot is the one chosen last
    for (chosen, shot), (_, previous) in zip(shots[1:], shots[:-1], strict=True):
        assert chosen or shot is previous
