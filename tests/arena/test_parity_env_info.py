"""Parity of ``env_info`` with the reference framework: the env names per task and robot, the keys and their values."""

import gymnasium as gym
import mujoco
import numpy as np
import pytest

import arena.tasks  # noqa: F401 (registers the task ids)
from arena.env_info import build_env_info, task_env_name
from arena.kinematics import RobotModel
from arena.specs import IIWA14, PLANAR3
from arena.world import AirHockeyWorld


@pytest.mark.parametrize("task_id, robot, name", [
    ("AirHockey/Hit-v0", "iiwa14", "7dof-hit"),
    ("AirHockey/Defend-v0", "iiwa14", "7dof-defend"),
    ("AirHockey/Prepare-v0", "iiwa14", "7dof-prepare"),
    ("AirHockey/Hit-v0", "planar3", "3dof-hit"),
    ("AirHockey/Defend-v0", "planar3", "3dof-defend"),
    # tasks the reference lacks: the same pattern
    ("AirHockey/Prepare-v0", "planar3", "3dof-prepare"),
    ("AirHockey/CounterAttack-v0", "iiwa14", "7dof-counter-attack"),
    ("AirHockey/CounterAttack-v0", "planar3", "3dof-counter-attack"),
])
def test_task_env_names(task_id, robot, name):
    env = gym.make(task_id, robot=robot, observation="challenge").unwrapped
    assert env.env_info()["env_name"] == name


def test_two_robot_world_is_the_tournament():
    # the match referee plays in this world (arena.match.play_match)
    world = AirHockeyWorld("iiwa14", 2)
    assert [world.env_info(r)["env_name"] for r in (1, 2)] == ["tournament", "tournament"]
    assert AirHockeyWorld("iiwa14", 1).env_info(1)["env_name"] == "7dof"
    assert AirHockeyWorld("planar3", 1).env_info(1)["env_name"] == "3dof"


def test_env_name_of_an_unknown_robot_is_refused():
    with pytest.raises(ValueError, match="unknown robot kind"):
        task_env_name("ur5", "hit")


REFERENCE_KEYS = {"env_name", "n_agents", "dt", "puck_pos_ids", "puck_vel_ids", "joint_pos_ids", "joint_vel_ids",
                  "opponent_ee_ids", "table", "puck", "mallet", "robot", "rl_info", "constraints"}
REFERENCE_ROBOT_KEYS = {"n_joints", "ee_desired_height", "joint_pos_limit", "joint_vel_limit", "joint_acc_limit",
                        "base_frame", "control_frequency", "robot_model", "robot_data"}


def test_iiwa_hit_env_info_keys_and_values():
    info = gym.make("AirHockey/Hit-v0", robot="iiwa14", observation="challenge").unwrapped.env_info()
    # the reference's keys, plus our interpolation order of the agent
    assert set(info) == REFERENCE_KEYS
    assert set(info["robot"]) == REFERENCE_ROBOT_KEYS | {"universal_height", "interpolation_order"}
    assert info["n_agents"] == 2 and info["dt"] == 0.02
    assert info["puck_pos_ids"] == [0, 1, 2] and info["puck_vel_ids"] == [3, 4, 5]
    assert info["joint_pos_ids"] == list(range(6, 13)) and info["joint_vel_ids"] == list(range(13, 20))
    assert info["opponent_ee_ids"] == [20, 21, 22]
    assert info["table"] == {"length": 1.948, "width": 1.038, "goal_width": 0.25}
    assert info["puck"] == {"radius": 0.03165} and info["mallet"] == {"radius": 0.04815}
    robot = info["robot"]
    assert robot["n_joints"] == 7 and robot["ee_desired_height"] == 0.1645 and robot["universal_height"] == 0.0645
    assert robot["control_frequency"] == 50 and robot["interpolation_order"] == 3
    np.testing.assert_allclose(robot["joint_pos_limit"][1], [2.96706, 2.0944, 2.96706, 2.0944, 2.96706, 2.0944,
                                                             3.05433])
    np.testing.assert_allclose(robot["joint_vel_limit"][1], np.deg2rad([85, 85, 100, 75, 130, 135, 135]))
    np.testing.assert_allclose(robot["joint_acc_limit"], 10 * robot["joint_vel_limit"])
    assert len(robot["base_frame"]) == 2
    np.testing.assert_allclose(robot["base_frame"][0][:3, 3], [-1.51, 0.0, -0.1])
    np.testing.assert_allclose(robot["base_frame"][1][:2, :2], -np.eye(2))
    assert isinstance(robot["robot_model"], mujoco.MjModel) and isinstance(robot["robot_data"], mujoco.MjData)
    rl = info["rl_info"]
    assert (rl.dt, rl.gamma, rl.horizon) == (0.02, 0.99, 500)
    assert rl.observation_space.shape == (23,) and rl.action_space.shape == (2, 7)
    assert list(info["constraints"].keys()) == ["joint_pos_constr", "joint_vel_constr", "ee_constr", "link_constr"]


def test_link_constraint_lists_wrist_before_elbow():
    info = build_env_info(IIWA14, 1, (3,), "7dof-defend")
    q = IIWA14.q0
    link = info["constraints"].get("link_constr").fun(q, np.zeros(7))
    kin = RobotModel("iiwa14")
    kin.set_state(q)
    wrist = kin.data.xpos[kin.model.body("iiwa_1/link_7").id, 2]
    elbow = kin.data.xpos[kin.model.body("iiwa_1/link_4").id, 2]
    # measured at q0 (the challenge's facts): wrist 0.671, elbow 0.772 above the base
    np.testing.assert_allclose(link, [0.25 - wrist, 0.25 - elbow])
    assert wrist == pytest.approx(0.671, abs=1e-3) and elbow == pytest.approx(0.772, abs=1e-3)


def test_planar_env_info_has_no_opponent_and_no_link_constraint():
    info = build_env_info(PLANAR3, 1, (3,), "3dof-hit")
    assert info["n_agents"] == 1 and info["opponent_ee_ids"] == []
    assert "universal_height" not in info["robot"]
    assert list(info["constraints"].keys()) == ["joint_pos_constr", "joint_vel_constr", "ee_constr"]
    assert info["rl_info"].observation_space.shape == (12,)


@pytest.mark.parametrize("order, action_shape", [(3, (2, 7)), (-1, (2, 7)), (1, None), (None, None)])
def test_action_space_follows_the_interpolation_order(order, action_shape):
    info = build_env_info(IIWA14, 2, (order, 3), "tournament")
    space = info["rl_info"].action_space
    assert (None if space is None else space.shape) == action_shape
    assert info["robot"]["interpolation_order"] == order


@pytest.mark.parametrize("kwargs, message", [
    ({"n_robots": 3, "interpolation_orders": (3, 3, 3)}, "n_robots"),
    ({"interpolation_orders": (3,)}, "interpolation orders"),
    ({"interpolation_orders": (3, 7)}, "unknown interpolation order"),
    ({"robot_id": 3}, "robot_id"),
    ({"env_name": ""}, "env_name"),
])
def test_bad_arguments_are_refused(kwargs, message):
    args = {"spec": IIWA14, "n_robots": 2, "interpolation_orders": (3, 3), "env_name": "tournament", **kwargs}
    with pytest.raises(ValueError, match=message):
        build_env_info(**args)
