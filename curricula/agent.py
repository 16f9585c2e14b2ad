"""A policy in training as a challenge-style agent, for the evaluation callback.

:func:`arena.evaluation.evaluate` plays agents on the challenge observation and the raw joint command. The policy
acts on the learning observation in the ATACOM action space, so :class:`PolicyAgent` does what the training env's
wrappers do, from what a challenge agent sees: the learning observation (``LearningLayout.build``) with the EE from
forward kinematics of the observed q and its velocity as the finite difference of that EE over one control step
(zero on an episode's first step, as in the task env), and the ATACOM command from its own
:class:`control.atacom.AtacomController`. The task env's collision flag comes from MuJoCo's puck-mallet contact,
which an agent cannot see; the agent sets it while the puck centre is within puck radius + mallet radius + 5 mm of
the EE (xy).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from arena.kinematics import RobotModel
from arena.specs import CONTROL_DT, MALLET, PUCK, robot_spec
from arena.tasks.observations import LearningLayout
from control.atacom import AtacomConfig, AtacomController

#: slack beyond touching (m) within which the agent's collision flag is set
CONTACT_MARGIN = 0.005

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
    """

    def __init__(self, policy: PolicyFunction, robot: str, atacom_config: AtacomConfig,
                 weights: np.ndarray | None = None) -> None:
        self.policy = policy
        self.spec = robot_spec(robot)
        self.n = self.spec.n_joints
        self.weights = None if weights is None else np.asarray(weights, dtype=float)
        self.layout = LearningLayout(self.spec, 0 if self.weights is None else len(self.weights))
        self.kinematics = RobotModel(robot, gravity=False)
        self.controller = AtacomController(robot, atacom_config)
        self._ee_prev: np.ndarray | None = None

    def reset(self) -> None:
        self._ee_prev = None

    def observation(self, challenge_obs: np.ndarray) -> np.ndarray:
        """The learning observation of one challenge observation (advances the EE finite difference)."""
        obs = np.asarray(challenge_obs, dtype=float)
        q = obs[6:6 + self.n]
        ee = self.kinematics.ee_position(q)
        ee_velocity = np.zeros(3) if self._ee_prev is None else (ee - self._ee_prev) / CONTROL_DT
        self._ee_prev = ee
        contact = float(np.hypot(*(obs[0:2] - ee[:2]))) <= PUCK.radius + MALLET.radius + CONTACT_MARGIN
        return self.layout.build(obs, ee, ee_velocity, contact, self.weights)

    def draw_action(self, observation: np.ndarray) -> np.ndarray:
        obs = np.asarray(observation, dtype=float)
        first = self._ee_prev is None
        learning_obs = self.observation(obs)
        q, dq = obs[6:6 + self.n], obs[6 + self.n:6 + 2 * self.n]
        if first:
            self.controller.reset(q, dq)
        action = np.asarray(self.policy(learning_obs), dtype=float).reshape(-1)
        return self.controller.step(action, q, dq)
