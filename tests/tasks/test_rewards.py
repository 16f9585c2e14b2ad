"""Reward features on crafted events and the importance-coefficient weighting (Eq. 5.1-5.8)."""

from __future__ import annotations

import numpy as np
import pytest

from arena.penalties import KIND_POINTS
from arena.tasks import rewards
from arena.tasks.rewards import EE_SPEED_MAX, StepContext, normalise_weights

from .helpers import make, run_from


def ctx(**kw) -> StepContext:
    base = dict(ee=np.zeros(2), ee_prev=np.zeros(2), ee_start=np.zeros(2), ee_velocity=np.zeros(3),
                puck=np.array([1.0, 0.0]), puck_prev=np.array([1.0, 0.0]), puck_velocity=np.zeros(2))
    base.update(kw)
    return StepContext(**base)


def test_hit_features():
    dt = 0.02
    c = ctx(ee_prev=np.array([0.1, 0.0]), ee=np.array([0.15, 0.0]), ee_velocity=np.array([2.5, 0.0, 0.0]))
    assert rewards.ee_progress(c) == pytest.approx(0.05 / (EE_SPEED_MAX * dt))  # = 1.0
    assert rewards.ee_speed(c) == pytest.approx(1.0)
    assert rewards.ee_progress(ctx(ee_prev=np.array([0.1, 0.0]), ee=np.array([0.05, 0.0]))) == pytest.approx(-1.0)
    assert rewards.ee_progress(ctx(ee=np.array([0.0, 0.05]))) == pytest.approx(0.0)  # sideways: no progress
    assert rewards.ee_progress(ctx(ee=np.array([0.05, 0.0]), hit_before=True)) == 0.0
    c = ctx(hit_before=True, puck_at_hit=np.array([0.0, 0.0]), puck_prev=np.array([0.1, 0.0]),
            puck=np.array([0.125, 0.0]))
    assert rewards.puck_progress(c) == pytest.approx(0.025 / (EE_SPEED_MAX * dt))
    assert rewards.puck_progress(ctx(puck_prev=np.array([0.1, 0.0]), puck=np.array([0.125, 0.0]))) == 0.0
    assert rewards.goal(ctx(scored=True)) == 2000.0 and rewards.goal(ctx()) == 0.0


def test_strike_point_distance_measures_to_the_point_behind_the_puck_on_the_goal_line():
    # the puck 0.6 m straight in front of the goal centre (0.974, 0): the strike point is 0.08 m behind it in x
    reach = 0.04815 + 0.03165
    puck = np.array([0.374, 0.0])
    assert rewards.strike_point_distance(ctx(puck=puck, ee=np.array([0.374 - reach, 0.0]))) == pytest.approx(0.0)
    assert rewards.strike_point_distance(ctx(puck=puck, ee=np.array([0.374 - reach, 0.3]))) == pytest.approx(-0.3)
    # off-centre: the point lies on the line from the goal centre through the puck (a 3-4-5 triangle)
    puck = np.array([0.974 - 0.4, 0.3])
    strike = puck - reach * np.array([0.8, -0.6])
    assert rewards.strike_point_distance(ctx(puck=puck, ee=strike + np.array([0.0, 0.1]))) == pytest.approx(-0.1)
    assert rewards.strike_point_distance(ctx(puck=puck, ee=strike, hit_before=True)) == 0.0
    assert rewards.strike_point_distance(ctx(puck=puck, ee=strike + 1.0, first_hit=True)) == 0.0


def test_shot_aim_pays_a_shot_on_the_goal_mouth_and_falls_with_the_aim_error():
    puck = np.array([0.974 - 1.0, 0.0])  # 1 m straight in front of the goal centre
    alpha = np.arctan2(0.125 - 0.03165, 1.0)
    assert rewards.shot_aim(ctx(shot=True, puck=puck, puck_velocity=np.array([1.0, 0.0]))) == 100.0
    inside = np.array([np.cos(0.9 * alpha), np.sin(0.9 * alpha)])
    assert rewards.shot_aim(ctx(shot=True, puck=puck, puck_velocity=2.0 * inside)) == 100.0
    wide = np.array([np.cos(4 * alpha), -np.sin(4 * alpha)])
    assert rewards.shot_aim(ctx(shot=True, puck=puck, puck_velocity=wide)) == pytest.approx(25.0)
    assert rewards.shot_aim(ctx(shot=True, puck=puck, puck_velocity=np.array([-1.0, 0.0]))) == pytest.approx(
        100.0 * alpha / np.pi)
    assert rewards.shot_aim(ctx(shot=True, puck=puck, puck_velocity=np.array([0.05, 0.0]))) == 0.0  # a touch
    assert rewards.shot_aim(ctx(puck=puck, puck_velocity=np.array([1.0, 0.0]))) == 0.0  # not the shot's step


def test_shot_aim_is_paid_once_on_the_step_after_the_hit():
    env = make("AirHockey/CounterAttack-v0", reward_weights={"shot_aim": 1.0})
    rec = run_from(env, (-0.6, 0.0), (-2.0, 0.0, 0.0), steps=60)
    hit_steps = [k for k, r in enumerate(rec) if r[4]["hit"]]
    paid = [k for k, r in enumerate(rec) if r[4]["reward_features"]["shot_aim"] != 0.0]
    assert len(hit_steps) == 1 and paid == [hit_steps[0] + 1]
    # the held mallet sends the puck straight back along x, at the goal from the middle of the table
    assert rec[paid[0]][1] == pytest.approx(100.0)


