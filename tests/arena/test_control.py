"""The command path: interpolation orders, safety limiter, PD with feed-forward, initial pose (docs/arena.md)."""

import numpy as np
import pytest

from arena.control import SegmentState, apply_safety_limiter, expected_shape, interpolate
from arena.kinematics import RobotModel, inverse_kinematics
from arena.specs import IIWA14
from arena.world import AirHockeyWorld, InvalidAction

ORDERS = [1, 2, 3, 4, 5, -1, None]


@pytest.mark.parametrize("robot, expected", [("iiwa14", (0.65, 0.0, 0.1645)), ("planar3", (0.65, 0.0, 0.1))])
def test_initial_end_effector_position(robot, expected):
    world = AirHockeyWorld(robot, 1)
    np.testing.assert_allclose(world.ee_position(1), expected, atol=5e-3)


@pytest.mark.parametrize("mode", ["fast", "exact"])
def test_holding_the_initial_command_is_steady_for_ten_seconds(mode):
    world = AirHockeyWorld("iiwa14", 1, controller_mode=mode)
    command = [world.hold_command(1)]
    for _ in range(25):  # 0.5 s: the arm settles under the mallet's weight
        world.step(command)
    settled = world.joint_state(1)[0]
    # The controller's robot-only model has no mallet, so the arm sags as in the reference (about 2 mm at the EE).
    assert np.abs(settled - IIWA14.q0).max() < 2e-3
    worst = 0.0
    for _ in range(500):
        world.step(command)
        worst = max(worst, np.abs(world.joint_state(1)[0] - settled).max())
    assert worst < 1e-3
    np.testing.assert_allclose(world.ee_position(1), (0.65, 0.0, 0.1645), atol=3e-3)


def _half_table_path(leg_s: float = 1.5) -> tuple[np.ndarray, np.ndarray]:
    """EE waypoints (robot frame) of a smooth sweep across the reachable half table, and their IK."""
    model = RobotModel("iiwa14")
    corners = np.array([[0.65, 0.0], [1.25, 0.35], [0.75, -0.4], [1.3, -0.2], [0.65, 0.0]])
    s = np.linspace(0.0, 1.0, int(leg_s / 0.02) + 1)[1:]
    smooth = 10 * s**3 - 15 * s**4 + 6 * s**5  # zero velocity and acceleration at both ends of a leg
    xy = [corners[0]] + [a + f * (b - a) for a, b in zip(corners[:-1], corners[1:], strict=True) for f in smooth]
    ee = np.column_stack([np.array(xy), np.full(len(xy), 0.1645)])
    q = [IIWA14.q0]
    for target in ee[1:]:
        sol, ok = inverse_kinematics(model, target, q[-1])
        assert ok
        q.append(sol)
    return ee, np.array(q)


@pytest.mark.parametrize("mode", ["fast", "exact"])
def test_cubic_trajectory_across_the_half_table_is_tracked_within_a_centimetre(mode):
    ee, q = _half_table_path()
    dq = np.gradient(q, 0.02, axis=0)
    world = AirHockeyWorld("iiwa14", 1, interpolation_orders=3, controller_mode=mode)
    robot = world.robots[0]
    errors, true_speed = [], []
    for k in range(1, len(q)):
        world.step([np.stack([q[k], dq[k]])])
        errors.append(np.linalg.norm(world.ee_position(1) - ee[k]))
        true_speed.append(np.abs(world.data.qvel[robot.dof_idx]) / IIWA14.joint_vel_limit[1])
    assert max(errors) < 0.01
    # The simulator's own joint velocity (not only the filtered one) stays near the command: no millisecond chatter.
    commanded = np.max(np.abs(dq) / IIWA14.joint_vel_limit[1])
    assert np.max(true_speed) < commanded + 0.1


@pytest.mark.parametrize("order", ORDERS)
def test_each_order_accepts_its_shape_and_rejects_others(order):
    world = AirHockeyWorld("iiwa14", 1, interpolation_orders=order)
    good = world.hold_command(1)
    assert good.shape == expected_shape(order, 7)
    world.step([good])
    for bad_shape in [(7,), (2, 7), (3, 7), (20, 3, 7), (2, 6)]:
        if bad_shape == good.shape:
            continue
        with pytest.raises(InvalidAction, match="expects an action of shape"):
            world.step([np.zeros(bad_shape)])


