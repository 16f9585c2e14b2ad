"""Constraint kinds on crafted states and the penalty arithmetic (docs/arena.md)."""

import numpy as np
import pytest

from arena.constraints import ConstraintList
from arena.kinematics import RobotModel, inverse_kinematics
from arena.penalties import PenaltyAccount, computation_time_points, deployability_class
from arena.specs import IIWA14, PLANAR3


@pytest.fixture(scope="module")
def constraints() -> ConstraintList:
    return ConstraintList(IIWA14)


def violated(constraints: ConstraintList, q: np.ndarray, dq: np.ndarray) -> set[str]:
    return {k for k, v in constraints.worst_by_kind(q, dq).items() if v > 0}


def _q_for_ee(target: tuple[float, float, float]) -> np.ndarray:
    q, ok = inverse_kinematics(RobotModel("iiwa14"), np.array(target), IIWA14.q0)
    assert ok
    return q


def test_initial_pose_violates_nothing(constraints):
    assert violated(constraints, IIWA14.q0, np.zeros(7)) == set()


def test_joint_position_beyond_95_percent(constraints):
    q = IIWA14.q0.copy()
    q[6] = 0.951 * IIWA14.joint_pos_limit[1][6]  # the last joint spins the mallet about its own axis
    assert violated(constraints, q, np.zeros(7)) == {"joint_pos"}
    q[6] = 0.949 * IIWA14.joint_pos_limit[1][6]
    assert violated(constraints, q, np.zeros(7)) == set()


def test_joint_velocity_beyond_95_percent_only(constraints):
    dq = np.zeros(7)
    dq[4] = -0.96 * IIWA14.joint_vel_limit[1][4]
    assert violated(constraints, IIWA14.q0, dq) == {"joint_vel"}
    dq[4] = -0.94 * IIWA14.joint_vel_limit[1][4]
    assert violated(constraints, IIWA14.q0, dq) == set()


@pytest.mark.parametrize("target, expected", [
    ((0.57, 0.0, 0.1645), {"ee"}),      # behind x = 0.58415
    ((0.9, 0.48, 0.1645), {"ee"}),      # |y| > 0.47085
    ((0.9, 0.0, 0.19), {"ee"}),         # above the height band
    ((0.9, 0.0, 0.14), {"ee"}),         # below the height band
    ((0.9, 0.3, 0.1645), set()),
])
def test_end_effector_bounds(constraints, target, expected):
    assert violated(constraints, _q_for_ee(target), np.zeros(7)) == expected


def test_wrist_below_link_height_only(constraints):
    # A folded posture (found by search) whose wrist dips below 0.25 m while the EE stays in its box.
    q = np.array([1.29, 1.77, -1.05, -0.68, -0.41, 1.61, -0.13])
    assert violated(constraints, q, np.zeros(7)) == {"link"}


def test_planar_has_no_link_constraint():
    c = ConstraintList(PLANAR3)
    assert set(c.worst_by_kind(PLANAR3.q0, np.zeros(3))) == {"joint_pos", "joint_vel", "ee"}
    assert "link_constr" not in c


def test_reference_interface_values_and_jacobians(constraints):
    q, dq = IIWA14.q0, np.zeros(7)
    values = constraints.fun(q, dq)
    assert {k: v.shape for k, v in values.items()} == {"joint_pos_constr": (14,), "joint_vel_constr": (14,),
                                                         "ee_constr": (5,), "link_constr": (2,)}
    ee = constraints.get("ee_constr")
    jac = ee.jacobian(q, dq)
    eps = 1e-6
    for j in range(7):
        step = np.zeros(7)
        step[j] = eps
        fd = (ee.fun(q + step, dq) - ee.fun(q - step, dq)) / (2 * eps)
        np.testing.assert_allclose(jac[:, j], fd, atol=1e-6)


def test_penalty_points_once_per_episode_per_kind():
    acc = PenaltyAccount()
    for _ in range(10):  # the same violation every step costs its points once
        acc.record_step({"joint_pos": 0.1, "joint_vel": -1.0, "ee": 0.2, "link": -1.0}, 0.001)
    assert acc.end_episode() == 2.0 + 3.0
    acc.record_step({"joint_pos": -1.0, "joint_vel": 0.01, "ee": -1.0, "link": 0.5}, 0.001)
    assert acc.end_episode() == 1.0 + 3.0
    acc.record_step({"joint_pos": -1.0, "joint_vel": -1.0, "ee": -1.0, "link": -1.0}, 0.001)
    assert acc.end_episode() == 0.0
    assert acc.total_points == 9.0
    report = acc.report()
    assert report["kinds"]["joint_pos"] == {"points": 2.0, "episodes_violated": 1, "steps_violated": 10,
                                            "worst_value": 0.1}
    assert report["episodes"] == 3 and report["deployability"] == "deployable"


@pytest.mark.parametrize("times, points", [
    ([0.001] * 10, 0.0),
    ([0.001] * 9 + [0.021], 0.5),
    ([0.001] * 9 + [0.1001], 1.0),
    ([0.001] * 9 + [0.2001], 2.0),
    ([0.019] * 5 + [0.0215] * 5, 2.0),  # mean above 20 ms
    ([0.02] * 10, 0.0),                 # exactly at the limits is allowed
])
def test_computation_time_tiers(times, points):
    assert computation_time_points(times) == points


def test_computation_time_points_enter_the_account():
    acc = PenaltyAccount()
    for t in [0.001] * 99 + [0.15]:
        acc.record_step({"joint_pos": -1.0}, t)
    assert acc.end_episode() == 1.0
    assert acc.points_by_kind()["computation_time"] == 1.0


@pytest.mark.parametrize("total, cls", [(0, "deployable"), (500, "deployable"), (500.5, "improvable"),
                                        (1500, "improvable"), (1500.5, "non-deployable")])
def test_deployability_classes(total, cls):
    assert deployability_class(total) == cls


def test_merge_adds_parallel_accounts():
    a, b = PenaltyAccount(), PenaltyAccount()
    a.record_step({"ee": 0.1})
    a.end_episode()
    b.record_step({"ee": 0.1, "joint_vel": 0.2})
    b.end_episode()
    a.merge(b)
    assert a.total_points == 7.0 and a.episodes == 2
