"""Kalman filter and bounce prediction: closed-form motion, rim bounces, line crossings, and 0.5 s-ahead
prediction on simulated puck trajectories (ideal: within 3 cm; noisy: looser)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from arena.world import AirHockeyWorld
from control.puck_filter import (
    Y_RIM,
    DampingEstimator,
    PuckFilter,
    PuckFilterParams,
    PuckModel,
    predict_state,
    rollout_many,
    time_to_line,
)


def test_free_flight_matches_exponential_decay():
    p = predict_state(np.array([1.0, 0.0]), np.array([1.0, 0.1]), 0.5)
    c = PuckModel().damping
    assert p.position[0] == pytest.approx(1.0 + (1 - math.exp(-c * 0.5)) / c)
    assert p.velocity[0] == pytest.approx(math.exp(-c * 0.5))
    assert p.bounces == 0


def test_side_rim_bounce_reflects_and_damps():
    m = PuckModel()
    p = predict_state(np.array([1.5, Y_RIM - 0.05]), np.array([0.5, 1.0]), 0.3, m)
    assert p.bounces == 1
    assert p.velocity[1] < 0 and abs(p.position[1]) < Y_RIM
    # normal speed after the bounce is e_n times the one just before it
    assert abs(p.velocity[1]) < m.restitution_normal * 1.0


def test_puck_into_goal_stops_the_prediction():
    p = predict_state(np.array([1.0, 0.0]), np.array([-2.0, 0.0]), 2.0)
    assert p.in_goal


def test_time_to_line_with_bounce_and_unreachable_line():
    pred = time_to_line(np.array([2.0, 0.3]), np.array([-2.0, 1.0]), 0.8)
    assert pred is not None and pred.bounces == 1 and pred.position[0] == pytest.approx(0.8)
    assert abs(pred.position[1]) <= Y_RIM
    # 0.3 m/s cannot cover 1.2 m with 0.5 1/s decay (max travel v / c = 0.6 m)
    assert time_to_line(np.array([2.0, 0.0]), np.array([-0.3, 0.0]), 0.8) is None
    assert time_to_line(np.array([1.0, 0.0]), np.array([1.0, 0.0]), 0.8) is None


def _world_prediction_errors(realism: str, latency: int, seeds: range) -> list[float]:
    """Run the simulator with a sliding puck, filter 15 steps, predict 0.5 s ahead, compare with the truth."""
    errors = []
    bounced = 0
    for seed in seeds:
        rng = np.random.default_rng(seed)
        world = AirHockeyWorld("iiwa14", 1, realism=realism, seed=seed)
        speed, angle = rng.uniform(1.0, 2.5), rng.uniform(-1.2, 1.2)
        y0 = rng.uniform(-0.3, 0.3)
        vy = speed * math.sin(angle)
        # the filter gets 0.3 s of free flight to converge; the bounces fall inside the predicted 0.5 s
        if abs(y0 + vy * 0.3) > Y_RIM - 0.02:
            continue
        # world frame, moving away from the robot (its mallet would be an obstacle the model does not know) and
        # diagonally so that side rims (and the far end rim) are hit
        v = (speed * math.cos(angle), speed * math.sin(angle), 0.0)
        world.reset(puck_position=(rng.uniform(-0.4, 0.0), y0), puck_velocity=v)
        f = PuckFilter(PuckFilterParams(latency_steps=latency))
        for _ in range(15):
            world.step([world.hold_command(1)])
            f.update(world.observe(1)[0:2])
        pred = f.predict(0.5)
        for _ in range(25):
            world.step([world.hold_command(1)])
        truth = world.true_observation(1)[0:2]
        if pred.in_goal or truth[0] > 2.48:  # into the far goal: nothing to compare
            continue
        errors.append(float(np.linalg.norm(pred.position - truth)))
        bounced += pred.bounces > 0
    assert bounced >= 3, "the trajectories must include rim bounces"
    return errors


def test_predicts_half_a_second_ahead_within_3_cm_ideal():
    errors = _world_prediction_errors("ideal", 0, range(24))
    assert len(errors) >= 6
    assert max(errors) < 0.03, errors


def test_robust_to_the_noisy_profile():
    errors = _world_prediction_errors("noisy", 1, range(24))
    assert len(errors) >= 6
    # noise, the one-step delay and the per-episode model gap (damping, rim restitution x U[0.6, 1.4])
    assert float(np.median(errors)) < 0.06, errors


def test_velocity_jump_is_followed_quickly():
    f = PuckFilter()
    pos = np.array([1.0, 0.0])
    for _ in range(10):
        f.update(pos)
    # a hit: the puck suddenly moves at 2 m/s
    v = np.array([2.0, 0.5])
    for _ in range(4):
        pos = pos + v * 0.02
        f.update(pos)
    assert np.linalg.norm(f.velocity - v) < 0.2


def test_non_finite_measurement_is_skipped():
    f = PuckFilter()
    f.update(np.array([1.0, 0.0]))
    f.update(np.array([np.nan, 0.0]))
    assert np.isfinite(f.position).all()


def test_rollout_many_agrees_with_the_closed_form_prediction():
    rng = np.random.default_rng(5)
    starts = np.column_stack([rng.uniform(0.7, 1.3, 30), rng.uniform(-0.4, 0.4, 30)])
    velocities = rng.uniform(-1.2, 1.2, (30, 2))
    ps, vs = rollout_many(starts, velocities, horizon=2.0, dt=0.04)
    assert ps.shape == (50, 30, 2) and vs.shape == (50, 30, 2)
    for i in range(30):
        exact = predict_state(starts[i], velocities[i], 2.0)
        if exact.in_goal:
            continue
        # a bounce inside a sample is mirrored: a few millimetres at most
        assert np.linalg.norm(ps[-1, i] - exact.position) < 0.01, i
        assert np.linalg.norm(vs[-1, i] - exact.velocity) < 0.01, i


def test_predict_positions_equals_predict_state_at_every_time():
    from control.puck_filter import predict_positions

    rng = np.random.default_rng(7)
    for _ in range(300):
        p = rng.uniform([0.6, -0.45], [2.3, 0.45])
        v = rng.normal(0.0, 1.5, 2)
        ts = np.sort(rng.uniform(0.0, 4.0, rng.integers(1, 9)))
        expected = np.array([predict_state(p, v, t).position for t in ts])
        assert np.abs(predict_positions(p, v, ts) - expected).max() < 1e-12


def _true_damping(world: AirHockeyWorld) -> float:
    m = world.model
    dof = world.puck_dof[0]
    return float(m.dof_damping[dof] / m.body_mass[m.dof_bodyid[dof]])


@pytest.mark.parametrize("realism", ["ideal", "noisy"])
def test_damping_estimator_recovers_the_puck_decay_rate(realism: str) -> None:
    # a puck sliding freely for 2 s, bouncing off the side rims: the estimate lands near the simulator's rate
    # (the noisy profile scales it by U[0.6, 1.4] per episode)
    errors, gaps = [], []
    for seed in range(6):
        world = AirHockeyWorld("iiwa14", 1, realism=realism, seed=seed)
        rng = np.random.default_rng(seed)
        world.reset(puck_position=(-0.5, rng.uniform(-0.2, 0.2)), puck_velocity=(0.3, rng.uniform(-0.4, 0.4), 0.0))
        est = DampingEstimator(position_std=0.002)
        for _ in range(100):
            world.step([world.hold_command(1)])
            est.update(world.observe(1)[0:2])
        est.update(None)
        truth = _true_damping(world)
        errors.append(abs(est.estimate - truth))
        gaps.append(abs(0.5 - truth))
        assert est.blocks >= 2, (seed, est.blocks)
    if realism == "ideal":
        assert max(errors) < 0.01, errors
    else:
        assert float(np.mean(errors)) < 0.5 * float(np.mean(gaps)), (errors, gaps)


def test_damping_estimator_keeps_the_nominal_rate_without_motion_and_splits_at_contacts() -> None:
    est = DampingEstimator(nominal=0.5)
    for _ in range(120):
        est.update(np.array([1.0, 0.1]))  # at rest: every rate fits alike
    assert est.estimate == pytest.approx(0.5, abs=1e-9) and est.blocks >= 2
    # exact decaying motion at c = 0.8, with a flagged contact and a mallet in the middle of the path
    est = DampingEstimator(nominal=0.5)
    p0, v0, c = np.array([0.8, 0.0]), np.array([0.6, 0.1]), 0.8
    for k in range(90):
        t = k * 0.02
        z = p0 + v0 * (1.0 - math.exp(-c * t)) / c
        est.update(z, mallets=(np.array([10.0, 0.0]),), contact_distance=0.08, contact=k == 40)
    est.update(None)  # a lost measurement ends the block too
    assert est.blocks == 2
    assert est.estimate == pytest.approx(0.8, abs=0.01)
    # samples next to a mallet are left out (the block closes): no evidence from a single short block
    near = DampingEstimator(nominal=0.5)
    for k in range(30):
        near.update(np.array([1.0 + 0.01 * k, 0.0]), mallets=(np.array([1.0 + 0.01 * k + 0.09, 0.0]),),
                    contact_distance=0.08)
    assert near.blocks == 0 and near.estimate == 0.5
    est.reset()
    assert est.estimate == 0.5 and est.blocks == 0


def test_filter_set_damping_changes_its_motion_model() -> None:
    f = PuckFilter()
    f.set_damping(0.3)
    assert f.model.damping == 0.3
    for k in range(30):
        f.update(np.array([1.0 + 0.01 * k, 0.0]))
    pos, vel = f.state()
    pred = f.predict(1.0)
    assert pred.position[0] == pytest.approx(pos[0] + vel[0] * (1.0 - math.exp(-0.3)) / 0.3, rel=1e-9)
