"""The prepare skill: its push planner spread over control steps (bounded work per step, the same push as the
planner run at once, which is the one-shot planner it replaced), the success test of a path, and the skill in the
world (closes in while planning, then gets a puck off the rim)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from agent.hierarchical import ATACOM_OVERRIDES
from arena.kinematics import RobotModel
from arena.specs import BASE_X, CONTROL_DT
from arena.world import AirHockeyWorld
from control.atacom import AtacomController, load_atacom_config
from control.params import ParamError
from control.puck_filter import GOAL_HALF, X_CENTER, X_OWN_RIM, Y_RIM, PuckFilter, PuckRollout, rollout_many
from policies.geometry import R_CONTACT, REACH, in_reach
from policies.prepare import (
    ANGLES,
    CORNER_GAP,
    MAX_CANDIDATE_PATHS,
    PRESSED_GAP,
    SPEEDS,
    SQUEEZE_GAP_TOWARD_OUR_END,
    PathJudge,
    PrepareParams,
    PrepareSkill,
    PushCandidates,
    PushPlanner,
    in_own_corner,
    path_successes,
    pressed_velocities,
)
from policies.skill import SkillContext
from tests.policies.context import skill_context

#: the first step of a prepare episode may roll out at most this many puck-samples (candidate paths x samples):
#: 5 % of a whole plan with every direction reachable (2400 paths x 100 samples), about 0.25 ms
FIRST_STEP_WORK = 12_000

#: robot-frame puck positions at a side rim, in a corner, near the zone and in the open (every direction reachable)
PUCKS = [(BASE_X - 0.5, 0.45), (BASE_X - 0.3, -0.44), (BASE_X - 0.85, 0.3), (BASE_X - 0.9, -0.2),
         (BASE_X - 0.5, 0.30), (BASE_X - 0.25, 0.40)]


def one_shot_plan(p: PrepareParams, puck: np.ndarray) -> tuple[np.ndarray, float, np.ndarray]:
    """The planner as it was before it was spread over steps (one rollout of every candidate, then the success test
    on the whole paths): (direction, puck speed, nominal path of the chosen push)."""
    angles = np.linspace(-math.pi, math.pi, ANGLES, endpoint=False)
    dirs = np.stack([np.cos(angles), np.sin(angles)], axis=1)
    contacts = puck[None, :] - dirs * (R_CONTACT + 0.02)
    excess = np.linalg.norm(contacts - np.clip(contacts, [REACH[0], -REACH[2]], [REACH[1], REACH[2]]), axis=1)
    reachable = excess < 1e-6
    dirs, angles = dirs[reachable], angles[reachable]
    speeds = np.array(SPEEDS)
    offsets = np.array([-p.angle_spread, 0.0, p.angle_spread])
    factors = np.array([1.0 / p.speed_spread, 1.0, p.speed_spread, p.speed_spread**2])
    a, v = np.broadcast_arrays(angles[:, None, None, None] + offsets[None, None, :, None],
                               speeds[None, :, None, None] * factors[None, None, None, :])
    # the rims' squeeze (tested on its own below) as the planner models it
    vel = pressed_velocities(puck, np.stack([np.cos(a) * v, np.sin(a) * v], axis=-1).reshape(-1, 2))
    ps, vs = rollout_many(np.repeat(puck[None, :], len(vel), axis=0), vel, p.horizon)
    # the success test on whole paths
    m = p.zone_margin
    x, y = ps[..., 0], ps[..., 1]
    in_x = (x > X_CENTER - 0.8 + m) & (x < X_CENTER - 0.2 - m)
    lost = (x > X_CENTER - 0.05) | ((x < X_OWN_RIM + 0.12) & (np.abs(y) < GOAL_HALF + 0.06))
    crossed = np.signbit(y) != np.signbit(y[:1])
    T, cols = len(ps), np.arange(ps.shape[1])
    first_cross = np.where(crossed.any(axis=0), crossed.argmax(axis=0), T)
    first_lost = np.where(lost.any(axis=0), lost.argmax(axis=0), T)
    k = np.minimum(first_cross, T - 1)
    cross_ok = (first_cross < T) & in_x[k, cols] & (vs[k, cols, 0] < p.max_vx)
    end_ok = in_x[-1] & (np.abs(y[-1]) < 0.391 - m) & (np.linalg.norm(vs[-1], axis=1) < p.settle_speed)
    ok = np.where(first_cross < T, cross_ok & (first_lost > first_cross), end_ok & (first_lost == T))
    ok = ok.reshape(len(dirs), len(speeds), -1)
    end_x = ps[-1, :, 0].reshape(len(dirs), len(speeds), -1).mean(axis=2)
    score = ok.mean(axis=2) - 0.3 * np.abs(end_x - (X_CENTER - 0.5)) - 0.01 * np.arange(len(speeds))[None, :] / 5
    i, j = np.unravel_index(int(np.argmax(score)), score.shape)
    path = ps.reshape(T, len(dirs), len(speeds), 3, 4, 2)[:, i, j, 1, 1]
    return dirs[i], float(speeds[j]), path


@pytest.mark.parametrize("puck", PUCKS)
def test_the_spread_plan_is_the_one_shot_plan(puck: tuple[float, float]) -> None:
    p, position = PrepareParams(), np.array(puck)
    direction, speed, path = one_shot_plan(p, position)
    planner = PushPlanner(p, position)
    needed, calls = planner.calls_needed(p.plan_samples), 0
    while not planner.finished:
        planner.advance(p.plan_samples)
        calls += 1
    assert calls == needed and planner.calls_needed(p.plan_samples) == 0
    assert np.array_equal(planner.direction, direction) and planner.speed == speed
    assert np.array_equal(planner.path, path)
    # split differently (uneven shares): the same push
    uneven = PushPlanner(p, position)
    for samples in (1, 3, 7, 2) * 40:
        if not uneven.finished:
            uneven.advance(samples)
    assert np.array_equal(uneven.direction, direction) and uneven.speed == speed


def test_plans_into_one_buffer_keep_their_own_paths() -> None:
    skill = PrepareSkill()
    first = PushPlanner(skill.p, np.array(PUCKS[0]), skill.candidates, skill.buffer)
    first.run()
    kept = first.path.copy()
    second = PushPlanner(skill.p, np.array(PUCKS[4]), skill.candidates, skill.buffer)
    second.run()
    assert np.array_equal(first.path, kept) and not np.array_equal(second.path[:5], kept[:5])
    for planner, puck in ((first, PUCKS[0]), (second, PUCKS[4])):
        direction, speed, path = one_shot_plan(skill.p, np.array(puck))
        assert np.array_equal(planner.direction, direction) and planner.speed == speed
        assert np.array_equal(planner.path, path)


def test_every_planning_step_stays_within_its_work_share() -> None:
    p = PrepareParams()
    planner = PushPlanner(p, np.array(PUCKS[4]))
    assert planner.rollout is not None and planner.rollout.count == MAX_CANDIDATE_PATHS  # every direction reachable
    shares = []
    while not planner.finished:
        shares.append(planner.advance(p.plan_samples))
    assert max(shares) <= FIRST_STEP_WORK
    assert sum(shares) == MAX_CANDIDATE_PATHS * planner.rollout.steps
    assert len(shares) == math.ceil(planner.rollout.steps / p.plan_samples) == 20


def test_an_unreachable_puck_needs_no_rollout() -> None:
    # far beyond the reach box: every contact point is out of reach, the closest one is taken at once
    planner = PushPlanner(PrepareParams(), np.array([REACH[1] + 0.5, 0.0]))
    assert planner.finished and planner.rollout is None
    assert planner.speed == 0.5 and planner.direction is not None and planner.direction[0] > 0.99
    assert planner.advance(PrepareParams().plan_samples) == 0


@pytest.mark.parametrize("puck", [(1.0, 0.45), (1.1, -0.42), (0.62, 0.3), (0.6, -0.2), (1.2, 0.40)])
def test_the_plan_is_reachable_and_its_nominal_path_succeeds(puck: tuple[float, float]) -> None:
    p, position = PrepareParams(), np.array(puck)
    direction, speed = PushPlanner(p, position).run()
    assert abs(float(np.linalg.norm(direction)) - 1.0) < 1e-9 and speed in SPEEDS
    assert in_reach(position - direction * (R_CONTACT + 0.02))
    ps, vs = rollout_many(position[None], (direction * speed)[None], p.horizon)
    assert path_successes(p, ps, vs).tolist() == [True]


def test_the_success_test_rejects_fast_crossings_and_lost_pucks() -> None:
    starts = np.array([[1.0, 0.3], [1.0, 0.3], [1.0, 0.3], [1.0, 0.2], [BASE_X - 0.75, 0.3]])
    velocities = np.array([[0.0, -0.5], [0.4, -0.5], [0.0, -0.01], [1.5, 0.0], [-0.6, -0.4]])
    ps, vs = rollout_many(starts, velocities, 4.0)
    # straight across y = 0: success; crossing while moving to the centre line at 0.3 m/s: no; almost at rest
    # inside the zone: success; shot over the centre line: no; toward our goal mouth: no
    expected = [True, False, True, False, False]
    assert path_successes(PrepareParams(), ps, vs).tolist() == expected
    # fed in runs of samples: the same verdict
    judge = PathJudge(PrepareParams(), len(starts), len(ps))
    for lo, hi in ((0, 1), (1, 2), (2, 40), (40, 40), (40, 100)):
        judge.update(ps[lo:hi], vs[lo:hi])
    assert judge.successes(ps[-1], vs[-1]).tolist() == expected


def test_rollouts_in_shares_equal_the_rollout_at_once() -> None:
    rng = np.random.default_rng(11)
    starts = np.column_stack([rng.uniform(-0.1, 2.0, 200), rng.uniform(-0.45, 0.45, 200)])
    velocities = rng.uniform(-2.5, 2.5, (200, 2))
    ps, vs = rollout_many(starts, velocities, 3.0)
    rollout = PuckRollout(starts, velocities, 3.0)
    filled = []
    while not rollout.finished:
        filled.append(rollout.advance(int(rng.integers(1, 9))))
    assert [k for r in filled for k in r] == list(range(len(ps)))
    assert np.array_equal(rollout.positions, ps) and np.array_equal(rollout.velocities, vs)
    # the pucks bounced (the mirroring ran)
    assert (np.sign(vs[-1]) != np.sign(velocities)).any(axis=1).sum() > 50


def test_bad_input_is_refused() -> None:
    with pytest.raises(ValueError, match="as many pucks"):
        PuckRollout(np.zeros((3, 2)), np.zeros((2, 2)), 1.0)
    with pytest.raises(ValueError, match="positive and finite"):
        PuckRollout(np.zeros((1, 2)), np.zeros((1, 2)), 0.0)
    with pytest.raises(ValueError, match="at least 1"):
        PuckRollout(np.zeros((1, 2)), np.zeros((1, 2)), 1.0).advance(0)
    planner = PushPlanner(PrepareParams(), np.array(PUCKS[0]))
    with pytest.raises(ValueError, match="at least 1"):
        planner.advance(0)
    judge = PathJudge(PrepareParams(), 2, 10)
    with pytest.raises(ValueError, match="do not fit 2 paths"):
        judge.update(np.zeros((3, 4, 2)), np.zeros((3, 4, 2)))
    with pytest.raises(ValueError, match="11 samples given"):
        judge.update(np.zeros((11, 2, 2)), np.zeros((11, 2, 2)))
    with pytest.raises(ValueError, match="0 of 10 samples seen"):
        judge.successes(np.zeros((2, 2)), np.zeros((2, 2)))
    with pytest.raises(ParamError, match="plan_samples"):
        PrepareParams(plan_samples=0)
    with pytest.raises(ValueError, match="other parameters"):
        PushPlanner(PrepareParams(), np.array(PUCKS[0]), PushCandidates(PrepareParams(angle_spread=0.1)))
    with pytest.raises(ValueError, match="finite"):
        PushPlanner(PrepareParams(), np.array([np.nan, 0.3]))
    with pytest.raises(ValueError, match="at least 9600 elements"):
        PuckRollout(np.zeros((24, 2)), np.zeros((24, 2)), 4.0, buffer=np.zeros(9599))


def start_prepare(ctrl: AtacomController, puck_world: tuple[float, float]
                  ) -> tuple[AirHockeyWorld, PuckFilter, RobotModel, PrepareSkill, SkillContext]:
    """A world with the puck at rest at ``puck_world``, the arm at home, and a default prepare started on it."""
    world = AirHockeyWorld("iiwa14", 1, seed=0)
    world.reset(puck_position=puck_world, puck_velocity=(0.0, 0.0, 0.0))
    obs = world.observe(1)
    ctrl.reset(obs[6:13], obs[13:20])
    puck, kin = PuckFilter(), RobotModel("iiwa14", gravity=False)
    skill = PrepareSkill()
    ctx = skill_context(world, ctrl, puck, kin)
    skill.start(ctx)
    return world, puck, kin, skill, ctx


def test_the_skill_closes_in_while_planning_then_gets_the_puck_off_the_rim(ctrl: AtacomController) -> None:
    world, puck, kin, skill, ctx = start_prepare(ctrl, (-0.45, 0.45))
    assert skill.planner is not None and skill.planner.rollout is not None
    plan_steps = skill.planner.calls_needed(skill.p.plan_samples)
    expected = one_shot_plan(skill.p, ctx.puck.state()[0])
    puck_at = ctx.puck.state()[0].copy()
    phases, work, gap = [], [], [float(np.linalg.norm(ctx.ee[:2] - puck_at))]
    for _ in range(400):
        filled = skill.planner.rollout.filled
        action = skill.act(ctx)
        work.append((skill.planner.rollout.filled - filled) * skill.planner.rollout.count)
        phases.append(skill.phase)
        world.step([ctrl.step(action, ctx.obs[6:13], ctx.obs[13:20])])
        ctx = skill_context(world, ctrl, puck, kin)
        gap.append(float(np.linalg.norm(ctx.ee[:2] - puck_at)))
        if skill.done:
            break
    # the first step, and every other, rolls out at most its share; the plan is done after plan_steps steps
    assert 0 < work[0] <= FIRST_STEP_WORK and max(work) <= FIRST_STEP_WORK
    assert phases[:plan_steps - 1] == ["plan"] * (plan_steps - 1) and phases[plan_steps - 1] != "plan"
    # meanwhile the mallet closed in on the puck, and kept its distance; the push is the one-shot plan for the
    # puck at rest
    standoff = R_CONTACT + skill.p.backoff + skill.p.plan_standoff
    assert gap[plan_steps - 1] < gap[0] - 0.05 and min(gap[:plan_steps]) > standoff - 0.005
    assert np.array_equal(skill.direction, expected[0])
    assert skill.push_speed == float(np.clip(expected[1] / skill.p.push_ratio, 0.12, 0.8))
    pos, _ = world.puck_state()
    assert abs(pos[1]) < 0.391  # inside the hit zone's |y| bound


def test_the_retreat_hands_over_once_the_puck_is_over_the_centre_line(ctrl: AtacomController) -> None:
    world, puck, kin, skill, ctx = start_prepare(ctrl, (-0.45, 0.45))
    for _ in range(400):
        world.step([ctrl.step(skill.act(ctx), ctx.obs[6:13], ctx.obs[13:20])])
        ctx = skill_context(world, ctrl, puck, kin)
        if skill.phase == "retreat":
            break
    assert skill.phase == "retreat" and skill.stroke_active
    # the pushed puck runs on over the centre line, slowly (the retreat used to wait up to 3 s for it to rest)
    world.set_puck((0.2, 0.3), (0.2, 0.0, 0.0))
    for _ in range(5):  # the puck filter follows the jump
        world.step([ctrl.step(skill.act(ctx), ctx.obs[6:13], ctx.obs[13:20])])
        ctx = skill_context(world, ctrl, puck, kin)
    skill.act(ctx)
    assert skill.done and not skill.stroke_active


def test_a_rolling_puck_is_planned_where_it_will_be(ctrl: AtacomController) -> None:
    puck = PuckFilter()
    for k in range(30):  # a puck rolling along the rim at 0.1 m/s
        puck.update(np.array([BASE_X - 0.6 + 0.1 * k * CONTROL_DT, 0.45]))
    q = ctrl.spec.q0.copy()
    ctx = SkillContext(obs=np.zeros(23), puck=puck, ctrl=ctrl, q=q, dq=np.zeros(7),
                       ee=np.array([REACH[0] + 0.05, 0.0, 0.0]), ee_velocity=np.zeros(2))
    skill = PrepareSkill()
    with pytest.raises(RuntimeError, match="before start"):
        skill.act(ctx)
    skill.start(ctx)
    assert skill.planner is not None
    calls = skill.planner.calls_needed(skill.p.plan_samples)
    assert calls > 1
    ahead = puck.predict((calls - 1) * CONTROL_DT).position
    assert np.array_equal(skill.planner.puck, ahead)
    assert ahead[0] - puck.position[0] > 0.5 * 0.1 * (calls - 1) * CONTROL_DT


def test_a_clearance_succeeds_over_the_centre_line_and_fails_toward_our_goal() -> None:
    starts = np.array([[1.2, 0.3], [1.2, 0.3], [1.2, 0.3], [0.8, 0.3]])
    velocities = np.array([[1.0, 0.0], [0.05, 0.0], [-0.3, 0.0], [-0.5, -0.55]])
    ps, vs = rollout_many(starts, velocities, 4.0)
    # over the centre line: yes; still on our side at the end: no; back toward our end: no; into our goal area: no
    assert path_successes(PrepareParams(), ps, vs, clear=True).tolist() == [True, False, False, False]
    # the ordinary judge refuses the first (it left our half)
    assert path_successes(PrepareParams(), ps, vs)[0] == np.False_


def test_a_clearance_reaches_a_rim_puck_beyond_the_planning_box_and_pushes_it_toward_the_centre_line() -> None:
    # pressed against the side rim, 0.12 m from the centre line: beyond REACH's x bound for every contact point
    puck = np.array([X_CENTER - 0.12, 0.486])
    p = PrepareParams()
    assert PushPlanner(p, puck).rollout is None  # the ordinary plan has nothing reachable
    direction, speed = PushPlanner(p, puck, clear=True).run()
    contact = puck - direction * (R_CONTACT + 0.02)
    assert contact[0] > REACH[1] and in_reach(contact, x_max=p.clear_x_max)
    assert direction[0] > 0.5  # along the rim toward the centre line, not pinned into it


def test_the_skill_clears_a_rim_puck_once_the_side_timer_runs_long() -> None:
    # the agent's controller: its EE x bound (1.45) lets the clearance run on toward the centre line
    ctrl = AtacomController("iiwa14", load_atacom_config(None, **ATACOM_OVERRIDES))
    world = AirHockeyWorld("iiwa14", 1, seed=0)
    world.reset(puck_position=(-0.2, -0.485), puck_velocity=(0.0, 0.0, 0.0))
    obs = world.observe(1)
    ctrl.reset(obs[6:13], obs[13:20])
    puck, kin = PuckFilter(), RobotModel("iiwa14", gravity=False)
    skill = PrepareSkill()
    ctx = skill_context(world, ctrl, puck, kin)
    ctx.side_timer = skill.p.clear_time
    skill.start(ctx)
    assert skill.clearing and skill.x_max == skill.p.clear_x_max
    for _ in range(300):
        world.step([ctrl.step(skill.act(ctx), ctx.obs[6:13], ctx.obs[13:20])])
        ctx = skill_context(world, ctrl, puck, kin)
        if skill.done:
            break
    # over the centre line within 6 s (the referee faults at 15 s on our side); the skill is done once it is
    assert world.puck_state()[0][0] > 0.0 and skill.done
    # a start before clear_time prepares as before
    ctx.side_timer = skill.p.clear_time - 0.1
    skill.start(ctx)
    assert not skill.clearing and skill.x_max == REACH[1]


def test_pressed_velocities_drop_the_push_into_a_rim_the_puck_touches():
    pushes = np.array([[0.3, 0.4], [0.3, -0.4], [-0.3, 0.4]])
    # pressed against the +y rim: no bounce off it, the push only slides the puck along it
    pressed = pressed_velocities(np.array([1.0, Y_RIM - PRESSED_GAP / 2]), pushes)
    assert np.array_equal(pressed, [[0.3, 0.0], [0.3, -0.4], [-0.3, 0.0]])
    assert np.array_equal(pressed_velocities(np.array([1.0, -Y_RIM + 0.001]), pushes), [[0.3, 0.4], [0.3, 0.0],
                                                                                       [-0.3, 0.4]])
    # against our end rim: nothing goes into it
    assert np.array_equal(pressed_velocities(np.array([X_OWN_RIM + 0.001, 0.3]), pushes)[:, 0], [0.3, 0.3, 0.0])
    # a few cm off a side rim: a push toward our end and into the rim squeezes the puck along it too (a game's fault
    # began with that push planned as a bounce), the others bounce off as planned
    near = pressed_velocities(np.array([1.0, Y_RIM - 2 * PRESSED_GAP]), pushes)
    assert np.array_equal(near, [[0.3, 0.4], [0.3, -0.4], [-0.3, 0.0]])
    assert np.array_equal(pressed_velocities(np.array([1.0, -Y_RIM + 2 * PRESSED_GAP]), -pushes),
                          [[-0.3, 0.0], [-0.3, 0.4], [0.3, -0.4]])
    # clear of the rims: unchanged
    assert np.array_equal(pressed_velocities(np.array([1.0, Y_RIM - SQUEEZE_GAP_TOWARD_OUR_END - 0.001]), pushes),
                          pushes)


def test_planner_finds_no_push_off_a_rim_the_puck_is_pressed_against():
    """A pressed puck's reachable pushes all go into the rim (the mallet cannot get between puck and rim), which
    only slides it along: no push succeeds. Beyond SQUEEZE_GAP_TOWARD_OUR_END, a push into it toward our end bounces
    it back into the zone; nearer, such a push is a squeeze too, and the plan takes none toward our end."""
    params = PrepareParams()
    pressed = PushPlanner(params, np.array([1.217, Y_RIM - 0.004]))
    pressed.run()
    assert pressed.success_share == 0.0
    free = PushPlanner(params, np.array([1.217, Y_RIM - SQUEEZE_GAP_TOWARD_OUR_END - 0.01]))
    free.run()
    assert free.success_share > 0.9 and free.direction[0] < 0.0 < free.direction[1]
    near = PushPlanner(params, np.array([1.217, Y_RIM - 0.04]))
    near.run()
    assert near.success_share > 0.5 and near.direction[0] > -1e-9


def test_prepare_clears_a_pressed_puck_at_once_rather_than_slide_it_toward_our_corner():
    """benchmarks/rim_pucks.py: pushing a pressed puck toward our end slid it into our corner, where no clearance
    reached it before the referee's 15 s fault. With no successful push that way, the skill clears at once."""
    ctrl = AtacomController("iiwa14", load_atacom_config(None, **ATACOM_OVERRIDES))
    world, puck, kin, skill, ctx = start_prepare(ctrl, (-0.293, 0.483))
    assert not skill.clearing  # side_timer 0: a prepare at the start
    for _ in range(400):
        world.step([ctrl.step(skill.act(ctx), ctx.obs[6:13], ctx.obs[13:20])])
        ctx = skill_context(world, ctrl, puck, kin)
        if skill.done:
            break
    assert skill.clearing and skill.done
    assert world.puck_state()[0][0] > 0.0  # over the centre line within 8 s


