"""SAC whose actor is held near its starting action: for a residual that must not leave the script it improves on.

Plain SAC moves the actor along the critic's gradient from the first update, while the critic still knows nothing:
the defend and hit residuals, started exactly at the script (0.85 and 0.65 success), fell to 0.42 and 0.07 within
10k steps (docs/training.md, "Residual skills"). :class:`AnchoredSAC` changes the actor's update in two ways and
leaves the rest of SB3's SAC (critics, targets, entropy, replay, callbacks, saving) as it is:

- ``actor_delay``: the first ``actor_delay`` gradient steps update the critics only (the actor and the entropy
  coefficient wait), so the actor's first gradient comes from a critic fitted to the data of the starting policy;
- ``anchor_weight``: the actor loss adds ``anchor_weight * mean(tanh(mu(s))^2)``, the squared deterministic action
  (for a residual: its distance from the script), as TD3+BC (Fujimoto and Gu, 2021) adds the distance from the
  demonstrated action. The actor leaves the script only where the critic's gain outweighs it.

With ``actor_delay = 0`` and ``anchor_weight = 0`` the update is SB3's SAC update.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch
from stable_baselines3 import SAC
from stable_baselines3.common.utils import polyak_update
from torch.nn import functional


class AnchoredSAC(SAC):
    """SB3's SAC with a delayed, anchored actor (see the module docstring).

    Args:
        anchor_weight: weight (>= 0) of the mean squared deterministic action ``tanh(mu(s))`` in the actor loss, in
            the units of the critic's values (the training reward after ``reward_scale``). 0: plain SAC.
        actor_delay: gradient steps (>= 0) at the start of training that update only the critics; counted from the
            first update of the run, so a resumed run does not wait again.
        *args, **kwargs: SB3's ``SAC`` arguments.
    """

    def __init__(self, *args: Any, anchor_weight: float = 0.0, actor_delay: int = 0, **kwargs: Any) -> None:
        if not (isinstance(anchor_weight, (int, float)) and not isinstance(anchor_weight, bool)
                and np.isfinite(anchor_weight) and anchor_weight >= 0.0):
            raise ValueError(f"anchor_weight must be a finite number >= 0, got {anchor_weight!r}")
        if isinstance(actor_delay, bool) or not isinstance(actor_delay, int) or actor_delay < 0:
            raise ValueError(f"actor_delay must be an integer >= 0, got {actor_delay!r}")
        self.anchor_weight = float(anchor_weight)
        self.actor_delay = actor_delay
        super().__init__(*args, **kwargs)

    def train(self, gradient_steps: int, batch_size: int = 64) -> None:
        self.policy.set_training_mode(True)
        optimizers = [self.actor.optimizer, self.critic.optimizer]
        if self.ent_coef_optimizer is not None:
            optimizers.append(self.ent_coef_optimizer)
        self._update_learning_rate(optimizers)

        critic_losses: list[float] = []
        actor_losses: list[float] = []
        anchor_losses: list[float] = []
        ent_coefs: list[float] = []
        ent_coef_losses: list[float] = []
        for gradient_step in range(gradient_steps):
            actor_learns = self._n_updates + gradient_step >= self.actor_delay
            batch = self.replay_buffer.sample(batch_size, env=self._vec_normalize_env)  # type: ignore[union-attr]
            discounts = batch.discounts if batch.discounts is not None else self.gamma

            actions_pi, log_prob = self.actor.action_log_prob(batch.observations)
            log_prob = log_prob.reshape(-1, 1)
            if self.ent_coef_optimizer is not None and self.log_ent_coef is not None:
                ent_coef = torch.exp(self.log_ent_coef.detach())
                if actor_learns:
                    ent_coef_loss = -(self.log_ent_coef * (log_prob + self.target_entropy).detach()).mean()
                    self.ent_coef_optimizer.zero_grad()
                    ent_coef_loss.backward()
                    self.ent_coef_optimizer.step()
                    ent_coef_losses.append(ent_coef_loss.item())
            else:
                ent_coef = self.ent_coef_tensor
            ent_coefs.append(ent_coef.item())

            with torch.no_grad():
                next_actions, next_log_prob = self.actor.action_log_prob(batch.next_observations)
                next_q = torch.cat(self.critic_target(batch.next_observations, next_actions), dim=1)
                next_q = torch.min(next_q, dim=1, keepdim=True).values - ent_coef * next_log_prob.reshape(-1, 1)
                target_q = batch.rewards + (1 - batch.dones) * discounts * next_q
            current_q = self.critic(batch.observations, batch.actions)
            critic_loss = 0.5 * sum(functional.mse_loss(q, target_q) for q in current_q)
            self.critic.optimizer.zero_grad()
            critic_loss.backward()  # type: ignore[union-attr]
            self.critic.optimizer.step()
            critic_losses.append(float(critic_loss.item()))  # type: ignore[union-attr]

            if actor_learns:
                q_pi = torch.cat(self.critic(batch.observations, actions_pi), dim=1)
                actor_loss = (ent_coef * log_prob - torch.min(q_pi, dim=1, keepdim=True).values).mean()
                actor_losses.append(actor_loss.item())
                if self.anchor_weight > 0.0:
                    mean_actions = torch.tanh(self.actor.get_action_dist_params(batch.observations)[0])
                    anchor_loss = mean_actions.pow(2).sum(dim=1).mean()
                    anchor_losses.append(anchor_loss.item())
                    actor_loss = actor_loss + self.anchor_weight * anchor_loss
                self.actor.optimizer.zero_grad()
                actor_loss.backward()
                self.actor.optimizer.step()

            if gradient_step % self.target_update_interval == 0:
                polyak_update(self.critic.parameters(), self.critic_target.parameters(), self.tau)
                polyak_update(self.batch_norm_stats, self.batch_norm_stats_target, 1.0)

        self._n_updates += gradient_steps
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        self.logger.record("train/ent_coef", np.mean(ent_coefs))
        self.logger.record("train/critic_loss", np.mean(critic_losses))
        if actor_losses:
            self.logger.record("train/actor_loss", np.mean(actor_losses))
        if anchor_losses:
            self.logger.record("train/anchor_loss", np.mean(anchor_losses))
        if ent_coef_losses:
            self.logger.record("train/ent_coef_loss", np.mean(ent_coef_losses))
