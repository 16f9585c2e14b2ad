"""Warm start of a SAC skill from a scripted agent: demonstrations, behaviour cloning, and demonstrations in replay.

The issue allows it where SAC from scratch cannot reach a skill's goal within the budget, reported beside the
from-scratch curve. :func:`collect_demonstrations` plays an agent version (the baseline by default) on the skill's
own training env: each step the agent sees the task env's challenge observation
(``env.unwrapped.last_raw_observation``) and its ATACOM action is recorded and sent to the training env, whose
ATACOM wrapper integrates it into the same command the agent's controller sends (both controllers run the same
config from the same observed state; the agent's config must equal the run's). So each transition is one of the
training MDP: learning observation, ATACOM action, the training reward (the run's first reward stage, scaled).

:func:`behaviour_clone` fits the SAC actor to the recorded actions (the squared error of its deterministic action,
and a spread fitted around it: a clone that keeps SB3's initial spread would explore far off the demonstration).
Cloning alone drifts: the clone's small errors lead it to states the agent never showed. With ``policy``,
:func:`collect_demonstrations` lets the clone play and the agent label the states it reaches (DAgger, Ross et al.
2011), and the actor is fitted again on all labels. :func:`add_to_replay` puts the transitions into the replay
buffer, and :func:`pretrain_critics` fits the critics to them before SAC starts, so that its first actor updates
follow the clone's values rather than a random critic.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3.common.utils import polyak_update
from stable_baselines3.sac.policies import LOG_STD_MAX, LOG_STD_MIN

from control.atacom import AtacomController

#: recorded actions are kept this far inside the action box (the squashed Gaussian's log-likelihood is infinite at
#: +-1)
ACTION_MARGIN = 1e-3


@dataclass
class Demonstrations:
    """Transitions in a training env labelled by a scripted agent (arrays with one row per step): ``actions`` are
    the agent's, ``executed_actions`` what was played (the same when the agent played; the policy's in DAgger), so
    ``rewards`` and ``next_observations`` follow ``executed_actions``."""

    observations: np.ndarray
    actions: np.ndarray
    rewards: np.ndarray
    next_observations: np.ndarray
    dones: np.ndarray
    episodes: int
    successes: int
    executed_actions: np.ndarray

    @property
    def steps(self) -> int:
        return len(self.actions)

    @property
    def success_rate(self) -> float:
        return self.successes / self.episodes if self.episodes else 0.0


class ScriptedShadow:
    """A scripted agent acting in shadow on a training env (``curricula.wrappers.make_training_env``): each step
    its controller takes over the env's controller state, it acts on the task env's challenge observation
    (``last_raw_observation``), and :meth:`act` returns its ATACOM action, so the action means what it would mean
    there; the agent's own bookkeeping (puck filter, strategy, skills) follows the episode as observed. The warm
    start's labels and a residual's scripted action (``curricula.residual``) are both read this way.

    The agent, ``agent_factory(env_info, **agent_kwargs)``, must control the arm through an ``AtacomController`` in
    its ``ctrl`` attribute with the env's ATACOM config and keep the action it handed it in ``last_action`` (as the
    hierarchical agent does); with ``machine_state`` it must have a ``strategy.state``.
    """

    def __init__(self, env: gym.Env, agent_factory: Callable[..., Any], agent_kwargs: Mapping[str, Any],
                 machine_state: str | None = None) -> None:
        self.task = env.unwrapped
        self.controller: AtacomController = env.get_wrapper_attr("controller")
        agent = agent_factory(self.task.env_info(), **dict(agent_kwargs))
        agent_controller = getattr(agent, "ctrl", None)
        if not isinstance(agent_controller, AtacomController):
            raise ValueError(f"{type(agent).__name__} has no ATACOM controller ('ctrl'): it cannot act in shadow")
        if not hasattr(agent, "last_action"):
            raise ValueError(f"{type(agent).__name__} keeps no 'last_action': its ATACOM actions cannot be read")
        if agent_controller.cfg != self.controller.cfg:
            raise ValueError("the agent's ATACOM config differs from the training env's: its actions would mean other "
                             "commands there")
        if machine_state is not None and not hasattr(getattr(agent, "strategy", None), "state"):
            raise ValueError(f"{type(agent).__name__} has no strategy state: it cannot tell when it is in "
                             f"{machine_state!r}")
        self.agent, self.agent_controller, self.machine_state = agent, agent_controller, machine_state
        self._first_step = True

    def reset(self) -> None:
        """Start an episode (after the env's reset)."""
        self.agent.reset()
        self._first_step = True

    def act(self) -> tuple[np.ndarray, bool]:
        """The agent's ATACOM action on the env's current observation (clipped to [-1, 1]) and whether its machine
        is in ``machine_state`` (always True without one)."""
        if not self._first_step:
            # (the agent resets its controller on an episode's first observation, as the env's wrapper does)
            self.agent_controller.copy_state_from(self.controller)
        self._first_step = False
        self.agent.draw_action(self.task.last_raw_observation.copy())
        action = np.clip(np.asarray(self.agent.last_action, dtype=float), -1.0, 1.0)
        return action, self.machine_state is None or self.agent.strategy.state == self.machine_state


def collect_demonstrations(env: gym.Env, agent_factory: Callable[..., Any], agent_kwargs: Mapping[str, Any],
                           episodes: int, seed: int, policy: Callable[[np.ndarray], np.ndarray] | None = None,
                           machine_state: str | None = None) -> Demonstrations:
    """Play ``episodes`` episodes on the training env ``env`` (``curricula.wrappers.make_training_env``; seeded with
    ``seed``, then ``seed + 1``, ...) and record the ATACOM actions of the agent built by
    ``agent_factory(env_info, **agent_kwargs)`` in every state.

    Without ``policy`` the agent plays (demonstrations). With ``policy`` (learning observation -> ATACOM action)
    the policy plays and the agent only labels the states the policy visits (DAgger): each step the agent's
    controller takes over the training env's controller state before the agent acts, so its label means what it
    would mean there, and the agent's own bookkeeping (puck filter, skill state) follows the episode as observed.

    With ``machine_state`` the skill is one state of the agent's machine, as a version plays it: only the steps in
    which the agent's strategy is in that state are recorded (and, with ``policy``, played by the policy); the agent
    plays the others itself. Without it every step is the skill's. The agent acts as a :class:`ScriptedShadow`."""
    if not isinstance(episodes, int) or episodes < 1:
        raise ValueError(f"episodes must be a positive int, got {episodes!r}")
    shadow = ScriptedShadow(env, agent_factory, agent_kwargs, machine_state)
    obs_rows, label_rows, action_rows, reward_rows, next_rows, done_rows = [], [], [], [], [], []
    successes = 0
    for episode in range(episodes):
        obs, _ = env.reset(seed=seed + episode)
        shadow.reset()
        while True:
            scripted, skill_step = shadow.act()
            # float32, as the replay buffer keeps it (the agent's controller integrated the float64 value)
            label = scripted.astype(np.float32)
            action = label if policy is None or not skill_step else np.asarray(policy(obs), dtype=np.float32).reshape(
                label.shape)
            next_obs, reward, terminated, truncated, info = env.step(action)
            if skill_step:
                obs_rows.append(obs)
                label_rows.append(label)
                action_rows.append(action)
                reward_rows.append(reward)
                next_rows.append(next_obs)
                done_rows.append(terminated)  # a truncation is no terminal state (the value bootstraps on)
            obs = next_obs
            if terminated or truncated:
                successes += bool(info.get("is_success", False))
                break
    if not obs_rows:
        raise ValueError(f"the agent was never in the state {machine_state!r} in {episodes} episodes from seed {seed}")
    return Demonstrations(np.array(obs_rows, dtype=np.float32), np.array(label_rows, dtype=np.float32),
                          np.array(reward_rows, dtype=np.float32), np.array(next_rows, dtype=np.float32),
                          np.array(done_rows, dtype=bool), episodes, successes,
                          np.array(action_rows, dtype=np.float32))


def concatenate(parts: Sequence[Demonstrations]) -> Demonstrations:
    """One set of the transitions of several (in order)."""
    if not parts:
        raise ValueError("nothing to concatenate")
    return Demonstrations(*(np.concatenate([getattr(p, name) for p in parts]) for name in
                            ("observations", "actions", "rewards", "next_observations", "dones")),
                          sum(p.episodes for p in parts), sum(p.successes for p in parts),
                          np.concatenate([p.executed_actions for p in parts]))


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
    """Fit the SAC actor of ``model`` to the labelled actions (Adam); returns the mean loss of each epoch.

    The loss is the squared error of the deterministic action tanh(mu) plus the negative log-likelihood of the
    labels under the squashed Gaussian with mu and the hidden layers held fixed: the mean, which is what an
    evaluation and the exported skill play, fits the labels as a regression does, and the spread head only learns
    how far off it is (maximising the likelihood of mean and spread together fitted the mean worse:
    docs/training.md, "Warm start"). The model's actor must use SB3's default Gaussian head (no gSDE)."""
    if epochs < 1 or batch_size < 1 or not learning_rate > 0:
        raise ValueError(f"epochs and batch_size must be >= 1 and learning_rate > 0, got {epochs}, {batch_size}, "
                         f"{learning_rate}")
    actor = model.actor
    if actor.use_sde:
        raise ValueError("behaviour cloning needs an actor without gSDE (use_sde=False)")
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
            # SB3's Actor.get_action_dist_params, with the spread head fed detached features
            latent = actor.latent_pi(actor.extract_features(obs[idx], actor.features_extractor))
            mean = actor.mu(latent)
            log_std = torch.clamp(actor.log_std(latent.detach()), LOG_STD_MIN, LOG_STD_MAX)
            squared_error = ((torch.tanh(mean) - actions[idx]) ** 2).sum(dim=1).mean()
            spread = -actor.action_dist.proba_distribution(mean.detach(), log_std).log_prob(actions[idx]).mean()
            loss = squared_error + spread
            optimiser.zero_grad()
            loss.backward()
            optimiser.step()
            total += float(loss.detach()) * len(idx)
        losses.append(total / len(obs))
    actor.set_training_mode(False)
    return losses


def deterministic_policy(model: Any) -> Callable[[np.ndarray], np.ndarray]:
    """The model's deterministic action of one observation (what evaluations and exported skills play)."""
    def act(observation: np.ndarray) -> np.ndarray:
        return model.predict(observation, deterministic=True)[0]
    return act


def mean_absolute_error(model: Any, demos: Demonstrations) -> float:
    """Mean |tanh(mu) - label| of the actor on the labelled states."""
    with torch.no_grad():
        obs = torch.as_tensor(demos.observations, device=model.device)
        mean, _, _ = model.actor.get_action_dist_params(obs)
        return float((torch.tanh(mean).cpu() - torch.as_tensor(demos.actions)).abs().mean())


def pretrain_critics(model: Any, steps: int, batch_size: int) -> list[float]:
    """``steps`` gradient steps of the SAC critics alone on the model's replay buffer, the actor and the entropy
    coefficient held: the critics learn the value of the cloned policy before SAC's first actor update follows
    them (a random critic's gradient took a 0.80 clone to 0.29 success in 25k steps: docs/training.md, "Warm
    start"). The update is SAC's own critic update (soft Bellman target of the current actor, the clipped double Q,
    Polyak-averaged targets). Returns the critic loss every 100 steps."""
    if steps < 1 or batch_size < 1:
        raise ValueError(f"steps and batch_size must be >= 1, got {steps}, {batch_size}")
    if model.replay_buffer.size() < batch_size:
        raise ValueError(f"the replay buffer holds {model.replay_buffer.size()} transitions, fewer than one batch")
    ent_coef = float(torch.exp(model.log_ent_coef.detach())) if model.ent_coef_optimizer is not None \
        else float(model.ent_coef_tensor)
    critic, target = model.critic, model.critic_target
    losses = []
    model.policy.set_training_mode(True)
    for step in range(steps):
        batch = model.replay_buffer.sample(batch_size)
        with torch.no_grad():
            next_actions, next_log_prob = model.actor.action_log_prob(batch.next_observations)
            next_q = torch.min(torch.cat(target(batch.next_observations, next_actions), dim=1), dim=1,
                               keepdim=True).values - ent_coef * next_log_prob.reshape(-1, 1)
            target_q = batch.rewards + (1 - batch.dones) * model.gamma * next_q
        loss = 0.5 * sum(torch.nn.functional.mse_loss(q, target_q) for q in critic(batch.observations,
                                                                                   batch.actions))
        critic.optimizer.zero_grad()
        loss.backward()
        critic.optimizer.step()
        polyak_update(critic.parameters(), target.parameters(), model.tau)
        if step % 100 == 0:
            losses.append(float(loss.detach()))
    model.policy.set_training_mode(False)
    return losses


def add_to_replay(model: Any, demos: Demonstrations) -> None:
    """Add the transitions (with the actions that were played) to the model's replay buffer."""
    buffer = model.replay_buffer
    n_envs = buffer.n_envs
    for k in range(demos.steps):
        # the buffer stores n_envs transitions per add; the demonstrations fill each row with the same one
        buffer.add(np.repeat(demos.observations[k][None], n_envs, axis=0),
                   np.repeat(demos.next_observations[k][None], n_envs, axis=0),
                   np.repeat(demos.executed_actions[k][None], n_envs, axis=0),
                   np.full(n_envs, demos.rewards[k]), np.full(n_envs, demos.dones[k]),
                   [{} for _ in range(n_envs)])
