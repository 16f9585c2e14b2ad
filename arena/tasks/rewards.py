"""Reward features of the tasks (thesis §5.3-5.4) and their weighting.

Each feature is a named function of a :class:`StepContext` (what happened in one 20 ms step, world frame). A task
declares which features it uses and their default importance coefficients; the reward is
``sum_i c_i * f_i`` (Eq. 5.8) with the coefficients normalised so that ``sum_i c_i**2 = 1`` (Eq. 5.7).

Features (values as documented in docs/tasks.md):

- ``ee_puck_distance``: -||p_ee - p_puck|| (xy) on every step before the first hit, else 0 (Eq. 5.1, signed so
  that approaching pays).
- ``defend_hit``: 1000 - 300 ||v_puck|| on the step of the first hit (Eq. 5.2).
- ``defend_stop``: +2000 on the last step if the defend success test holds.
- ``defend_conceded``: -2000 on the step the puck enters our goal (the seed's conceded-goal penalty, reward step 2).
- ``counter_hit``: 100 + 50 ||v_puck||^3 on the step of the first hit (Eq. 5.5).
- ``counter_goal``: +2000 on the step the puck enters the opponent's goal after our hit.
- ``counter_miss``: -100 ||P_puck - P_goal|| when the puck, after our hit, first reaches the opponent's end rim
  outside the goal mouth (Eq. 5.6); P_puck = (0.974, y) is the rim point it hit, P_goal = (0.974, 0).
- ``counter_conceded``: -100 on the step the puck enters our goal.
- ``strike_point_distance``: -||p_ee - p_strike|| (xy) on every step before the first hit, else 0, where p_strike
  is the mallet centre that touches the puck on the line from the opponent's goal centre through the puck: from
  there a hit sends the puck straight at the goal (the approach term of a hit that must aim).
- ``shot_aim``: 100 * min(1, alpha / epsilon) once, on the step after the first hit (the shot as it leaves the
  mallet), where epsilon is the angle between the puck's velocity and the line from the puck to the opponent's goal
  centre and alpha the half-angle of the goal mouth (for the puck's centre) seen from the puck; 100 for a straight
  shot on the mouth, falling smoothly with the aim error; 0 for a shot slower than 0.1 m/s (RL3's hit reward gave
  50 * aim at the hit). The dense aim term a judged hit needs: the goal alone says nothing about a near miss.
- ``ee_progress``: before the first hit, the EE displacement along the unit vector from the episode's initial EE
  position to the puck, over v_max * dt (thesis §5.4.4).
- ``puck_progress``: after the first hit, the puck displacement along the unit vector from the puck's position at
  the hit to the opponent's goal centre, over v_max * dt.
- ``ee_speed``: ||v_ee|| / v_max.
- ``goal``: +2000 on the step the puck enters the opponent's goal (the sparse target of the hit task).
- ``prepare_outcome``: +2000 on the last step if the prepare success test holds.
- ``constraint``: minus the penalty points of the constraint kinds violated in this step (default weight 0).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import numpy as np

from arena.penalties import KIND_POINTS
from arena.specs import CONTROL_DT, MALLET, PUCK, TABLE

#: EE speed used to normalise the dense hit features (m/s); about the fastest the arms' joint limits allow
EE_SPEED_MAX = 2.5
#: centre of the opponent's goal line, world frame
OPPONENT_GOAL = np.array([TABLE.half_length, 0.0])
GOAL_REWARD = 2000.0


@dataclass
class StepContext:
    """What one step did, in the world frame (xy unless noted)."""

    ee: np.ndarray
    ee_prev: np.ndarray
    ee_start: np.ndarray
    ee_velocity: np.ndarray  # 3D finite difference
    puck: np.ndarray
    puck_prev: np.ndarray
    puck_velocity: np.ndarray  # vx, vy
    puck_at_hit: np.ndarray | None = None
    first_hit: bool = False  # the first hit of the episode happened in this step
    hit_before: bool = False  # a hit happened in an earlier step
    last_step: bool = False
    success: bool = False
    scored: bool = False  # puck entered the opponent's goal in this step
    conceded: bool = False  # puck entered our goal in this step
    far_end_miss: np.ndarray | None = None  # where the puck reached the opponent's end rim (after our hit)
    shot: bool = False  # this is the step after the first hit: the puck has left the mallet with its shot velocity
    violated: list[str] = field(default_factory=list)
    dt: float = CONTROL_DT


def _unit(v: np.ndarray) -> np.ndarray:
    n = float(np.linalg.norm(v))
    return v / n if n > 1e-9 else np.zeros_like(v)


def ee_puck_distance(c: StepContext) -> float:
    if c.hit_before or c.first_hit:
        return 0.0
    return -float(np.linalg.norm(c.ee - c.puck))


def strike_point_distance(c: StepContext) -> float:
    if c.hit_before or c.first_hit:
        return 0.0
    strike = c.puck - (MALLET.radius + PUCK.radius) * _unit(OPPONENT_GOAL - c.puck)
    return -float(np.linalg.norm(c.ee - strike))


def defend_hit(c: StepContext) -> float:
    return 1000.0 - 300.0 * float(np.linalg.norm(c.puck_velocity)) if c.first_hit else 0.0


def defend_stop(c: StepContext) -> float:
    return GOAL_REWARD if (c.last_step and c.success and not c.conceded) else 0.0


def defend_conceded(c: StepContext) -> float:
    return -GOAL_REWARD if c.conceded else 0.0


def counter_hit(c: StepContext) -> float:
    return 100.0 + 50.0 * float(np.linalg.norm(c.puck_velocity)) ** 3 if c.first_hit else 0.0


def counter_goal(c: StepContext) -> float:
    return GOAL_REWARD if (c.scored and (c.hit_before or c.first_hit)) else 0.0


def counter_miss(c: StepContext) -> float:
    if c.far_end_miss is None:
        return 0.0
    return -100.0 * float(np.linalg.norm(c.far_end_miss - OPPONENT_GOAL))


#: below this puck speed (m/s) after the hit, a touch is no shot and earns no aim
SHOT_SPEED_MIN = 0.1
SHOT_AIM_REWARD = 100.0


def shot_aim_ratio(puck: np.ndarray, velocity: np.ndarray) -> float:
    """min(1, alpha / epsilon) of a puck at ``puck`` moving with ``velocity`` (world frame, xy); see ``shot_aim``."""
    speed = float(np.linalg.norm(velocity))
    if speed < SHOT_SPEED_MIN:
        return 0.0
    to_goal = OPPONENT_GOAL - puck
    distance = float(np.linalg.norm(to_goal))
    mouth = TABLE.goal_half_width - PUCK.radius
    alpha = math.atan2(mouth, max(distance, 1e-9))
    cos_error = float(velocity @ to_goal) / (speed * max(distance, 1e-9))
    error = math.acos(min(1.0, max(-1.0, cos_error)))
    return 1.0 if error <= alpha else alpha / error


def shot_aim(c: StepContext) -> float:
    return SHOT_AIM_REWARD * shot_aim_ratio(c.puck, c.puck_velocity) if c.shot else 0.0


def counter_conceded(c: StepContext) -> float:
    return -100.0 if c.conceded else 0.0


def ee_progress(c: StepContext) -> float:
    if c.hit_before:
        return 0.0
    u = _unit(c.puck - c.ee_start)
    return float((c.ee - c.ee_prev) @ u) / (EE_SPEED_MAX * c.dt)


def puck_progress(c: StepContext) -> float:
    if not c.hit_before or c.puck_at_hit is None:
        return 0.0
    u = _unit(OPPONENT_GOAL - c.puck_at_hit)
    return float((c.puck - c.puck_prev) @ u) / (EE_SPEED_MAX * c.dt)


def ee_speed(c: StepContext) -> float:
    return float(np.linalg.norm(c.ee_velocity)) / EE_SPEED_MAX


def goal(c: StepContext) -> float:
    return GOAL_REWARD if c.scored else 0.0


def prepare_outcome(c: StepContext) -> float:
    return GOAL_REWARD if (c.last_step and c.success) else 0.0


def constraint(c: StepContext) -> float:
    return -float(sum(KIND_POINTS[k] for k in c.violated))


FEATURES: dict[str, Callable[[StepContext], float]] = {
    f.__name__: f for f in (ee_puck_distance, strike_point_distance, defend_hit, defend_stop, defend_conceded,
                            counter_hit, counter_goal, counter_miss, shot_aim, counter_conceded, ee_progress,
                            puck_progress, ee_speed, goal, prepare_outcome, constraint)
}


def normalise_weights(weights: Mapping[str, float], features: tuple[str, ...]) -> dict[str, float]:
    """Importance coefficients for ``features`` from raw weights: unnamed features get 0, then sum c^2 = 1.

    Raises ValueError for unknown names, non-finite or negative values, or all-zero weights.
    """
    unknown = sorted(set(weights) - set(features))
    if unknown:
        raise ValueError(f"unknown reward feature(s) {unknown}; this task has {list(features)}")
    raw = {}
    for name in features:
        value = weights.get(name, 0.0)
        try:
            v = float(value)
        except (TypeError, ValueError):
            raise ValueError(f"weight of {name!r} must be a number, got {value!r}") from None
        if not math.isfinite(v) or v < 0.0:
            raise ValueError(f"weight of {name!r} must be finite and >= 0, got {v}")
        raw[name] = v
    norm = math.sqrt(sum(v * v for v in raw.values()))
    if norm == 0.0:
        raise ValueError("at least one reward weight must be positive")
    return {k: v / norm for k, v in raw.items()}


def compute_features(context: StepContext, features: tuple[str, ...]) -> dict[str, float]:
    """The values of the named features for one step."""
    return {name: FEATURES[name](context) for name in features}


def weighted_reward(values: Mapping[str, float], coefficients: Mapping[str, float]) -> float:
    """Eq. 5.8: sum of feature value times importance coefficient."""
    return float(sum(values[k] * coefficients[k] for k in coefficients))
