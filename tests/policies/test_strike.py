"""policies.strike and the hit skill's planned strike: the stroke's cubic meets its ends, the table loads (and a foreign
file is refused), a planned contact posture puts the mallet on the point and moves faster along the shot than the
posture the controller settles in, and the striker version's first shots leave faster than the baseline's."""

from __future__ import annotations

import json

import numpy as np
import pytest

from arena.kinematics import inverse_kinematics
from benchmarks.hit_outcomes import classify, penalty_points
from control.atacom.config import load_atacom_config
from control.params import ParamError, from_mapping
from policies.geometry import GOAL, R_CONTACT
from policies.hit import HitParams
from policies.strike import (
    ArmKinematics,
    JointStroke,
    StrikePlanner,
    StrikeTable,
    max_ee_speed,
    prioritised_acceleration,
    reach_bounds,
)


def test_the_stroke_meets_its_ends_and_its_peak_acceleration_is_at_an_end() -> None:
    rng = np.random.default_rng(0)
    q0, dq0, q1, dq1 = (rng.normal(size=7) for _ in range(4))
    stroke = JointStroke(q0, dq0, q1, dq1, 0.25, 1.5)
    q, dq, _ = stroke.reference(0.0)
    assert np.allclose(q, q0) and np.allclose(dq, dq0)
    q, dq, _ = stroke.reference(0.25)
    assert np.allclose(q, q1) and np.allclose(dq, dq1)
    # past the end the reference holds the end (the skill extrapolates itself)
    assert np.allclose(stroke.reference(1.0)[0], q1)
    # velocity is the derivative of position (central difference at mid-stroke)
    h = 1e-6
    numeric = (stroke.reference(0.1 + h)[0] - stroke.reference(0.1 - h)[0]) / (2 * h)
    assert np.allclose(numeric, stroke.reference(0.1)[1], atol=1e-5)
    bound = np.full(7, 10.0)
    peaks = max(np.abs(stroke.reference(t)[2]).max() for t in np.linspace(0.0, 0.25, 101)) / 10.0
    assert stroke.peak_acceleration_ratio(bound) == pytest.approx(peaks, rel=1e-9)
    # from rest into a matched start (q1 - dq1 T / 2): uniform acceleration dq1 / T
    uniform = JointStroke(q1 - 0.5 * 0.25 * dq1, np.zeros(7), q1, dq1, 0.25, 1.5)
    assert np.allclose(uniform.reference(0.0)[2], dq1 / 0.25) and np.allclose(uniform.reference(0.2)[2], dq1 / 0.25)


def test_the_shipped_table_is_symmetric_and_a_foreign_file_is_refused(tmp_path) -> None:
    table = StrikeTable()
    q, dq, speed = table.nearest(np.array([1.0, 0.2]))
    q_m, dq_m, speed_m = table.nearest(np.array([1.0, -0.2]))
    mirror = np.array([-1.0, 1.0, -1.0, 1.0, -1.0, 1.0, -1.0])
    assert np.allclose(q_m, mirror * q) and np.allclose(dq_m, mirror * dq) and speed_m == speed > 1.0
    bad = tmp_path / "table.json"
    bad.write_text(json.dumps({"rows": [{"puck_robot": [1.0, 0.0], "q": [0.0] * 3, "dq": [0.0] * 3,
                                         "lp_speed": 1.0}]}))
    with pytest.raises(ValueError, match="postures not of the iiwa14's joints"):
        StrikeTable(bad)
    bad.write_text("{not json")
    with pytest.raises(ValueError, match="not a table of benchmarks/strike_postures.py"):
        StrikeTable(bad)
    with pytest.raises(ValueError, match="not a table"):
        StrikeTable(tmp_path / "missing.json")


def test_a_planned_contact_is_on_the_point_and_faster_than_the_settled_posture() -> None:
    bounds = reach_bounds(load_atacom_config(None, ee_x_upper=1.45, zeta_ee=20.0))
    planner = StrikePlanner(bounds)
    puck = np.array([0.95, 0.12])  # robot frame: world (-0.56, 0.12), inside the hit zone
    d = (GOAL - puck) / np.linalg.norm(GOAL - puck)
    contact = puck - R_CONTACT * d
    q, limit = planner.contact_posture(puck, contact, d)
    assert np.allclose(planner.ee(q), [contact[0], contact[1], bounds.height], atol=1e-4)
    assert (q >= bounds.q_low - 1e-9).all() and (q <= bounds.q_high + 1e-9).all()
    kin = ArmKinematics()
    st = kin.at(q)
    assert np.allclose(st.J @ limit.dq, [limit.speed * d[0], limit.speed * d[1], 0.0], atol=1e-6)
    # the posture the controller holds there (IK from q0 keeps q0's family) allows less than 1.2 m/s
    settled, ok = inverse_kinematics(kin.model, np.r_[contact, bounds.height], bounds.q0, tolerance=1e-9)
    assert ok and max_ee_speed(kin, bounds, settled, d).speed < 1.2 < 1.5 < limit.speed
    stroke = planner.stroke(q - 0.1 * limit.dq, np.zeros(7), q, limit, 5.0, 0.2)
    assert stroke.speed == limit.speed  # never more than the posture allows
    assert np.allclose(kin.at(stroke.q_contact).J @ stroke.dq_contact, st.J @ limit.dq)


