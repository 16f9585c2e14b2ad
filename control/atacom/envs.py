"""The ATACOM action space of the task environments, as a Gymnasium ``ActionWrapper``.

A task env (``arena.tasks``) takes the raw order-3 joint command. Learners act in ATACOM's tangent space instead:
an action in [-1, 1]^m (m = :attr:`AtacomController.action_dim`) that the shared controller turns into a command
that keeps the arm inside its constraints. The wrapper lives on the control floor so that the world never imports
the controller::

    env = AtacomAction(gymnasium.make("AirHockey/Defend-v0", robot="iiwa14", observation="learning"))
    # or, the same: env = make_atacom_env("defend", robot="iiwa14")
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import gymnasium as gym
import numpy as np

from arena.tasks import TASK_NAMES
from arena.tasks.base import TaskEnv
from control.atacom import AtacomConfig, AtacomController, PostureAction, load_atacom_config


class AtacomAction(gym.ActionWrapper, gym.utils.RecordConstructorArgs):
    """Maps an ATACOM action in [-1, 1]^m to the task env's joint command through one :class:`AtacomController`.

    Args:
        env: a task env of ``arena.tasks`` (possibly wrapped), which takes the flattened order-3 command.
        atacom_config: the controller's config: ``None`` for the shipped defaults, a YAML path, an
            :class:`AtacomConfig`, or a mapping of overrides of the shipped defaults.
    """

    def __init__(self, env: gym.Env, atacom_config: AtacomConfig | str | Mapping[str, Any] | None = None) -> None:
        gym.utils.RecordConstructorArgs.__init__(self, atacom_config=atacom_config)
        gym.ActionWrapper.__init__(self, env)
        task = env.unwrapped
        if not isinstance(task, TaskEnv):
            raise TypeError(f"AtacomAction wraps an arena task env, got {type(task).__name__}")
        if isinstance(atacom_config, AtacomConfig):
            cfg = atacom_config
        elif isinstance(atacom_config, Mapping):
            cfg = load_atacom_config(None, **dict(atacom_config))
        else:
            cfg = load_atacom_config(atacom_config)
        self.task = task
        self.controller = AtacomController(task.robot, cfg)
        self.action_space = gym.spaces.Box(-1.0, 1.0, shape=(self.controller.action_dim,), dtype=np.float32)

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[Any, dict]:
        obs, info = self.env.reset(seed=seed, options=options)
        self.controller.reset(*self.task.joint_state())
        return obs, info

    def action(self, action: np.ndarray) -> np.ndarray:
        """The flattened [q; dq] command of one ATACOM step from the task's last observed joint state."""
        command = self.controller.step(np.asarray(action, dtype=float), *self.task.joint_state())
        return command.reshape(-1)


class CommandObservation(gym.ObservationWrapper, gym.utils.RecordConstructorArgs):
    """Appends the ATACOM controller's :meth:`~AtacomController.command_observation` to a flat observation.

    It wraps an :class:`AtacomAction` env (possibly wrapped) and reads its controller after each reset and step, so
    the vector describes the state the next action is projected at. A learned skill appends the same vector from
    the agent's controller (``policies.learned.LearnedSkill``).
    """

    def __init__(self, env: gym.Env) -> None:
        gym.utils.RecordConstructorArgs.__init__(self)
        gym.ObservationWrapper.__init__(self, env)
        self.controller: AtacomController = env.get_wrapper_attr("controller")
        space = env.observation_space
        if not isinstance(space, gym.spaces.Box) or len(space.shape) != 1:
            raise TypeError(f"CommandObservation extends a flat Box observation, got {space}")
        extra = self.controller.command_observation_size
        self.observation_space = gym.spaces.Box(np.concatenate([space.low, -np.ones(extra)]).astype(space.dtype),
                                                np.concatenate([space.high, np.ones(extra)]).astype(space.dtype),
                                                dtype=space.dtype)

    def observation(self, observation: np.ndarray) -> np.ndarray:
        return np.concatenate([observation, self.controller.command_observation()]).astype(
            self.observation_space.dtype)


def make_atacom_env(task: str, atacom_config: AtacomConfig | str | Mapping[str, Any] | None = None,
                    observe_command: bool = False, **task_kwargs: Any) -> gym.Env:
    """A task env (short name: ``hit``, ``defend``, ``prepare``, ``counter_attack``) in the ATACOM action space;
    with ``observe_command`` the observation ends with the controller's command observation
    (:class:`CommandObservation`). ``task_kwargs`` go to ``gymnasium.make`` (robot, observation, realism,
    reward_weights, task_ranges, ...)."""
    if task not in TASK_NAMES:
        raise ValueError(f"unknown task {task!r}; valid: {sorted(TASK_NAMES)}")
    env: gym.Env = AtacomAction(gym.make(TASK_NAMES[task], **task_kwargs), atacom_config)
    return CommandObservation(env) if observe_command else env


#: the fastest planar EE velocity an :class:`EeVelocityAction` asks for by default (m/s)
DEFAULT_EE_SPEED_MAX = 1.5


class EeVelocityAction(gym.ActionWrapper, gym.utils.RecordConstructorArgs):
    """A planar end-effector velocity action, mapped through the ATACOM controller of an :class:`AtacomAction` env.

    The action a in [-1, 1]^2 asks for the EE velocity ``speed_max * a`` (robot frame, m/s; its norm capped at
    ``speed_max``) at the table height; :meth:`AtacomController.project_ee_velocity` at the controller's command state
    turns it into the ATACOM action nearest to it, which the controller makes safe as every other action. The
    learner then controls two numbers with a direct meaning instead of a tangent-space coordinate whose meaning
    changes with the arm's posture (thesis §5.1.1, the end-effector-centric action, here inside the constraints).

    With ``posture`` (the ``ee_velocity_posture`` interface) the action is [a, p] in [-1, 1]^(2 + k): p moves the
    null-space posture target of ``posture.joints`` to q0 + ``posture.range`` * p
    (:meth:`AtacomController.ee_velocity_posture_action`), so the learner also chooses the redundant posture.
    """

    def __init__(self, env: gym.Env, speed_max: float = DEFAULT_EE_SPEED_MAX,
                 posture: PostureAction | None = None) -> None:
        gym.utils.RecordConstructorArgs.__init__(self, speed_max=speed_max, posture=posture)
        gym.ActionWrapper.__init__(self, env)
        if not speed_max > 0.0:
            raise ValueError(f"speed_max must be > 0, got {speed_max!r}")
        self.speed_max = float(speed_max)
        self.posture = posture
        self.controller: AtacomController = env.get_wrapper_attr("controller")
        if posture is not None and max(posture.joints) >= self.controller.n:
            raise ValueError(f"posture joints {list(posture.joints)} must be below the {self.controller.robot}'s "
                             f"{self.controller.n} joints")
        size = 2 if posture is None else 2 + posture.size
        self.action_space = gym.spaces.Box(-1.0, 1.0, shape=(size,), dtype=np.float32)

    def action(self, action: np.ndarray) -> np.ndarray:
        """The ATACOM action of the desired EE velocity ``speed_max * action`` (and posture target)."""
        if self.posture is None:
            return self.controller.ee_velocity_action(action, self.speed_max)
        return self.controller.ee_velocity_posture_action(action, self.speed_max, self.posture.joints,
                                                          self.posture.range)
