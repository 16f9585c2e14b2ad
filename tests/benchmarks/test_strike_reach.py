"""benchmarks/strike_reach.py: ATACOM's bounds, the LP against an exact vertex enumeration and hand-derived bounds,
the script posture against the controller's own settling, the posture search, the restitution and the JSON."""

from __future__ import annotations

import itertools
import json
import math
from pathlib import Path

import numpy as np
import pytest

from arena.specs import robot_spec
from benchmarks.strike_reach import (
    MIRROR,
    ArmKinematics,
    ReachBounds,
    clipped_resolved_rate,
    contact_points,
    contact_restitution,
    max_ee_speed,
    puck_speed,
    reach_bounds,
    refine_posture,
    resolved_rate,
    settled_posture,
    strike_reach,
    table,
    velocity_box,
    write_json,
    x_cap,
)
from control.atacom.controller import AtacomController

RESULTS = Path(__file__).resolve().parents[2] / "benchmarks" / "results" / "strike_reach.json"


@pytest.fixture(scope="module")
def bounds() -> ReachBounds:
    return reach_bounds()


@pytest.fixture(scope="module")
def kin() -> ArmKinematics:
    return ArmKinematics()


def _point(bounds: ReachBounds, world: tuple[float, float]):
    """The grid point of the 6 x 7 grid at a world puck position."""
    for p in contact_points(bounds, 6, 7):
        if np.allclose(p.puck_world, world):
            return p
    raise AssertionError(f"no grid point at {world}")


def _vertex_max(kin: ArmKinematics, bounds: ReachBounds, q: np.ndarray, d: np.ndarray) -> float:
    """The LP's optimum by brute force: max (J_xy^T d) . dq over the box with (n . J_xy) dq = 0 and J_z dq = 0
    (n normal to d) is attained at a vertex, where at most 2 joints are off their bounds: try all of them."""
    st = kin.at(q)
    lo, hi = velocity_box(bounds, q)
    c = st.J[:2].T @ d
    B = np.stack([st.J[:2].T @ np.array([-d[1], d[0]]), st.J[2]])
    best = -math.inf
    for free in itertools.combinations(range(7), 2):
        fixed = [i for i in range(7) if i not in free]
        for signs in itertools.product((0, 1), repeat=5):
            dq = np.zeros(7)
            dq[fixed] = np.where(np.array(signs) == 1, hi[fixed], lo[fixed])
            Bf = B[:, list(free)]
            if abs(np.linalg.det(Bf)) < 1e-12:
                continue
            dq[list(free)] = np.linalg.solve(Bf, -B[:, fixed] @ dq[fixed])
            inside = (dq >= lo - 1e-9).all() and (dq <= hi + 1e-9).all()
            links_ok = (-st.J_link @ dq <= bounds.zeta_link * (st.link_z - bounds.link_min) + 1e-9).all()
            if inside and links_ok:
                best = max(best, float(c @ dq))
    return best


def test_the_bounds_are_atacoms(bounds: ReachBounds) -> None:
    spec = robot_spec("iiwa14")
    ctrl = AtacomController("iiwa14")
    np.testing.assert_allclose(bounds.v_bar, 0.9 * 0.95 * spec.joint_vel_limit[1])
    np.testing.assert_allclose(bounds.v_bar, ctrl.vel_bar)
    np.testing.assert_allclose(bounds.q_low, ctrl.q_low)
    np.testing.assert_allclose(bounds.q_high, ctrl.q_high)


def test_the_velocity_box_narrows_only_toward_a_near_limit(bounds: ReachBounds) -> None:
    q = bounds.q0.copy()
    q[3] = bounds.q_low[3] + 0.01
    lo, hi = velocity_box(bounds, q)
    delta = bounds.q_half[3]
    x = (q[3] - bounds.q_center[3]) / delta
    viability = 3.0 * delta * (1.0 - x * x) / (2.0 * abs(x))  # zeta_joint = 3: about 3 x 0.01 rad/s
    assert lo[3] == pytest.approx(-min(viability, 5.0 * 0.01))
    assert lo[3] == pytest.approx(-0.0300, abs=2e-4)
    assert hi[3] == pytest.approx(bounds.v_bar[3])
    np.testing.assert_allclose(np.delete(hi, 3), np.delete(bounds.v_bar, 3))


def test_the_lp_is_exact_and_feasible(bounds: ReachBounds, kin: ArmKinematics) -> None:
    """At the script posture of one point: the LP's answer equals the vertex enumeration, lies between the
    unclipped resolved-rate line (a feasible point) and the triangle bound sum |J_d,i| v_bar_i, and its dq keeps
    the box, the direction and the height."""
    p = _point(bounds, (-0.5, 0.13))
    q = settled_posture(kin, bounds, p.ee)
    lim = max_ee_speed(kin, bounds, q, p.direction)
    st = kin.at(q)
    lo, hi = velocity_box(bounds, q)
    assert lim.speed == pytest.approx(_vertex_max(kin, bounds, q, p.direction), abs=1e-7)
    line = clipped_resolved_rate(kin, bounds, q, p.direction).line_speed
    assert line < lim.speed <= float(np.abs(st.J[:2].T @ p.direction) @ bounds.v_bar)
    assert (lim.dq >= lo - 1e-12).all() and (lim.dq <= hi + 1e-12).all()
    np.testing.assert_allclose(st.J[:2] @ lim.dq, lim.speed * p.direction, atol=1e-9)
    assert abs(st.J[2] @ lim.dq) < 1e-9
    assert len(lim.binding) >= 4  # a vertex: 7 joints, 3 equalities, s free
    # the line's own command is LP-feasible and moves the EE along d at the line speed
    dq_line = resolved_rate(kin, bounds, q, line * p.direction)
    assert (dq_line >= lo - 1e-7).all() and (dq_line <= hi + 1e-7).all()
    np.testing.assert_allclose(st.J @ dq_line, np.r_[line * p.direction, 0.0], atol=1e-6)