def test_a_path_into_our_corner_is_lost_unless_the_puck_starts_pressed_against_a_side_rim():
    """The rim model bounces a puck out of our corner; the arena's corner keeps it (the two rims take its speed and
    no push from the field side gets it out): a clearance through there fails. The judge of a puck pressed against a
    side rim keeps the path: its slide along the rim into the end rim comes back off it."""
    start = np.array([[X_OWN_RIM + 0.1, Y_RIM - 0.1]])
    ps, vs = rollout_many(start, np.array([[-1.3, 1.3]]), 4.0)
    assert (ps[:, 0, 0] < X_OWN_RIM + CORNER_GAP).any() and (ps[:, 0, 0] > X_CENTER + 0.05).any()
    assert path_successes(PrepareParams(), ps, vs, clear=True).tolist() == [False]
    judge = PathJudge(PrepareParams(), 1, len(ps), clear=True, corner=False)
    judge.update(ps, vs)
    assert judge.successes(ps[-1], vs[-1]).tolist() == [True]
    # in_own_corner marks both corners of our end, nothing beside them
    x, y = np.array([X_OWN_RIM + 0.01, X_OWN_RIM + 0.01, X_OWN_RIM + 0.01, X_OWN_RIM + 0.05]), \
        np.array([Y_RIM - 0.01, -Y_RIM + 0.01, 0.0, Y_RIM - 0.01])
    assert in_own_corner(x, y).tolist() == [True, True, False, False]


