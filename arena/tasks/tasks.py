"""The four single-robot tasks: episode ends and success tests (docs/tasks.md, thesis §4.3.4), world frame.

Every task also ends when the puck leaves the playing area (|x| > 0.974 or |y| > 0.519, i.e. a goal) or moves
faster than 100 m/s, and after 500 steps (truncation). Success is tested on the last step.
"""

from __future__ import annotations

import numpy as np

from arena.specs import TABLE
from arena.tasks.base import TaskEnv
from arena.tasks.ranges import Y_HIT


def in_opponent_goal(puck: np.ndarray) -> bool:
    return bool(puck[0] > TABLE.half_length and abs(puck[1]) < TABLE.goal_half_width)


def stopped_in_own_half(puck: np.ndarray, v: np.ndarray) -> bool:
    """The defend/prepare target: -0.8 < x <= -0.2 and vx < 0.1 (signed)."""
    return bool(-0.8 < puck[0] <= -0.2 and v[0] < 0.1)


class HitEnv(TaskEnv):
    """Hit: shoot the puck into the opponent's goal. Ends when the puck is back in our half moving toward us
    (x > 0 and vx < 0 after crossing). The 7-DoF version has the scripted moving opponent (arena.tasks.opponent)."""

    task = "hit"
    # ee_puck_distance (the approach reward, Eq. 5.1), strike_point_distance (the approach to where a hit aims at the
    # goal), counter_miss (the miss distance at the far rim, Eq. 5.6), shot_aim (the shot's aim as it leaves) and
    # counter_hit (the seed's speed reward at the hit, Eq. 5.5: what a fast strike is paid) are off by default: the
    # seed's hit weighs the other four
    features = ("ee_progress", "puck_progress", "ee_speed", "goal", "ee_puck_distance", "strike_point_distance",
                "counter_miss", "shot_aim", "counter_hit", "constraint")
    default_weights = {"ee_progress": 1.0, "puck_progress": 1.0, "ee_speed": 1.0, "goal": 1.0}

    @classmethod
    def _has_opponent(cls, robot: str) -> bool:
        return robot == "iiwa14"

    def _task_end(self, puck: np.ndarray, v: np.ndarray) -> bool:
        return bool(puck[0] > 0.0 and v[0] < 0.0)

    def _success(self, puck: np.ndarray, v: np.ndarray) -> bool:
        return in_opponent_goal(puck)


class DefendEnv(TaskEnv):
    """Defend: stop the incoming puck in our half. Ends when it goes back over the centre line (x > 0, vx > 0) or
    slows below 0.1 m/s; success: -0.8 < x <= -0.2 and vx < 0.1 on the last step."""

    task = "defend"
    features = ("ee_puck_distance", "defend_hit", "defend_stop", "defend_conceded", "constraint")
    default_weights = {"ee_puck_distance": 1.0, "defend_hit": 1.0, "defend_stop": 1.0, "defend_conceded": 1.0}

    def _task_end(self, puck: np.ndarray, v: np.ndarray) -> bool:
        return bool((puck[0] > 0.0 and v[0] > 0.0) or float(np.linalg.norm(v)) < 0.1)

    def _success(self, puck: np.ndarray, v: np.ndarray) -> bool:
        return stopped_in_own_half(puck, v)


class PrepareEnv(TaskEnv):
    """Prepare: move a puck from near the rims into the hit zone. Ends at x > 0 or |y| < 0.01; success:
    -0.8 < x <= -0.2, |y| < 0.39105 and vx < 0.1."""

    task = "prepare"
    features = ("ee_puck_distance", "prepare_outcome", "constraint")
    default_weights = {"ee_puck_distance": 1.0, "prepare_outcome": 1.0}

    def _task_end(self, puck: np.ndarray, v: np.ndarray) -> bool:
        return bool(puck[0] > 0.0 or abs(puck[1]) < 0.01)

    def _success(self, puck: np.ndarray, v: np.ndarray) -> bool:
        return stopped_in_own_half(puck, v) and abs(puck[1]) < Y_HIT


class CounterAttackEnv(TaskEnv):
    """Counter-attack (thesis §4.3.4, §5.3.3): the defend start; success when the puck enters the opponent's goal
    after our hit. Ends at a goal either way, or when the puck (after our hit) reaches the opponent's end rim
    outside the goal mouth. No scripted defending opponent (the thesis used one only in some experiments)."""

    task = "counter_attack"
    # shot_aim is off by default (the seed's counter-attack weighs the other five)
    features = ("ee_puck_distance", "counter_hit", "counter_goal", "counter_miss", "counter_conceded", "shot_aim",
                "constraint")
    default_weights = {"ee_puck_distance": 1.0, "counter_hit": 1.0, "counter_goal": 1.0, "counter_miss": 1.0,
                       "counter_conceded": 1.0}

    def _task_end(self, puck: np.ndarray, v: np.ndarray) -> bool:
        return self._far_end_miss is not None

    def _success(self, puck: np.ndarray, v: np.ndarray) -> bool:
        return self._hit_step is not None and in_opponent_goal(puck)