def test_the_hit_task_offers_the_speed_reward_at_weight_zero_and_pays_it_once_at_the_hit():
    assert make("AirHockey/Hit-v0").coefficients["counter_hit"] == 0.0
    env = make("AirHockey/Hit-v0", reward_weights={"counter_hit": 1.0})
    rec = run_from(env, (-0.6, 0.0), (-2.0, 0.0, 0.0), steps=60)
    hit_steps = [k for k, r in enumerate(rec) if r[4]["hit"]]
    paid = [k for k, r in enumerate(rec) if r[4]["reward_features"]["counter_hit"] != 0.0]
    assert len(hit_steps) == 1 and paid == hit_steps
    # 100 + 50 |v|^3 with the puck's speed on that step: more than the constant part for a puck that moves
    assert rec[paid[0]][4]["reward_features"]["counter_hit"] > 100.0


def test_defend_and_counter_features():
    v = np.array([0.6, 0.8])  # |v| = 1
    assert rewards.defend_hit(ctx(first_hit=True, puck_velocity=v)) == pytest.approx(700.0)
    assert rewards.defend_hit(ctx(puck_velocity=v)) == 0.0
    assert rewards.counter_hit(ctx(first_hit=True, puck_velocity=2 * v)) == pytest.approx(100.0 + 50.0 * 8.0)
    assert rewards.defend_stop(ctx(last_step=True, success=True)) == 2000.0
    assert rewards.defend_stop(ctx(success=True)) == 0.0
    assert rewards.defend_stop(ctx(conceded=True, last_step=True)) == 0.0
    assert rewards.defend_conceded(ctx(conceded=True, last_step=True)) == -2000.0
    assert rewards.defend_conceded(ctx(last_step=True, success=True)) == 0.0
    assert rewards.ee_puck_distance(ctx(ee=np.array([0.0, 0.0]), puck=np.array([0.3, 0.4]))) == pytest.approx(-0.5)
    assert rewards.ee_puck_distance(ctx(first_hit=True)) == 0.0
    assert rewards.counter_goal(ctx(scored=True)) == 0.0  # no hit of ours: no reward
    assert rewards.counter_goal(ctx(scored=True, hit_before=True)) == 2000.0
    assert rewards.counter_miss(ctx(far_end_miss=np.array([0.974, 0.3]))) == pytest.approx(-30.0)
    assert rewards.counter_conceded(ctx(conceded=True)) == -100.0
    assert rewards.constraint(ctx(violated=["ee", "joint_vel"])) == -4.0


def test_weights_normalised():
    c = normalise_weights({"goal": 3.0, "ee_speed": 4.0}, ("ee_progress", "puck_progress", "ee_speed", "goal"))
    assert c == pytest.approx({"ee_progress": 0.0, "puck_progress": 0.0, "ee_speed": 0.8, "goal": 0.6})
    assert sum(v * v for v in c.values()) == pytest.approx(1.0)
    for bad, match in [({"nope": 1.0}, "unknown"), ({"goal": -1.0}, ">= 0"), ({"goal": float("inf")}, "finite"),
                       ({"goal": 0.0}, "positive"), ({"goal": "x"}, "number")]:
        with pytest.raises(ValueError, match=match):
            normalise_weights(bad, ("goal", "ee_speed"))


def test_env_reward_is_weighted_sum_and_hit_values():
    env = make("AirHockey/Defend-v0")
    coefficients = env.set_reward_weights({"defend_hit": 1.0, "ee_puck_distance": 1.0})
    assert coefficients["defend_hit"] == pytest.approx(2**-0.5) and coefficients["defend_stop"] == 0.0
    rec = run_from(env, (-0.6, 0.0), (-2.0, 0.0, 0.0), steps=30)
    hits = [r for r in rec if r[4]["hit"]]
    assert len(hits) == 1  # the puck shot into the held mallet is hit exactly once
    for _, r, _, _, info in rec:
        f = info["reward_features"]
        assert set(f) == set(env.features)
        assert r == pytest.approx(sum(coefficients[k] * f[k] for k in f))
    # before the hit the distance feature is -||ee - puck||, at the hit Eq. 5.2 with the puck speed after it
    assert rec[0][4]["reward_features"]["ee_puck_distance"] < -0.1
    hit_info = hits[0][4]["reward_features"]
    assert hit_info["ee_puck_distance"] == 0.0
    assert 1000.0 - 300.0 * 2.0 < hit_info["defend_hit"] < 1000.0


def test_env_reward_weights_kwarg_and_observed_weights():
    env = make("AirHockey/Hit-v0", robot="planar3", reward_weights={"goal": 1.0}, observe_weights=True)
    assert env.coefficients["goal"] == 1.0 and env.coefficients["ee_speed"] == 0.0
    obs, _ = env.reset(seed=0)
    k = env.features.index("goal")
    assert obs[-1 - len(env.features) + k] == 1.0
    with pytest.raises(ValueError, match="unknown"):
        env.set_reward_weights({"defend_hit": 1.0})


def test_penalty_info_reports_violations():
    env = make("AirHockey/Prepare-v0", robot="planar3")
    env.reset(seed=0)
    q = env.robot_spec.q0.copy()
    seen: set[str] = set()
    for _ in range(60):  # swing joint 1 fast: the velocity and EE constraints break
        q[0] = min(q[0] + 0.05, 2.9)
        _, _, term, trunc, info = env.step(np.concatenate([q, np.zeros(3)]).astype(np.float32))
        kinds = info["penalty"]["kinds"]
        seen.update(kinds)
        assert info["penalty"]["points"] == sum(KIND_POINTS[k] for k in kinds)
        assert info["penalty"]["episode_points"] == sum(KIND_POINTS[k] for k in seen)  # each kind once
        assert set(kinds) == {k for k, v in info["constraint_worst"].items() if v > 0}
        if term or trunc:
            break
    assert {"joint_vel", "ee"} <= seen
