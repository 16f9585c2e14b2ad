"""The training env of a skill: a task env in the ATACOM action space (or a planar EE velocity mapped through it)
under a :class:`CurriculumWrapper`, with training episodes that may end at the first hit (:class:`JudgedHit`).

The task envs apply ``set_reward_weights`` at once and ``set_task_ranges`` at the next reset. A curriculum must
change neither in the middle of an episode (the episode's return would mix two rewards), so the wrapper holds the
*pending* ranges and weights and hands both to the task env in its own ``reset()``, before the task env draws the
initial state and builds the first observation: with ``observe_weights`` that observation already carries the
episode's weights.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import gymnasium as gym
from stable_baselines3.common.monitor import Monitor

from arena.tasks.base import TaskEnv
from arena.tasks.ranges import TaskRanges
from arena.tasks.rewards import normalise_weights
from control.atacom import PostureAction
from control.atacom.envs import EeVelocityAction, make_atacom_env
from curricula.opponents import version_opponents


class CurriculumWrapper(gym.Wrapper):
    """Applies curriculum changes (initial-state ranges, reward weights) at the next reset, never mid-episode."""

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        task = env.unwrapped
        if not isinstance(task, TaskEnv):
            raise TypeError(f"CurriculumWrapper wraps an arena task env, got {type(task).__name__}")
        self.task = task
        self._pending_ranges: TaskRanges | None = None
        self._pending_weights: dict[str, float] | None = None

    def set_curriculum(self, ranges: Mapping[str, Any] | TaskRanges | None = None,
                       weights: Mapping[str, float] | None = None) -> None:
        """Queue new ranges (a :class:`TaskRanges` or its ``as_dict()``) and/or raw reward weights for the next
        reset. Both are validated now (a bad value raises ValueError here, not at the reset) and replace any
        change queued before."""
        if ranges is not None:
            changes = ranges.as_dict() if isinstance(ranges, TaskRanges) else dict(ranges)
            self._pending_ranges = self.task.ranges.with_changes(**changes)
        if weights is not None:
            normalise_weights(weights, self.task.features)
            self._pending_weights = dict(weights)

    def curriculum_state(self) -> dict[str, Any]:
        """What the current episode runs with: its ranges and its normalised reward coefficients."""
        return {"ranges": self.task.ranges.as_dict(), "coefficients": dict(self.task.coefficients)}

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[Any, dict]:
        if self._pending_ranges is not None:
            self.task.set_task_ranges(**self._pending_ranges.as_dict())
            self._pending_ranges = None
        if self._pending_weights is not None:
            self.task.set_reward_weights(self._pending_weights)
            self._pending_weights = None
        return self.env.reset(seed=seed, options=options)


class ScaleReward(gym.RewardWrapper):
    """Multiplies the reward by a constant (the task rewards reach +-2000; SAC's entropy term and critic learn
    faster on rewards of order 1). It wraps the Monitor, so logged returns stay in the task's units."""

    def __init__(self, env: gym.Env, scale: float) -> None:
        super().__init__(env)
        if not scale > 0.0:
            raise ValueError(f"reward scale must be > 0, got {scale!r}")
        self.scale = float(scale)

    def reward(self, reward: float) -> float:
        return reward * self.scale


def make_training_env(task: str, env_kwargs: Mapping[str, Any] | None = None,
                      atacom_config: Mapping[str, Any] | str | None = None, reward_scale: float = 1.0,
                      monitor_file: str | None = None, observe_command: bool = False,
                      ee_speed_max: float | None = None, judge_steps: int | None = None,
                      ee_posture: PostureAction | None = None) -> gym.Env:
    """``ScaleReward(Monitor(CurriculumWrapper(AtacomAction(task env))))``: the env of one training copy (without
    ScaleReward when ``reward_scale`` is 1; with ``observe_command`` a ``CommandObservation`` around the
    ``AtacomAction``; with ``judge_steps`` a :class:`JudgedHit` above them, episodes ending at the first hit; with
    ``ee_speed_max`` the learner's action is a planar EE velocity up to that speed, an ``EeVelocityAction`` on top,
    and with ``ee_posture`` too the posture target of the ``ee_velocity_posture`` interface).

    ``env_kwargs`` go to the task env (robot, observation, realism, observe_weights, ...; ``opponents``: version
    names or files, a pool of frozen agents for robot 2, see :mod:`curricula.opponents`); the Monitor records the
    unscaled episode return, length and ``is_success``.
    """
    kwargs = dict(env_kwargs or {})
    kwargs.setdefault("observation", "learning")
    if kwargs.get("opponents") is not None:
        kwargs["opponents"] = version_opponents(kwargs["opponents"])
    env = make_atacom_env(task, atacom_config, observe_command, **kwargs)
    if judge_steps is not None:
        env = JudgedHit(env, judge_steps)
    if ee_posture is not None and ee_speed_max is None:
        raise ValueError("ee_posture is a part of the EE-velocity action: give ee_speed_max too")
    if ee_speed_max is not None:
        env = EeVelocityAction(env, ee_speed_max, ee_posture)
    monitor = Monitor(CurriculumWrapper(env), filename=monitor_file, info_keywords=("is_success",))
    return ScaleReward(monitor, reward_scale) if reward_scale != 1.0 else monitor


#: control steps a judged hit plays on after the hit at most (3 s: a shot at 0.8 m/s crosses the table)
DEFAULT_JUDGE_STEPS = 150


class JudgedHit(gym.Wrapper):
    """The thesis's episode design (§5.3.1): the learner's episode ends at its first hit, judged by what the hit does.

    On the step of the first hit the wrapped env plays on, the arm braking (the controller's action toward zero EE
    velocity), until the task ends or ``judge_steps`` steps have passed; that step returns the sum of the rewards of
    those steps (the puck's progress, a goal, a stop) and ends the learner's episode (terminated: what follows the
    hit no longer depends on the learner). ``is_success`` is the task's test at that point. The learner so meets only
    states before its hit, where its actions matter, and the hit's outcome reaches it at once instead of after a
    rollout of its own actions. It wraps an :class:`~control.atacom.envs.AtacomAction` env (possibly wrapped by a
    ``CommandObservation``), whose controller brakes the arm.
    """

    def __init__(self, env: gym.Env, judge_steps: int = DEFAULT_JUDGE_STEPS) -> None:
        super().__init__(env)
        if not isinstance(judge_steps, int) or judge_steps < 0:
            raise ValueError(f"judge_steps must be an integer >= 0, got {judge_steps!r}")
        self.judge_steps = judge_steps
        self.controller = env.get_wrapper_attr("controller")
        self.task = env.unwrapped

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict]:
        obs, reward, terminated, truncated, info = self.env.step(action)
        if not info.get("hit") or terminated or truncated:
            return obs, reward, terminated, truncated, info
        total, judged = float(reward), 0
        while not (terminated or truncated) and judged < self.judge_steps:
            obs, reward, terminated, truncated, info = self.env.step(self.controller.brake_action())
            total += float(reward)
            judged += 1
        info = dict(info)
        info["hit"] = True  # the learner's step was the hit
        info["judged_steps"] = judged
        if "is_success" not in info:
            info["is_success"] = info["success"] = self.task.success_now()
        return obs, total, True, False, info