def test_the_strike_parameter_is_checked() -> None:
    assert HitParams().strike == "line"
    assert from_mapping(HitParams, {"strike": "planned"}).strike == "planned"
    with pytest.raises(ParamError, match="strike"):
        from_mapping(HitParams, {"strike": "fast"})


def test_the_striker_shoots_faster_than_the_baseline_within_the_constraints() -> None:
    """The same 8 seeded hit-task episodes: the striker's shots are faster in the median, and no constraint is
    broken (computation time, a property of the machine, aside)."""
    striker = classify("agent.hierarchical:build_agent", 8, 0, "ideal", {}, agent_spec="striker")
    baseline = classify("agent.hierarchical:build_agent", 8, 0, "ideal", {}, agent_spec="baseline")
    assert np.median(striker.speeds) > 1.6 > 1.3 > np.median(baseline.speeds)
    kinds = {k for k, v in penalty_points(striker.penalties).items() if v and k not in ("computation_time", "total")}
    assert kinds == set()


def test_prioritised_acceleration_keeps_the_shot_line_where_a_joint_saturates() -> None:
    kin = ArmKinematics()
    q = reach_bounds().q0 + np.array([0.1, 0.5, 0.0, -0.9, 0.0, 0.6, 0.0])
    J = kin.at(q).J
    d = np.array([0.8, 0.6])
    task = np.array([6.0, -2.0, 0.5])  # an EE acceleration with a part across the shot
    joint = np.random.default_rng(0).normal(size=7)
    free = prioritised_acceleration(J, task, joint, d, np.full(7, -np.inf), np.full(7, np.inf))
    J_pinv = np.linalg.pinv(J)
    # the task-priority solve, to within the weights (the along-shot row: 1e-3 of it)
    assert np.allclose(free, J_pinv @ task + joint - J_pinv @ (J @ joint), atol=0.02)
    k = int(np.argmax(np.abs(free)))
    high, low = np.full(7, 20.0), np.full(7, -20.0)
    cap = 0.5 * free[k]
    (high if cap > 0 else low)[k] = cap
    capped = prioritised_acceleration(J, task, joint, d, low, high)
    assert capped[k] == pytest.approx(cap) and (capped <= high).all() and (capped >= low).all()

    def across_and_height_error(ddq: np.ndarray) -> float:
        e = J @ ddq - task
        return float(np.hypot(e[0] * d[1] - e[1] * d[0], e[2]))

    # the other joints keep the EE on its line; the whole command scaled (what ATACOM's box does) turns it
    assert across_and_height_error(capped) < 0.01 * across_and_height_error(free * cap / free[k])


def test_the_speed_limit_is_the_lp_optimum_highs_finds() -> None:
    # max_ee_speed's own active-set solve against HiGHS (scipy's linprog) on the same LP, at the table's postures
    # moved by up to a radian and in every direction: the same speed, and joint velocities that keep the box, the
    # shot direction, the height and the link rows
    from scipy.optimize import linprog

    from policies.strike import velocity_box

    bounds = reach_bounds(load_atacom_config(height_mode="equality"))
    kin, table = ArmKinematics(), StrikeTable()
    rng = np.random.default_rng(4)
    compared = 0
    for trial in range(150):
        q = table.postures[rng.integers(len(table.postures))] + rng.normal(0.0, (0.05, 0.3, 1.0)[trial % 3], 7)
        q = np.clip(q, bounds.q_low, bounds.q_high)
        angle = rng.uniform(-np.pi, np.pi)
        d = np.array([np.cos(angle), np.sin(angle)])
        st = kin.at(q)
        b_ub = bounds.zeta_link * (st.link_z - bounds.link_min)
        lim = max_ee_speed(kin, bounds, q, d)
        if (b_ub < 0.0).any():
            assert lim.speed == 0.0
            continue
        lo, hi = velocity_box(bounds, q)
        A_eq = np.hstack([st.J, np.r_[-d, 0.0][:, None]])
        A_ub = np.hstack([-st.J_link, np.zeros((len(b_ub), 1))])
        ref = linprog(np.r_[np.zeros(7), -1.0], A_ub=A_ub, b_ub=b_ub, A_eq=A_eq, b_eq=np.zeros(3),
                      bounds=[*zip(lo, hi, strict=True), (0.0, None)], method="highs")
        assert ref.status == 0
        assert lim.speed == pytest.approx(ref.x[7], rel=1e-7, abs=1e-9)
        assert (lim.dq >= lo - 1e-12).all() and (lim.dq <= hi + 1e-12).all()
        np.testing.assert_allclose(st.J @ lim.dq, np.r_[lim.speed * d, 0.0], atol=1e-9)
        assert (-st.J_link @ lim.dq <= b_ub + 1e-9).all()
        compared += 1
    assert compared > 100
