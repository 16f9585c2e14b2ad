"""``env_info``: the description of the world that a challenge-style agent is built from (docs/arena.md).

The keys and shapes follow the reference framework so that an agent written for it runs here unchanged:
``env_name, n_agents, dt, puck_pos_ids, puck_vel_ids, joint_pos_ids, joint_vel_ids, opponent_ee_ids, table,
puck, mallet, robot{...}, rl_info, constraints``. It is built from facts only (the robot spec, the robot count, the
interpolation orders and the env name), never from a running world.

Env names: the reference's task names are ``7dof-hit``, ``7dof-defend``, ``7dof-prepare``, ``3dof-hit``,
``3dof-defend`` and ``tournament`` (its agent builders branch on them). Tasks the reference lacks get a name in the
same pattern: ``3dof-prepare``, ``7dof-counter-attack``, ``3dof-counter-attack``. A world without a task calls
itself ``tournament`` (two robots) or ``7dof``/``3dof`` (one robot, the reference's "all tasks" flags).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import gymnasium as gym
import mujoco
import numpy as np

from arena.constraints import ConstraintList
from arena.control import expected_shape
from arena.frames import Frame
from arena.kinematics import RobotModel, load_robot_model
from arena.specs import CONTROL_DT, MALLET, PUCK, TABLE, RobotSpec

#: robot kind -> the reference's prefix of its env names
DOF_PREFIX: dict[str, str] = {"iiwa14": "7dof", "planar3": "3dof"}
#: the env names of the reference framework
REFERENCE_ENV_NAMES = ("7dof-hit", "7dof-defend", "7dof-prepare", "3dof-hit", "3dof-defend", "tournament")
TOURNAMENT = "tournament"


@dataclass(frozen=True)
class RLInfo:
    """The reference's ``MDPInfo`` fields an agent may read."""

    observation_space: gym.spaces.Box
    action_space: gym.spaces.Box | None
    gamma: float = 0.99
    horizon: int = 500
    dt: float = CONTROL_DT


def observation_bounds(q_lim: np.ndarray, v_lim: np.ndarray, with_opponent: bool) -> tuple[np.ndarray, np.ndarray]:
    """Declared observation bounds of the reference: puck x [0, 3.02], y +-1, yaw +-pi, v +-20, omega +-100, then
    the given (2, n) joint position and velocity bounds, and the opponent's EE box [1.5, 4.5] x +-1.5 x +-1.5."""
    low = [0.0, -1.0, -np.pi, -20.0, -20.0, -100.0, *q_lim[0], *v_lim[0]]
    high = [3.02, 1.0, np.pi, 20.0, 20.0, 100.0, *q_lim[1], *v_lim[1]]
    if with_opponent:
        low += [1.5, -1.5, -1.5]
        high += [4.5, 1.5, 1.5]
    return np.array(low), np.array(high)


def _dof_prefix(kind: str) -> str:
    try:
        return DOF_PREFIX[kind]
    except KeyError:
        raise ValueError(f"unknown robot kind {kind!r}; choose one of {sorted(DOF_PREFIX)}") from None


def task_env_name(kind: str, task: str) -> str:
    """The env name of a single-robot task: ``<7dof|3dof>-<task>``, underscores as dashes (``7dof-counter-attack``)."""
    if not task:
        raise ValueError("task name must not be empty")
    return f"{_dof_prefix(kind)}-{task.replace('_', '-')}"


def default_env_name(kind: str, n_robots: int) -> str:
    """The name of a world without a task: ``tournament`` for two robots, ``7dof``/``3dof`` for one."""
    if n_robots not in (1, 2):
        raise ValueError(f"n_robots must be 1 or 2, got {n_robots!r}")
    return TOURNAMENT if n_robots == 2 else _dof_prefix(kind)


def build_env_info(spec: RobotSpec, n_robots: int, interpolation_orders: Sequence[int | None], env_name: str,
                   robot_id: int = 1) -> dict:
    """The ``env_info`` of robot ``robot_id`` in a world of ``n_robots`` robots of kind ``spec``, whose robots use
    ``interpolation_orders`` (robot 1 first). The opponent's EE is observed (and ``opponent_ee_ids`` filled) in a
    two-iiwa world."""
    if n_robots not in (1, 2):
        raise ValueError(f"n_robots must be 1 or 2, got {n_robots!r}")
    if len(interpolation_orders) != n_robots:
        raise ValueError(f"need {n_robots} interpolation orders, got {len(interpolation_orders)}")
    if robot_id not in range(1, n_robots + 1):
        raise ValueError(f"robot_id must be in 1..{n_robots}, got {robot_id!r}")
    if not isinstance(env_name, str) or not env_name:
        raise ValueError(f"env_name must be a non-empty string, got {env_name!r}")
    n = spec.n_joints
    shapes = [expected_shape(o, n) for o in interpolation_orders]  # validates every order
    order = interpolation_orders[robot_id - 1]
    shape = shapes[robot_id - 1]
    with_opponent = n_robots == 2 and spec.kind == "iiwa14"
    low, high = observation_bounds(spec.joint_pos_limit, spec.joint_vel_limit, with_opponent)
    model = load_robot_model(spec.kind)
    # the reference bounds only the (2, n) [q; dq] actions, by the joint limits
    action_space = None
    if shape == (2, n):
        act_low = np.stack([spec.joint_pos_limit[0], spec.joint_vel_limit[0]])
        act_high = np.stack([spec.joint_pos_limit[1], spec.joint_vel_limit[1]])
        action_space = gym.spaces.Box(act_low, act_high, dtype=np.float64)
    info = {
        "env_name": env_name,
        "n_agents": n_robots,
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
            "base_frame": [Frame(rid).matrix() for rid in range(1, n_robots + 1)],
            "control_frequency": int(round(1 / CONTROL_DT)),
            "robot_model": model,
            "robot_data": mujoco.MjData(model),
            "interpolation_order": order,
        },
        "rl_info": RLInfo(observation_space=gym.spaces.Box(low, high, dtype=np.float64), action_space=action_space),
        "constraints": ConstraintList(spec, RobotModel(spec.kind)),
    }
    if spec.universal_height is not None:
        info["robot"]["universal_height"] = spec.universal_height
    return info