def test_the_ready_pose_along_x(bounds: ReachBounds, kin: ArmKinematics) -> None:
    """At q0 along +x, by hand: the least-norm line stops where the first joint reaches v_bar (joint 2)."""
    q0 = bounds.q0
    J = kin.at(q0).J
    u = np.linalg.pinv(J) @ np.array([1.0, 0.0, 0.0])
    by_hand = float(np.min(bounds.v_bar / np.maximum(np.abs(u), 1e-12)))
    assert by_hand == pytest.approx(0.9165, abs=1e-3)
    d = np.array([1.0, 0.0])
    assert clipped_resolved_rate(kin, bounds, q0, d).line_speed == pytest.approx(by_hand, rel=1e-6)
    lim = max_ee_speed(kin, bounds, q0, d)
    assert lim.speed == pytest.approx(_vertex_max(kin, bounds, q0, d), abs=1e-7)
    assert by_hand < lim.speed


def test_the_script_posture_is_where_the_controller_settles(bounds: ReachBounds, kin: ArmKinematics) -> None:
    p = _point(bounds, (-0.6, 0.26))
    q = settled_posture(kin, bounds, p.ee)
    ctrl = AtacomController("iiwa14")
    ctrl.reset(bounds.q0)
    for _ in range(400):
        qc, dqc = ctrl.command_state
        v = 5.0 * (p.ee[:2] - kin.model.ee_position(qc)[:2])
        v *= min(1.0, 1.0 / max(float(np.hypot(*v)), 1e-12))
        ctrl.step(ctrl.project_ee_velocity(qc, dqc, v), qc, dqc)
    np.testing.assert_allclose(q, ctrl.command_state[0], atol=1e-4)
    st = kin.at(q)
    assert np.linalg.norm(st.ee - p.ee) < 1e-7
    null = np.eye(7) - np.linalg.pinv(st.J) @ st.J
    assert np.linalg.norm(null @ (bounds.q0 - q)) < 1e-8
    # the mirror point settles in the mirror posture
    mirrored = settled_posture(kin, bounds, p.ee * np.array([1.0, -1.0, 1.0]))
    np.testing.assert_allclose(mirrored, MIRROR * q, atol=1e-9)


def test_the_committed_results_reproduce(bounds: ReachBounds, kin: ArmKinematics) -> None:
    """One row of benchmarks/results/strike_reach.json: its script LP and its best posture (feasible, a local
    maximum that a refinement from it keeps, and faster than the script posture)."""
    data = json.loads(RESULTS.read_text())
    row = next(r for r in data["rows"] if r["puck_world"] == [-0.5, 0.0])
    p = _point(bounds, (-0.5, 0.0))
    script_q = settled_posture(kin, bounds, p.ee)
    assert max_ee_speed(kin, bounds, script_q, p.direction).speed == pytest.approx(row["script"]["lp_speed"],
                                                                                   abs=1e-4)
    q_best = np.array(row["best"]["q"])
    refined = refine_posture(kin, bounds, p.ee, p.direction, q_best)
    assert refined is not None
    st = kin.at(refined)
    assert np.linalg.norm(st.ee - p.ee) < 1e-6
    assert (refined >= bounds.q_low - 1e-9).all() and (refined <= bounds.q_high + 1e-9).all()
    assert (st.link_z >= bounds.link_min - 1e-9).all()
    speed = max_ee_speed(kin, bounds, refined, p.direction).speed
    assert speed == pytest.approx(row["best"]["lp_speed"], abs=2e-3)
    assert speed == pytest.approx(_vertex_max(kin, bounds, refined, p.direction), abs=1e-7)
    assert speed > 1.5 * row["script"]["lp_speed"]


def test_restitution_and_puck_speed() -> None:
    e = contact_restitution()
    # both geoms keep the default solref (0.02 s, damping ratio 0.3)
    assert e == pytest.approx(math.exp(-math.pi * 0.3 / math.sqrt(1.0 - 0.09)), rel=1e-9)
    assert e == pytest.approx(0.3723, abs=1e-4)
    assert puck_speed(1.5, e) == pytest.approx(1.5 * (1.0 + e))


def test_x_cap_by_hand(bounds: ReachBounds) -> None:
    # zeta_ee 4 1/s, ee_x_upper 1.3 m: at x = 1.2 straight ahead 0.4 m/s; along 60 degrees twice that
    assert x_cap(bounds, np.array([1.2, 0.0, 0.1645]), np.array([1.0, 0.0])) == pytest.approx(0.4)
    d = np.array([0.5, math.sqrt(3.0) / 2.0])
    assert x_cap(bounds, np.array([1.2, 0.0, 0.1645]), d) == pytest.approx(0.8)


def test_a_small_run_round_trips_through_json(tmp_path: Path) -> None:
    result = strike_reach(nx=1, ny=2, starts=1, seed=3)
    path = tmp_path / "reach.json"
    write_json(result, path)
    assert json.loads(path.read_text()) == result
    a, b = result["rows"]
    assert a["puck_world"][1] == -b["puck_world"][1]
    # mirror points: the same speeds
    for key in ("line_speed", "best_capped"):
        assert a[key] == b[key]
    assert a["script"]["lp_speed"] == b["script"]["lp_speed"]
    assert a["best"]["lp_speed"] >= a["script"]["lp_speed"] >= a["line_speed"]
    assert "best-posture LP" in table(result)
