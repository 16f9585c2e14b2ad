"""AnchoredSAC: with no delay and no anchor it is SB3's SAC update; the delay holds the actor; the anchor pulls the
deterministic action toward zero."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import torch
from stable_baselines3 import SAC

from curricula.anchored_sac import AnchoredSAC
from curricula.config import ConfigError, config_from_mapping


class Reach(gym.Env):
    """A one-step task whose reward grows with the action: the critic's gradient pushes the actor to +1."""

    observation_space = gym.spaces.Box(-1.0, 1.0, (3,), np.float32)
    action_space = gym.spaces.Box(-1.0, 1.0, (2,), np.float32)

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[np.ndarray, dict]:
        super().reset(seed=seed)
        return self.np_random.uniform(-1, 1, 3).astype(np.float32), {}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict]:
        return self.np_random.uniform(-1, 1, 3).astype(np.float32), float(np.sum(action)), True, False, {}


def _model(cls: type, **kwargs: object) -> SAC:
    return cls("MlpPolicy", Reach(), seed=3, learning_starts=64, batch_size=32, buffer_size=1000, device="cpu",
               policy_kwargs={"net_arch": [16]}, **kwargs)


def _mean_action(model: SAC) -> float:
    observations = torch.as_tensor(np.random.default_rng(0).uniform(-1, 1, (64, 3)), dtype=torch.float32)
    with torch.no_grad():
        return float(torch.tanh(model.actor.get_action_dist_params(observations)[0]).mean())


def test_without_delay_and_anchor_it_trains_exactly_as_sac():
    plain = _model(SAC).learn(300)
    anchored = _model(AnchoredSAC).learn(300)
    for (name, a), (_, b) in zip(plain.actor.state_dict().items(), anchored.actor.state_dict().items(), strict=True):
        assert torch.equal(a, b), name
    for (name, a), (_, b) in zip(plain.critic.state_dict().items(), anchored.critic.state_dict().items(), strict=True):
        assert torch.equal(a, b), name


def test_the_delay_holds_the_actor_and_the_entropy_while_the_critic_learns():
    model = _model(AnchoredSAC, actor_delay=10_000)
    actor = {k: v.clone() for k, v in model.actor.state_dict().items()}
    critic = {k: v.clone() for k, v in model.critic.state_dict().items()}
    log_ent = model.log_ent_coef.detach().clone()
    model.learn(300)
    assert all(torch.equal(actor[k], v) for k, v in model.actor.state_dict().items())
    assert not all(torch.equal(critic[k], v) for k, v in model.critic.state_dict().items())
    assert torch.equal(model.log_ent_coef.detach(), log_ent)


def test_the_anchor_keeps_the_action_near_zero_against_the_critic():
    free = _model(AnchoredSAC, ent_coef=0.01).learn(1500)
    anchored = _model(AnchoredSAC, ent_coef=0.01, anchor_weight=50.0).learn(1500)
    assert _mean_action(free) > 0.5
    assert abs(_mean_action(anchored)) < 0.5 * _mean_action(free)


def test_bad_arguments_are_refused():
    with pytest.raises(ValueError, match="anchor_weight must be a finite number >= 0, got -1"):
        _model(AnchoredSAC, anchor_weight=-1)
    with pytest.raises(ValueError, match="actor_delay must be an integer >= 0, got 1.5"):
        _model(AnchoredSAC, actor_delay=1.5)


def test_a_config_names_the_algorithm_and_its_own_arguments():
    base = {"skill": "defend", "total_steps": 100, "schedule": {"classes": {"hard": {}}, "phases": [
        {"hold": "hard", "steps": 100}]}}
    config = config_from_mapping({**base, "algorithm": "AnchoredSAC",
                                  "algorithm_kwargs": {"anchor_weight": 1.0, "actor_delay": 500}})
    assert config.algorithm_kwargs == {"anchor_weight": 1.0, "actor_delay": 500}
    with pytest.raises(ConfigError, match="unknown algorithm_kwargs key 'anchor_weight' for SAC"):
        config_from_mapping({**base, "algorithm_kwargs": {"anchor_weight": 1.0}})
    with pytest.raises(ConfigError, match="algorithm must be one of"):
        config_from_mapping({**base, "algorithm": "TD3"})