def test_non_finite_action_is_rejected_before_the_physics():
    world = AirHockeyWorld("iiwa14", 1)
    before = world.data.qpos.copy()
    bad = world.hold_command(1)
    bad[0, 3] = np.nan
    with pytest.raises(InvalidAction, match="NaN"):
        world.step([bad])
    np.testing.assert_array_equal(world.data.qpos, before)


def test_unknown_order_is_an_error():
    with pytest.raises(ValueError, match="unknown interpolation order"):
        AirHockeyWorld("iiwa14", 1, interpolation_orders=7)


@pytest.mark.parametrize("order", [3, 4, 5, -1])
def test_segments_meet_their_boundary_conditions(order):
    rng = np.random.default_rng(0)
    start = SegmentState(rng.normal(size=3), rng.normal(size=3), rng.normal(size=3))
    target = rng.normal(size=(3 if order == 5 else 2, 3))
    pos, vel, acc = interpolate(target, order, start)
    np.testing.assert_allclose(pos[-1], target[0], atol=1e-9)
    np.testing.assert_allclose(vel[-1], target[1], atol=1e-9)
    if order == 5:
        np.testing.assert_allclose(acc[-1], target[2], atol=1e-6)
    # the segment continues the start state: extrapolating the samples back to t = 0 recovers p0 (and v0)
    t = np.arange(1, 21) * 1e-3
    fit = np.polyfit(t, pos, 5)
    np.testing.assert_allclose(fit[-1], start.pos, atol=1e-6)
    if order != -1:
        np.testing.assert_allclose(fit[-2], start.vel, atol=1e-3)


def test_quadratic_drops_start_velocity_for_a_near_target():
    start = SegmentState(np.zeros(2), np.ones(2), np.zeros(2))
    pos, _, _ = interpolate(np.array([5e-4, 0.0]), 2, start)
    np.testing.assert_allclose(pos[-1], [5e-4, 0.0], atol=1e-12)
    assert np.all(np.diff(pos[:, 1]) == 0)  # no overshoot from the dropped velocity


def test_safety_limiter_rate_limits_and_keeps_joint_limits():
    low, high = IIWA14.joint_pos_limit
    prev = high - 0.01
    pos = np.tile(high + 0.5, (20, 1))  # far beyond the limit
    vel = np.tile(IIWA14.joint_vel_limit[1] * 3, (20, 1))
    q_c, dq_c = apply_safety_limiter(pos, vel, prev, IIWA14)
    assert np.all(q_c <= high + 1e-12)
    assert np.all(np.abs(np.diff(np.vstack([prev, q_c]), axis=0)) <= IIWA14.joint_vel_limit[1] * 1e-3 + 1e-12)
    assert np.all(dq_c <= IIWA14.joint_vel_limit[1] + 1e-12)
    inside = np.tile(IIWA14.q0, (20, 1))
    q_c, dq_c = apply_safety_limiter(inside, np.zeros((20, 7)), IIWA14.q0, IIWA14)
    np.testing.assert_array_equal(q_c, inside)


def test_fast_mode_timeline_matches_mujocos_own_history_writer():
    """The vectorised write into the actuator history moves the arm exactly as mj_initCtrlHistory would."""
    import mujoco

    from arena.mjcf import CTRL_HISTORY_SAMPLES

    base = IIWA14.kp * IIWA14.q0 + np.random.default_rng(0).normal(scale=5.0, size=(20, 7))
    ours = AirHockeyWorld("iiwa14", 1)
    ours._run_fast(base)  # noqa: SLF001 - the write under test
    ref = AirHockeyWorld("iiwa14", 1)
    m, d = ref.model, ref.data
    times = ref._timeline_offsets + d.time  # noqa: SLF001
    for k in range(7):
        values = np.r_[np.full(CTRL_HISTORY_SAMPLES - 20, base[0, k]), base[:, k]][:, None]
        mujoco.mj_initCtrlHistory(m, d, k, times, values)
    mujoco.mj_step(m, d, 20)
    np.testing.assert_array_equal(ours.data.qpos, ref.data.qpos)
    assert np.abs(ours.joint_state(1)[0] - IIWA14.q0).max() > 1e-5  # the commands did move the arm
