"""Warm start of a SAC skill from a scripted agent: demonstrations, behaviour cloning, and demonstrations in replay.

The issue allows it where SAC from scratch cannot reach a skill's goal within the budget, reported beside the
from-scratch curve. :func:`collect_demonstrations` plays an agent version (the baseline by default) on the skill's
own training env: each step the agent sees the task env's challenge observation
(``env.unwrapped.last_raw_observation``) and its ATACOM action is recorded and sent to the training env, whose
ATACOM wrapper integrates it into the same command the agent's controller sends (both controllers run the same
config from the same observed state; the agent's config must equal the run's). So each transition is one of the
training MDP: learning observation, ATACOM action, the training reward (the run's first reward stage, scaled).

:func:`behaviour_clone` fits the SAC actor to the recorded actions by maximising their likelihood under the squashed
Gaussian (mean and spread both learn: a clone that keeps SB3's initial spread would explore far off the
demonstration), and :func:`add_to_replay` puts the transitions into the replay buffer so that the critics learn
their values from the first update on.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
import torch

from control.atacom import AtacomController

#: recorded actions are kept this far inside the action box (the squashed Gaussian's log-likelihood is infinite at
#: +-1)
ACTION_MARGIN = 1e-3


@dataclass
class Demonstrations:
    """Transitions of a scripted agent in a training env (arrays with one row per step)."""

    observations: np.ndarray
    actions: np.ndarray
    rewards: np.ndarray
    next_observations: np.ndarray
    dones: np.ndarray
    episodes: int
    successes: int

    @property
    def steps(self) -> int:
        return len(self.actions)

    @property
    def success_rate(self) -> float:
        return self.successes / self.episodes if self.episodes else 0.0


def collect_demonstrations(env: gym.Env, agent_factory: Callable[..., Any], agent_kwargs: Mapping[str, Any],
                           episodes: int, seed: int) -> Demonstrations:
    """Play ``episodes`` episodes of the agent built by ``agent_factory(env_info, **agent_kwargs)`` on the training
    env ``env`` (``curricula.wrappers.make_training_env``; seeded with ``seed``, then ``seed + 1``, ...) and record
    its transitions. The agent must control the arm through an ``AtacomController`` in its ``ctrl`` attribute with
    the env's ATACOM config and keep the action it handed it in ``last_action`` (as the hierarchical agent does)."""
    if not isinstance(episodes, int) or episodes < 1:
        raise ValueError(f"episodes must be a positive int, got {episodes!r}")
    task = env.unwrapped
    controller = env.get_wrapper_attr("controller")
    agent = agent_factory(task.env_info(), **dict(agent_kwargs))
    agent_controller = getattr(agent, "ctrl", None)
    if not isinstance(agent_controller, AtacomController):
        raise ValueError(f"{type(agent).__name__} has no ATACOM controller ('ctrl'): its actions cannot be recorded")
    if not hasattr(agent, "last_action"):
        raise ValueError(f"{type(agent).__name__} keeps no 'last_action': its ATACOM actions cannot be recorded")
    if agent_controller.cfg != controller.cfg:
        raise ValueError("the agent's ATACOM config differs from the training env's: its actions would mean other "
                         "commands there")
    obs_rows, action_rows, reward_rows, next_rows, done_rows = [], [], [], [], []
    successes = 0
    for episode in range(episodes):
        obs, _ = env.reset(seed=seed + episode)
        agent.reset()
        while True:
            agent.draw_action(task.last_raw_observation.copy())
            # the env executes the float32 action the replay buffer keeps (the agent's own controller integrates
            # the float64 value, about 1e-8 away)
            action = np.clip(np.asarray(agent.last_action, dtype=float), -1.0, 1.0).astype(np.float32)
            next_obs, reward, terminated, truncated, info = env.step(action)
            obs_rows.append(obs)
            action_rows.append(action)
            reward_rows.append(reward)
            next_rows.append(next_obs)
            done_rows.append(terminated)  # a truncation is no terminal state (the value bootstraps on)
            obs = next_obs
            if terminated or truncated:
                successes += bool(info.get("is_success", False))
                break
    return Demonstrations(np.array(obs_rows, dtype=np.float32), np.array(action_rows, dtype=np.float32),
                          np.array(reward_rows, dtype=np.float32), np.array(next_rows, dtype=np.float32),
                          np.array(done_rows, dtype=bool), episodes, successes)


def demonstration_log_likelihood(model: Any, demos: Demonstrations) -> float:
    """Mean log-likelihood of the recorded actions under the model's current actor."""
    actor = model.actor
    with torch.no_grad():
        obs = torch.as_tensor(demos.observations, device=model.device)
        actions = torch.as_tensor(np.clip(demos.actions, -1 + ACTION_MARGIN, 1 - ACTION_MARGIN), device=model.device)
        mean, log_std, _ = actor.get_action_dist_params(obs)
        return float(actor.action_dist.proba_distribution(mean, log_std).log_prob(actions).mean())


def behaviour_clone(model: Any, demos: Demonstrations, epochs: int, batch_size: int, learning_rate: float,
                    seed: int) -> list[float]:
    """Fit the SAC actor of ``model`` to the demonstrations (maximum likelihood, Adam); returns the mean negative
    log-likelihood of each epoch."""
    if epochs < 1 or batch_size < 1 or not learning_rate > 0:
        raise ValueError(f"epochs and batch_size must be >= 1 and learning_rate > 0, got {epochs}, {batch_size}, "
                         f"{learning_rate}")
    actor = model.actor
    optimiser = torch.optim.Adam(actor.parameters(), lr=learning_rate)
    obs = torch.as_tensor(demos.observations, device=model.device)
    actions = torch.as_tensor(np.clip(demos.actions, -1 + ACTION_MARGIN, 1 - ACTION_MARGIN), device=model.device)
    generator = torch.Generator().manual_seed(seed)
    losses = []
    actor.set_training_mode(True)
    for _ in range(epochs):
        order = torch.randperm(len(obs), generator=generator)
        total = 0.0
        for start in range(0, len(obs), batch_size):
            idx = order[start:start + batch_size]
            mean, log_std, _ = actor.get_action_dist_params(obs[idx])
            loss = -actor.action_dist.proba_distribution(mean, log_std).log_prob(actions[idx]).mean()
            optimiser.zero_grad()
            loss.backward()
            optimiser.step()
            total += float(loss.detach()) * len(idx)
        losses.append(total / len(obs))
    actor.set_training_mode(False)
    return losses


def add_to_replay(model: Any, demos: Demonstrations) -> None:
    """Add the demonstrations to the model's replay buffer (one env copy's transitions at a time)."""
    buffer = model.replay_buffer
    n_envs = buffer.n_envs
    for k in range(demos.steps):
        # the buffer stores n_envs transitions per add; the demonstrations fill each row with the same one
        buffer.add(np.repeat(demos.observations[k][None], n_envs, axis=0),
                   np.repeat(demos.next_observations[k][None], n_envs, axis=0),
                   np.repeat(demos.actions[k][None], n_envs, axis=0),
                   np.full(n_envs, demos.rewards[k]), np.full(n_envs, demos.dones[k]),
                   [{} for _ in range(n_envs)])
