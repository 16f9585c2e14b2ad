"""``env_info``: the description of the world that a challenge-style agent is built from (spec §8).

The keys and shapes follow the reference framework so that an agent written for it runs here unchanged:
``env_name, n_agents, dt, puck_pos_ids, puck_vel_ids, joint_pos_ids, joint_vel_ids, opponent_ee_ids, table,
puck, mallet, robot{...}, rl_info, constraints``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import gymnasium as gym
import mujoco
import numpy as np

from arena.constraints import ConstraintList
from arena.kinematics import RobotModel, load_robot_model
from arena.specs import CONTROL_DT, MALLET, PUCK, TABLE

if TYPE_CHECKING:
    from arena.world import AirHockeyWorld


@dataclass(frozen=True)
class RLInfo:
    """The reference's ``MDPInfo`` fields an agent may read."""

    observation_space: gym.spaces.Box
    action_space: gym.spaces.Box
    gamma: float = 0.99
    horizon: int = 500


def observation_bounds(q_lim: np.ndarray, v_lim: np.ndarray, with_opponent: bool) -> tuple[np.ndarray, np.ndarray]:
    """Declared observation bounds (spec §3): puck x [0, 3.02], y +-1, yaw +-pi, v +-20, omega +-100, then the
    given (2, n) joint position and velocity bounds, and the opponent's EE box."""
    low = [0.0, -1.0, -np.pi, -20.0, -20.0, -100.0, *q_lim[0], *v_lim[0]]
    high = [3.02, 1.0, np.pi, 20.0, 20.0, 100.0, *q_lim[1], *v_lim[1]]
    if with_opponent:
        low += [1.5, -1.5, -1.5]
        high += [4.5, 1.5, 1.5]
    return np.array(low), np.array(high)


def env_name(world: AirHockeyWorld) -> str:
    dof = "7dof" if world.spec.kind == "iiwa14" else "3dof"
    return "tournament" if world.n_robots == 2 else dof


def build_env_info(world: AirHockeyWorld, robot_id: int = 1) -> dict:
    spec = world.spec
    n = spec.n_joints
    with_opponent = world.n_robots == 2 and spec.kind == "iiwa14"
    low, high = observation_bounds(spec.joint_pos_limit, spec.joint_vel_limit, with_opponent)
    robot = world.robots[robot_id - 1]
    model = load_robot_model(spec.kind)
    action_shape = (2, n) if robot.controller.order in (3, 4, -1) else None
    act_low = np.stack([spec.joint_pos_limit[0], spec.joint_vel_limit[0]])
    act_high = np.stack([spec.joint_pos_limit[1], spec.joint_vel_limit[1]])
    info = {
        "env_name": env_name(world),
        "n_agents": world.n_robots,
        "dt": CONTROL_DT,
        "puck_pos_ids": [0, 1, 2],
        "puck_vel_ids": [3, 4, 5],
        "joint_pos_ids": list(range(6, 6 + n)),
        "joint_vel_ids": list(range(6 + n, 6 + 2 * n)),
        "opponent_ee_ids": list(range(6 + 2 * n, 9 + 2 * n)) if with_opponent else [],
        "table": {"length": TABLE.length, "width": TABLE.width, "goal_width": TABLE.goal_width},
        "puck": {"radius": PUCK.radius},
        "mallet": {"radius": MALLET.radius},
        "robot": {
            "n_joints": n,
            "ee_desired_height": spec.ee_desired_height,
            "joint_pos_limit": spec.joint_pos_limit.copy(),
            "joint_vel_limit": spec.joint_vel_limit.copy(),
            "joint_acc_limit": spec.joint_acc_limit.copy(),
            "base_frame": [r.frame.matrix() for r in world.robots],
            "control_frequency": int(round(1 / CONTROL_DT)),
            "robot_model": model,
            "robot_data": mujoco.MjData(model),
            "interpolation_order": robot.controller.order,
        },
        "rl_info": RLInfo(
            observation_space=gym.spaces.Box(low, high, dtype=np.float64),
            action_space=gym.spaces.Box(act_low, act_high, dtype=np.float64) if action_shape else None,
        ),
        "constraints": ConstraintList(spec, RobotModel(spec.kind)),
    }
    if spec.universal_height is not None:
        info["robot"]["universal_height"] = spec.universal_height
    return info
