"""Training a residual skill (``policies.residual``) with SB3: the :class:`ResidualAction` env wrapper and
:func:`zero_init_actor`.

:class:`ResidualAction` runs a scripted agent's machine (the baseline version's, by the config) in shadow on a
training env, as the warm start's :func:`curricula.warmstart.collect_demonstrations` does: each step the agent's
controller takes over the env's controller state, the agent acts on the task env's challenge observation
(``last_raw_observation``) and its ATACOM action is the step's scripted action. The wrapper appends that action to
the observation (the layout a residual checkpoint records) and sends ``clip(a_scripted + scale * a, -1, 1)`` to the
env. With ``machine_state`` the residual acts only while the agent's strategy is in that state; the script plays the
other steps (``info["residual_active"]`` says which). The agent's bookkeeping (puck filter, strategy, skills)
follows the episode as observed.

The env's controller steps from the agent's controller as it was when the skill had acted (the agent's
``before_step`` hook): its command state and the projection the scripted skill left pending, which the controller
reuses for the step's action as a residual skill's agent does (``policies.residual``). So a zero residual sends the
agent's own commands (the episode is the one the agent plays on the task env itself), and a nonzero one is stepped
as it will be played.

:func:`zero_init_actor` zeroes the mean layer of a SAC actor: its deterministic action is tanh(0) = 0, so the model
starts playing exactly the script. SAC's actor is a squashed Gaussian: around the zero mean it still explores with
the spread of its log-std head.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3 import SAC

from agent.strategy import STATES
from agent.versions import resolve_participant
from arena.agents import load_factory
from control.atacom import AtacomController
from curricula.warmstart import ScriptedShadow
from curricula.wrappers import make_training_env
from policies.learned import DEFAULT_RESIDUAL_SCALE, MAX_RESIDUAL_SCALE


class ResidualAction(gym.Wrapper):
    """A training env whose actions are residuals on a scripted agent's actions (see the module docstring).

    Args:
        env: a training env (``curricula.wrappers.make_training_env``: an ATACOM action space with its
            ``controller``, a flat Box observation).
        agent_factory: builds the scripted agent, ``agent_factory(env_info, **agent_kwargs)``; it must control the
            arm through an ``AtacomController`` in ``ctrl`` with the env's ATACOM config, keep its last action in
            ``last_action`` and call ``before_step`` before its controller steps (the hierarchical agent does), and
            have a ``strategy.state`` with ``machine_state``.
        agent_kwargs: the agent's params (a version's ``params``).
        machine_state: the state in which the residual acts (None: every step).
        scale: the factor of the residual, in (0, 2] (the checkpoint's ``residual_scale``).
    """

    def __init__(self, env: gym.Env, agent_factory: Callable[..., Any], agent_kwargs: Mapping[str, Any],
                 machine_state: str | None = None, scale: float = DEFAULT_RESIDUAL_SCALE) -> None:
        super().__init__(env)
        if isinstance(scale, bool) or not isinstance(scale, int | float) or not 0.0 < scale <= MAX_RESIDUAL_SCALE:
            raise ValueError(f"scale must be a number in (0, {MAX_RESIDUAL_SCALE}], got {scale!r}")
        if machine_state is not None and machine_state not in STATES:
            raise ValueError(f"machine_state must be one of {STATES} or None, got {machine_state!r}")
        #: the scripted agent in shadow (curricula.warmstart.ScriptedShadow, as the warm start's labels)
        self.shadow = ScriptedShadow(env, agent_factory, agent_kwargs, machine_state)
        self.agent, self.controller = self.shadow.agent, self.shadow.controller
        if not hasattr(self.agent, "before_step"):
            raise ValueError(f"{type(self.agent).__name__} has no 'before_step' hook: the env cannot step from its "
                             "controller's state")
        #: the agent's controller after the skill acted, before it stepped (what the env's controller steps from)
        self._before_step = AtacomController(self.controller.robot, self.controller.cfg)
        self.agent.before_step = self._before_step.copy_state_from
        self.machine_state, self.scale = machine_state, float(scale)
        m = self.controller.action_dim
        action_space = env.action_space
        if (not isinstance(action_space, gym.spaces.Box) or action_space.shape != (m,)
                or not np.all(action_space.low == -1.0) or not np.all(action_space.high == 1.0)):
            raise TypeError(f"ResidualAction wraps an env in the ATACOM action space Box(-1, 1, ({m},)), got "
                            f"{action_space}")
        space = env.observation_space
        if not isinstance(space, gym.spaces.Box) or len(space.shape) != 1:
            raise TypeError(f"ResidualAction extends a flat Box observation, got {space}")
        self.observation_space = gym.spaces.Box(np.concatenate([space.low, -np.ones(m)]).astype(np.float32),
                                                np.concatenate([space.high, np.ones(m)]).astype(np.float32),
                                                dtype=np.float32)
        #: the scripted agent's action in the current state, clipped to [-1, 1] (the observation ends with it)
        self.scripted_action: np.ndarray | None = None
        #: whether the residual acts in the current state (the agent's machine is in ``machine_state``)
        self.residual_active = False

    def _observation(self, observation: np.ndarray) -> np.ndarray:
        return np.concatenate([np.asarray(observation, dtype=np.float32), self.scripted_action.astype(np.float32)])

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[np.ndarray, dict]:
        observation, info = self.env.reset(seed=seed, options=options)
        self.shadow.reset()
        self.scripted_action, self.residual_active = self.shadow.act()
        return self._observation(observation), info

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict]:
        if self.scripted_action is None:
            raise RuntimeError("ResidualAction.step before reset")
        residual = np.asarray(action, dtype=float).reshape(self.scripted_action.shape)
        active = self.residual_active
        sent = np.clip(self.scripted_action + self.scale * residual, -1.0, 1.0) if active else self.scripted_action
        self.controller.copy_state_from(self._before_step)
        observation, reward, terminated, truncated, info = self.env.step(sent)
        # the last observation gets its scripted action too: a truncated episode's value bootstraps from it
        self.scripted_action, self.residual_active = self.shadow.act()
        return self._observation(observation), reward, terminated, truncated, {**info, "residual_active": active}


def make_residual_training_env(task: str, env_kwargs: Mapping[str, Any] | None,
                               atacom_config: Mapping[str, Any] | str | None, reward_scale: float,
                               observe_command: bool, agent: str, machine_state: str | None,
                               scale: float) -> ResidualAction:
    """``ResidualAction(make_training_env(...))`` with the machine of the agent version ``agent`` (a registered name
    or a version file; its checkpoints verified) in shadow: one training copy of a residual run, built from
    picklable arguments (a ``SubprocVecEnv`` builds it in its worker)."""
    version = resolve_participant(agent)
    version.verify_checkpoints()
    env = make_training_env(task, env_kwargs, atacom_config, reward_scale, observe_command=observe_command)
    return ResidualAction(env, load_factory(version.factory), version.params, machine_state, scale)


def zero_init_actor(model: SAC, initial_std: float = 1.0) -> None:
    """Zero the weights and bias of the SAC actor's mean layer (in place): the deterministic action becomes
    tanh(0) = 0 for every observation, a residual of nothing; the hidden layers keep their initialisation, so the
    mean layer's gradient is not zero. The log-std head is set to ``initial_std`` in every state (weights zeroed,
    bias log(initial_std)), so SAC explores that far around the script: SB3's initial spread of about 1 is as wide
    as the action box and plays noise, not the script (docs/training.md, "Residual skills")."""
    if not 0.0 < initial_std <= 1.0:
        raise ValueError(f"initial_std must be in (0, 1], got {initial_std!r}")
    if not isinstance(model, SAC):
        raise TypeError(f"zero_init_actor takes a stable_baselines3 SAC model, got {type(model).__name__}")
    actor = model.actor
    if actor.use_sde:
        raise ValueError("zero_init_actor needs an actor without gSDE (use_sde=False), as the export does")
    with torch.no_grad():
        actor.mu.weight.zero_()
        actor.mu.bias.zero_()
        actor.log_std.weight.zero_()
        actor.log_std.bias.fill_(math.log(initial_std))
