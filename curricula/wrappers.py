"""The training env of a skill: a task env in the ATACOM action space under a :class:`CurriculumWrapper`.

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
from control.atacom.envs import make_atacom_env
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
                      monitor_file: str | None = None, observe_command: bool = False) -> gym.Env:
    """``ScaleReward(Monitor(CurriculumWrapper(AtacomAction(task env))))``: the env of one training copy (without
    ScaleReward when ``reward_scale`` is 1; with ``observe_command`` a ``CommandObservation`` around the
    ``AtacomAction``).

    ``env_kwargs`` go to the task env (robot, observation, realism, observe_weights, ...; ``opponents``: version
    names or files, a pool of frozen agents for robot 2, see :mod:`curricula.opponents`); the Monitor records the
    unscaled episode return, length and ``is_success``.
    """
    kwargs = dict(env_kwargs or {})
    kwargs.setdefault("observation", "learning")
    if kwargs.get("opponents") is not None:
        kwargs["opponents"] = version_opponents(kwargs["opponents"])
    env: gym.Env = CurriculumWrapper(make_atacom_env(task, atacom_config, observe_command, **kwargs))
    monitor = Monitor(env, filename=monitor_file, info_keywords=("is_success",))
    return ScaleReward(monitor, reward_scale) if reward_scale != 1.0 else monitor