def test_a_clearance_of_a_pressed_puck_near_our_end_slides_it_into_the_end_rim_and_back():
    """benchmarks/rim_pucks.py (300 side pucks of seed 1): with the corner rule for every puck, two pucks pressed
    against a side rim 11 cm from our end rim found no clearance the mallet could make, and faulted."""
    plan = PushPlanner(PrepareParams(), np.array([X_OWN_RIM + 0.109, -(Y_RIM - 0.004)]), clear=True)
    direction, _ = plan.run()
    assert plan.success_share > 0.5 and direction[0] < 0.0


def test_the_retreat_backs_away_from_a_puck_it_still_touches_rather_than_drag_it_along_our_end_rim(
        ctrl: AtacomController) -> None:
    """benchmarks/rim_pucks.py --start end (seed 1, episode 2): a push straight into our end rim from 1.7 cm off it
    left the puck against the rim and the mallet touching it; the retreat went sideways, dragged it along the rim
    into our goal mouth, and the next push scored an own goal. The retreat now backs away from a puck it touches."""
    world, puck, kin, skill, ctx = start_prepare(ctrl, (-0.9254, -0.2821))
    gaps, puck_abs_y = [], []
    for _ in range(250):
        world.step([ctrl.step(skill.act(ctx), ctx.obs[6:13], ctx.obs[13:20])])
        ctx = skill_context(world, ctrl, puck, kin)
        if skill.phase == "retreat":
            pos = world.puck_state()[0][:2]
            gaps.append(float(np.linalg.norm(world.mallet_position(1)[:2] - pos)))
            puck_abs_y.append(abs(float(pos[1])))
        if skill.done:
            break
    assert skill.done and len(gaps) > 10
    assert gaps[0] < R_CONTACT + 0.005  # the retreat starts in contact (the case of the fix)
    assert gaps[10] > gaps[0] + 0.015  # and opens the gap at once (the sideways retreat kept it shut)
    assert min(puck_abs_y) > 0.25  # the puck stays beside the rim's end (it was dragged across the mouth)
