"""A learning-observation policy as a challenge-style agent: a policy in training (the training's evaluation
callback) or a skill checkpoint playing whole episodes (:func:`build_skill_agent`, a version's factory).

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

from agent.versions import resolve_path
from arena.specs import robot_spec
from control.atacom import AtacomConfig, AtacomController, PostureAction
from policies.learned import PLAIN, CheckpointError, LearnedActor, LearningObserver, read_checkpoint

#: a policy: learning observation -> ATACOM action in [-1, 1]^m (or a planar EE velocity in [-1, 1]^2, and with a
#: posture target [-1, 1]^(2 + k))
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
        ee_speed_max: the policy's action is a planar EE velocity up to this speed (m/s), mapped by the controller
            as the training env's ``EeVelocityAction`` maps it; None: the policy's action is the ATACOM action.
        puck_relative: the policy observes the puck relative to the EE (the task env's ``observe_puck_relative``).
        brake_after_contact: from the first step whose observation shows the puck touching the mallet (the learning
            observation's contact flag) to the episode's end, the arm brakes (the controller's action toward zero EE
            velocity) instead of asking the policy: how a skill trained on episodes that end at the hit
            (``episode.end_at_hit``) was judged, and a policy that never acted after a hit is not asked to.
        ee_posture: with ``ee_speed_max``, the policy's action also sets the null-space posture target of these
            joints (the ``ee_velocity_posture`` interface, ``AtacomController.ee_velocity_posture_action``).
    """

    def __init__(self, policy: PolicyFunction, robot: str, atacom_config: AtacomConfig,
                 weights: np.ndarray | None = None, observe_command: bool = False,
                 ee_speed_max: float | None = None, puck_relative: bool = False,
                 brake_after_contact: bool = False, ee_posture: PostureAction | None = None) -> None:
        if ee_posture is not None and ee_speed_max is None:
            raise ValueError("ee_posture is a part of the EE-velocity action: give ee_speed_max too")
        self.policy = policy
        self.brake_after_contact = brake_after_contact
        self.observe_command = observe_command
        self.ee_speed_max = ee_speed_max
        self.ee_posture = ee_posture
        self.observer = LearningObserver(robot, None if weights is None else list(weights), puck_relative)
        self.controller = AtacomController(robot, atacom_config)
        self.n = self.controller.n
        self._started = False
        self._braking = False

    def reset(self) -> None:
        self.observer.reset()
        self._started = False
        self._braking = False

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
        observation = self.observation(obs)
        if self.brake_after_contact and self.observer.layout.contact(observation):
            self._braking = True
        if self._braking:
            return self.controller.step(self.controller.brake_action(), q, dq)
        action = np.asarray(self.policy(observation), dtype=float).reshape(-1)
        if self.ee_posture is not None:
            action = self.controller.ee_velocity_posture_action(action, self.ee_speed_max, self.ee_posture.joints,
                                                                self.ee_posture.range)
        elif self.ee_speed_max is not None:
            action = self.controller.ee_velocity_action(action, self.ee_speed_max)
        return self.controller.step(action, q, dq)


def build_skill_agent(env_info: dict, checkpoint: str) -> PolicyAgent:
    """Agent factory (``agent.policy_agent:build_skill_agent``): the actor of a weights-only skill checkpoint
    (``policies.learned``; relative paths from the project root) playing whole episodes through its own controller
    with the checkpoint's ATACOM config, observing what it was trained on (weights, command observation). The
    robot of ``env_info`` must be the checkpoint's, and its kind plain: a residual corrects a state's scripted skill,
    which only the hierarchical agent runs (CheckpointError)."""
    manifest, tensors = read_checkpoint(resolve_path(checkpoint))
    if manifest.kind != PLAIN:
        raise CheckpointError(f"checkpoint {checkpoint} is a {manifest.kind} skill, which corrects a state's scripted "
                              "skill: a skill agent plays plain checkpoints only; play it as learned.<state> of "
                              "agent.hierarchical:build_agent with done_rule: scripted")
    n_joints = env_info["robot"]["n_joints"]
    if n_joints != robot_spec(manifest.robot).n_joints:
        raise ValueError(f"checkpoint {checkpoint} is made for the {manifest.robot}, the env's robot has {n_joints} "
                         "joints")
    observation = manifest.observation
    return PolicyAgent(LearnedActor(manifest, tensors), manifest.robot, manifest.atacom_config,
                       np.array(observation.weight_values) if observation.observe_weights else None,
                       observe_command=observation.command_size > 0, ee_speed_max=manifest.ee_speed_max,
                       puck_relative=observation.puck_relative, brake_after_contact=manifest.ends_at_hit,
                       ee_posture=manifest.ee_posture)


#: the defend skill trained from scratch (curricula/configs/scratch/defend.yaml; docs/training.md)
SCRATCH_DEFEND_CHECKPOINT = "policies/checkpoints/scratch/defend"


def scratch_defend_agent(env_info: dict) -> PolicyAgent:
    """Agent factory (``agent.policy_agent:scratch_defend_agent``): the iiwa14 defend skill trained from scratch,
    playing whole episodes::

        airhockey evaluate agent.policy_agent:scratch_defend_agent --task defend --episodes 1000 --workers 2
    """
    return build_skill_agent(env_info, SCRATCH_DEFEND_CHECKPOINT)


#: the planar 3-DoF warm-up hit trained from scratch (curricula/configs/scratch/hit_planar3.yaml)
PLANAR3_HIT_CHECKPOINT = "policies/checkpoints/scratch/hit_planar3"


def planar3_hit_agent(env_info: dict) -> PolicyAgent:
    """Agent factory (``agent.policy_agent:planar3_hit_agent``): the planar 3-DoF hit skill trained from scratch,
    playing whole episodes (the hierarchical agent is iiwa14-only)::

        airhockey evaluate agent.policy_agent:planar3_hit_agent --robot planar3 --task hit --episodes 1000
    """
    return build_skill_agent(env_info, PLANAR3_HIT_CHECKPOINT)
