"""Observations in each robot's own frame and the env_info description (docs/arena.md)."""

import numpy as np
import pytest

from arena.frames import Frame
from arena.world import AirHockeyWorld


@pytest.mark.parametrize("robot, n_robots, length", [("planar3", 1, 12), ("iiwa14", 1, 20), ("iiwa14", 2, 23)])
def test_observation_lengths(robot, n_robots, length):
    world = AirHockeyWorld(robot, n_robots)
    assert world.observe(1).shape == (length,)
    info = world.env_info(1)
    assert info["rl_info"].observation_space.shape == (length,)


def test_mirror_symmetric_state_gives_equal_observations():
    world = AirHockeyWorld("iiwa14", 2)
    world.reset(puck_position=(0.0, 0.0), puck_velocity=(0.0, 0.0, 0.0))
    for _ in range(5):
        world.hold()
    obs1, obs2 = world.observe(1), world.observe(2)
    others = np.r_[0:2, 3:23]
    np.testing.assert_allclose(obs1[others], obs2[others], atol=1e-9)
    # the puck's yaw is seen turned by pi from the other side (the puck is symmetric, its marker is not)
    assert np.isclose(np.mod(obs1[2] - obs2[2], 2 * np.pi), np.pi)


def test_frames_follow_the_reference_conventions():
    one, two = Frame(1), Frame(2)
    np.testing.assert_allclose(one.point_to_robot(np.array([0.2, 0.3])), [1.71, 0.3])
    np.testing.assert_allclose(two.point_to_robot(np.array([0.2, 0.3])), [1.31, -0.3])
    np.testing.assert_allclose(two.velocity_to_robot(np.array([1.0, 2.0, 3.0])), [-1.0, -2.0, 3.0])
    assert two.yaw_to_robot(0.5) == pytest.approx(0.5 - np.pi)
    np.testing.assert_allclose(two.point_to_world(two.point_to_robot(np.array([0.2, 0.3, 0.0]))), [0.2, 0.3, 0.0])


def test_observation_layout_in_robot_frame():
    world = AirHockeyWorld("iiwa14", 2)
    world.reset(puck_position=(0.25, -0.1), puck_velocity=(0.5, 0.2, 1.0), puck_yaw=0.3)
    obs1, obs2 = world.observe(1), world.observe(2)
    np.testing.assert_allclose(obs1[:6], [1.76, -0.1, 0.3, 0.5, 0.2, 1.0], atol=1e-9)
    np.testing.assert_allclose(obs2[:6], [1.26, 0.1, 0.3 - np.pi, -0.5, -0.2, 1.0], atol=1e-9)
    np.testing.assert_allclose(obs1[6:13], world.spec.q0, atol=1e-9)
    # the opponent's end-effector, seen from robot 1: at the far end, at universal-joint height
    np.testing.assert_allclose(obs1[20:23], [3.02 - 0.65, 0.0, 0.1645], atol=1e-6)


def test_env_info_has_the_reference_keys():
    world = AirHockeyWorld("iiwa14", 2)
    info = world.env_info(2)
    for key in ("env_name", "n_agents", "dt", "puck_pos_ids", "puck_vel_ids", "joint_pos_ids", "joint_vel_ids",
                "opponent_ee_ids", "table", "puck", "mallet", "robot", "rl_info", "constraints"):
        assert key in info
    robot = info["robot"]
    for key in ("n_joints", "ee_desired_height", "joint_pos_limit", "joint_vel_limit", "joint_acc_limit",
                "base_frame", "universal_height", "control_frequency", "robot_model", "robot_data"):
        assert key in robot
    assert info["dt"] == 0.02 and robot["control_frequency"] == 50
    np.testing.assert_allclose(robot["base_frame"][1][:3, 3], [1.51, 0.0, -0.1])
    np.testing.assert_allclose(robot["base_frame"][1][:2, :2], -np.eye(2))
    assert info["joint_pos_ids"] == list(range(6, 13)) and info["opponent_ee_ids"] == [20, 21, 22]
    assert info["table"] == {"length": 1.948, "width": 1.038, "goal_width": 0.25}
    assert set(info["constraints"].keys()) == {"joint_pos_constr", "joint_vel_constr", "ee_constr", "link_constr"}
