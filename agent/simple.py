"""Simple challenge-style agents: opponents for tests and the tournament's floor.

- :class:`arena.agents.HoldAgent` keeps its pose (``build_hold_agent``).
- :class:`GoalGuardAgent` slides its mallet along a guard line in front of its goal, following the puck's y (or,
  for a puck coming at it, the y where the puck will cross the line, with one rim bounce). It never attacks.

Both speak the challenge interface: ``reset()`` and ``draw_action(obs)`` -> (2, n) [q; dq] for interpolation
order 3, built from ``env_info``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from arena.agents import HoldAgent
from arena.kinematics import RobotModel, inverse_kinematics
from arena.specs import PUCK, TABLE, robot_spec
from control.params import check_fields, from_mapping, number, param

GOAL_HALF_WIDTH = TABLE.goal_half_width
#: the table's half width minus the puck radius, in the robot frame |y|: where the puck centre bounces
BOUNCE_Y = TABLE.half_width - PUCK.radius


def predict_crossing_y(x: float, y: float, vx: float, vy: float, line_x: float) -> float | None:
    """The y (robot frame) at which a puck moving toward -x crosses x = line_x, folding rim bounces; None if it
    moves away."""
    if vx >= -1e-6:
        return None
    t = (line_x - x) / vx
    if t < 0:
        return None
    y_free = y + vy * t
    # Fold the straight-line path into the strip |y| <= BOUNCE_Y (ideal mirror bounces).
    period = 4 * BOUNCE_Y
    z = (y_free + BOUNCE_Y) % period
    return (z if z <= 2 * BOUNCE_Y else period - z) - BOUNCE_Y


@dataclass(frozen=True)
class GoalGuardParams:
    """Settings of :class:`GoalGuardAgent` (the ``params`` of the ``guard`` version)."""

    section: ClassVar[str] = "params"

    line_x: float = param(0.70, number(0.6, 1.2), "[m] the guard line (robot frame x)")
    reach: float = param(0.08, number(0.0, 0.4), "[m] the mallet moves up to the goal's half width plus this")
    max_speed: float = param(0.8, number(0.05, 3.0), "[m/s] EE speed along the line")
    velocity_margin: float = param(0.8, number(0.05, 1.0), "share of the joint velocity limit the commands use")

    def __post_init__(self) -> None:
        check_fields(self)


class GoalGuardAgent:
    """Guards the goal: the mallet moves on a line x = ``line_x`` (robot frame), limited to the goal's width
    plus ``reach``, toward the puck's predicted crossing point, at most ``max_speed`` m/s."""

    def __init__(self, env_info: dict, params: GoalGuardParams | None = None) -> None:
        params = params or GoalGuardParams()
        robot = env_info["robot"]
        if robot["n_joints"] != 7:
            raise ValueError("GoalGuardAgent is written for the iiwa14")
        self.model = RobotModel("iiwa14")
        self.height = robot["ee_desired_height"]
        self.line_x = params.line_x
        self.y_limit = GOAL_HALF_WIDTH + params.reach
        self.max_step = params.max_speed * env_info["dt"]
        self.dt = env_info["dt"]
        self.v_max = params.velocity_margin * robot["joint_vel_limit"][1]
        self.q0 = robot_spec("iiwa14").q0.copy()
        self.reset()

    def reset(self) -> None:
        self.q_cmd = self.q0.copy()
        self.target = self.model.ee_position(self.q0)

    def draw_action(self, observation: np.ndarray) -> np.ndarray:
        x, y = observation[0], observation[1]
        vx, vy = observation[3], observation[4]
        crossing = predict_crossing_y(x, y, vx, vy, self.line_x)
        goal_y = y if crossing is None else crossing
        desired = np.array([self.line_x, np.clip(goal_y, -self.y_limit, self.y_limit), self.height])
        step = desired - self.target
        dist = np.linalg.norm(step)
        if dist > self.max_step:
            step *= self.max_step / dist
        self.target = self.target + step
        q_next, _ = inverse_kinematics(self.model, self.target, self.q_cmd, iterations=10)
        dq = np.clip((q_next - self.q_cmd) / self.dt, -self.v_max, self.v_max)
        q_next = self.q_cmd + dq * self.dt
        self.q_cmd = q_next
        return np.stack([q_next, dq])


def build_hold_agent(env_info: dict, **kwargs: object) -> HoldAgent:
    """The statue (``agent.simple:build_hold_agent``): keeps its initial pose; it takes no parameters."""
    if kwargs:
        raise ValueError(f"the hold agent takes no parameters, got {sorted(kwargs)}")
    return HoldAgent(env_info)


def build_goal_guard(env_info: dict, **params: float) -> GoalGuardAgent:
    """The goal guard (``agent.simple:build_goal_guard``): defaults updated by ``params``, validated."""
    return GoalGuardAgent(env_info, from_mapping(GoalGuardParams, params))
