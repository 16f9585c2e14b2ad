"""A policy in training as a challenge-style agent, for the evaluation callback.

:func:`arena.tasks.evaluation.evaluate` plays agents on the challenge observation and the raw joint command. The policy
acts on the learning observation in the ATACOM action space, so :class:`PolicyAgent` does what the training env's
wrappers do, from what a challenge agent sees: the learning observation from
:class:`policies.learned.LearningObserver` (the one mapping from the challenge observation that the shipped
``LearnedSkill`` uses too) and the ATACOM command from its own :class:`control.atacom.AtacomController`, reset on
the episode's first observation as the training env's wrapper resets its controller.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from control.atacom import AtacomConfig, AtacomController
from policies.learned import LearningObserver

#: a policy: learning observation -> ATACOM action in [-1, 1]^m
PolicyFunction = Callable[[np.ndarray], np.ndarray]


class PolicyAgent:
    """``reset()`` / ``draw_action(obs) -> (2, n)``: a learning-observation policy behind the challenge interface.

    Args:
        policy: maps the learning observation (float32) to an ATACOM action.
        robot: ``iiwa14`` or ``planar3``.
        atacom_config: the controller config the policy was trained with.
        weights: the importance coefficients appended to the observation when the policy was trained with
            ``observe_weights`` (None otherwise).
        observe_command: the policy was trained with ``observe_command``: its observation ends with this agent's
            controller's command observation, as the training env's ``CommandObservation`` appends its own.
    """

    def __init__(self, policy: PolicyFunction, robot: str, atacom_config: AtacomConfig,
                 weights: np.ndarray | None = None, observe_command: bool = False) -> None:
        self.policy = policy
        self.observe_command = observe_command
        self.observer = LearningObserver(robot, None if weights is None else list(weights))
        self.controller = AtacomController(robot, atacom_config)
        self.n = self.controller.n
        self._started = False

    def reset(self) -> None:
        self.observer.reset()
        self._started = False

    def observation(self, challenge_obs: np.ndarray) -> np.ndarray:
        """The policy's observation of this control step (call once per step: it advances the EE velocity)."""
        learning = self.observer.observe(challenge_obs)
        if not self.observe_command:
            return learning
        return np.concatenate([learning, self.controller.command_observation()])

    def draw_action(self, observation: np.ndarray) -> np.ndarray:
        obs = np.asarray(observation, dtype=float)
        q, dq = obs[6:6 + self.n], obs[6 + self.n:6 + 2 * self.n]
        if not self._started:
            self.controller.reset(q, dq)
            self._started = True
        action = np.asarray(self.policy(self.observation(obs)), dtype=float).reshape(-1)
        return self.controller.step(action, q, dq)
