"""Warm start: the scripted agent's recorded transitions belong to the training env's MDP (replayed open loop they
give the same rewards), cloning raises their likelihood, and they land in the replay buffer."""

from __future__ import annotations

import numpy as np
import pytest
from stable_baselines3 import SAC
from stable_baselines3.common.vec_env import DummyVecEnv

from agent.hierarchical import ATACOM_OVERRIDES, build_agent
from arena.agents import hold_agent
from curricula.warmstart import add_to_replay, behaviour_clone, collect_demonstrations, demonstration_log_likelihood
from curricula.wrappers import make_training_env

ENV_KWARGS = {"robot": "iiwa14"}


def _env():
    return make_training_env("defend", ENV_KWARGS, dict(ATACOM_OVERRIDES), reward_scale=0.001)


@pytest.fixture(scope="module")
def demos():
    env = _env()
    recorded = collect_demonstrations(env, build_agent, {}, episodes=3, seed=7)
    env.close()
    return recorded


def test_recorded_actions_replayed_give_the_same_transitions(demos):
    assert demos.episodes == 3 and demos.steps == len(demos.observations) == len(demos.rewards)
    assert np.all(np.abs(demos.actions) <= 1.0)
    env = _env()
    k = 0
    for episode in range(3):
        obs, _ = env.reset(seed=7 + episode)
        np.testing.assert_array_equal(obs, demos.observations[k])
        while True:
            obs, reward, terminated, truncated, _ = env.step(demos.actions[k])
            assert reward == pytest.approx(demos.rewards[k], abs=1e-6)
            np.testing.assert_array_equal(obs, demos.next_observations[k])
            assert terminated == demos.dones[k]
            k += 1
            if terminated or truncated:
                break
    assert k == demos.steps
    env.close()


def test_cloning_raises_the_likelihood_and_fills_the_replay(demos):
    model = SAC("MlpPolicy", DummyVecEnv([_env]), seed=0, device="cpu", buffer_size=10_000,
                policy_kwargs={"net_arch": [32, 32]})
    before = demonstration_log_likelihood(model, demos)
    losses = behaviour_clone(model, demos, epochs=5, batch_size=64, learning_rate=1e-3, seed=0)
    after = demonstration_log_likelihood(model, demos)
    assert len(losses) == 5 and losses[-1] < losses[0]
    assert after > before + 1.0
    add_to_replay(model, demos)
    assert model.replay_buffer.size() == demos.steps
    np.testing.assert_array_equal(model.replay_buffer.actions[: demos.steps, 0], demos.actions)
    model.get_env().close()


def test_an_agent_without_an_atacom_controller_or_with_another_config_is_refused():
    env = _env()
    with pytest.raises(ValueError, match="no ATACOM controller"):
        collect_demonstrations(env, hold_agent, {}, episodes=1, seed=0)
    env.close()
    default_env = make_training_env("defend", ENV_KWARGS)
    with pytest.raises(ValueError, match="ATACOM config differs"):
        collect_demonstrations(default_env, build_agent, {}, episodes=1, seed=0)
    default_env.close()
