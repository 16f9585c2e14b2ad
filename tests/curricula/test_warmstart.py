"""Warm start: the scripted agent's recorded transitions belong to the training env's MDP (replayed open loop they
give the same rewards), cloning raises their likelihood, they land in the replay buffer, and in DAgger the agent
labels the states another policy visits as it would label them when playing itself."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from stable_baselines3 import SAC
from stable_baselines3.common.vec_env import DummyVecEnv

from agent.hierarchical import ATACOM_OVERRIDES, build_agent
from arena.agents import hold_agent
from curricula.warmstart import (
    add_to_replay,
    behaviour_clone,
    collect_demonstrations,
    concatenate,
    demonstration_log_likelihood,
    mean_absolute_error,
    pretrain_critics,
)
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
    losses = behaviour_clone(model, demos, epochs=20, batch_size=64, learning_rate=1e-3, seed=0)
    after = demonstration_log_likelihood(model, demos)
    assert len(losses) == 20 and losses[-1] < losses[0]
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


def test_dagger_labels_are_the_agents_actions_in_the_visited_states(demos):
    """A policy that replays the agent's own first episode visits the agent's states, so the labels must be the
    agent's actions there, step for step (the agent's controller follows the env's); a policy that does nothing
    gets labels that still defend while its own zero actions are what was played."""
    second_start = _reset_observation(7 + 1)
    first = next(k for k in range(1, demos.steps) if np.array_equal(demos.observations[k], second_start))
    replay = iter(demos.actions[:first])
    env = _env()
    visited = collect_demonstrations(env, build_agent, {}, episodes=1, seed=7, policy=lambda obs: next(replay))
    assert visited.steps == first
    np.testing.assert_array_equal(visited.actions, demos.actions[:first])
    np.testing.assert_array_equal(visited.executed_actions, demos.actions[:first])
    idle = collect_demonstrations(env, build_agent, {}, episodes=1, seed=7, policy=lambda obs: np.zeros(7))
    env.close()
    assert not idle.executed_actions.any()
    assert np.abs(idle.actions).max() > 0.1
    both = concatenate([visited, idle])
    assert both.steps == visited.steps + idle.steps and both.episodes == 2
    np.testing.assert_array_equal(both.executed_actions[visited.steps:], idle.executed_actions)


def _reset_observation(seed: int) -> np.ndarray:
    env = _env()
    obs, _ = env.reset(seed=seed)
    env.close()
    return obs


def test_the_clone_fits_the_labels(demos):
    """The cloning loss fits the deterministic action: its error falls well below the labels' own size."""
    model = SAC("MlpPolicy", DummyVecEnv([_env]), seed=0, device="cpu", buffer_size=10_000,
                policy_kwargs={"net_arch": [64, 64]})
    before = mean_absolute_error(model, demos)
    behaviour_clone(model, demos, epochs=200, batch_size=64, learning_rate=1e-3, seed=0)
    after = mean_absolute_error(model, demos)
    assert after < 0.5 * before
    assert after < 0.5 * float(np.abs(demos.actions).mean())
    model.get_env().close()


def test_critic_pretraining_fits_the_critics_and_leaves_the_actor(demos):
    model = SAC("MlpPolicy", DummyVecEnv([_env]), seed=0, device="cpu", buffer_size=10_000,
                policy_kwargs={"net_arch": [32, 32]})
    add_to_replay(model, demos)
    actor_before = {k: v.clone() for k, v in model.actor.state_dict().items()}
    ent_before = float(model.log_ent_coef.detach())
    losses = pretrain_critics(model, steps=600, batch_size=64)
    assert len(losses) == 6 and losses[-1] < 0.5 * losses[0]
    for key, value in model.actor.state_dict().items():
        assert torch.equal(value, actor_before[key]), key
    assert float(model.log_ent_coef.detach()) == ent_before
    with pytest.raises(ValueError, match="fewer than one batch"):
        pretrain_critics(SAC("MlpPolicy", DummyVecEnv([_env]), device="cpu", buffer_size=100), 1, 64)
    model.get_env().close()


def test_a_machine_state_skill_gets_only_the_steps_of_its_state(demos):
    """With machine_state the recorded steps are those in which the agent's strategy is in that state (a subset of
    the whole-episode recording of the same episodes, in order); a state the agent never enters is an error."""
    env = _env()
    defend_only = collect_demonstrations(env, build_agent, {}, episodes=3, seed=7, machine_state="defend")
    assert 0 < defend_only.steps < demos.steps
    rows = {tuple(o) for o in demos.observations}
    assert all(tuple(o) in rows for o in defend_only.observations)
    with pytest.raises(ValueError, match="never in the state 'prepare' in 1 episodes from seed 7"):
        collect_demonstrations(env, build_agent, {}, episodes=1, seed=7, machine_state="prepare")
    env.close()
