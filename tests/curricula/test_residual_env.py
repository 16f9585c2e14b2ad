"""The residual training env (curricula.residual): SB3's env check, a zero-initialised SAC model
reproducing the baseline's own episodes bitwise, the residual acting only in its machine state, the export of a
residual model and its play in a version as in its training env, and the refusals."""

from __future__ import annotations

import functools
import math
import pickle

import gymnasium as gym
import numpy as np
import pytest
import torch
from stable_baselines3 import SAC
from stable_baselines3.common.env_checker import check_env
from stable_baselines3.common.vec_env import DummyVecEnv

from agent.hierarchical import ATACOM_OVERRIDES, baseline_params, build_agent
from agent.versions import AgentVersionError
from curricula.export import export_sac_actor
from curricula.residual import ResidualAction, make_residual_training_env, zero_init_actor
from curricula.wrappers import make_training_env
from policies.learned import CheckpointError, LearnedActor, read_checkpoint
from tests.policies.helpers import EVALUATION, TRAINING, agent_atacom_config


def _residual_env(machine_state: str | None = None, scale: float = 1.0) -> ResidualAction:
    """The hit task's training env (unscaled rewards) under the baseline's machine."""
    env = make_training_env("hit", {"robot": "iiwa14"}, dict(ATACOM_OVERRIDES))
    return ResidualAction(env, build_agent, baseline_params(), machine_state=machine_state, scale=scale)


def _tiny_sac(env: gym.Env, seed: int = 0) -> SAC:
    return SAC("MlpPolicy", env, policy_kwargs={"net_arch": [16, 16]}, buffer_size=10, learning_starts=0, seed=seed,
               device="cpu")


def _baseline_episode(seed: int) -> tuple[list[float], list[np.ndarray], bool]:
    """The baseline agent on the hit task env itself (its own controller): rewards, observations, success."""
    env = gym.make("AirHockey/Hit-v0", robot="iiwa14")
    env.reset(seed=seed)
    task = env.unwrapped
    agent = build_agent(task.env_info(), **baseline_params())
    rewards, observations = [], []
    while True:
        _, reward, terminated, truncated, info = env.step(agent.draw_action(task.last_raw_observation).reshape(-1))
        rewards.append(reward)
        observations.append(task.last_raw_observation.copy())
        if terminated or truncated:
            return rewards, observations, info["is_success"]


def _wrapped_episode(env: ResidualAction, policy, seed: int) -> tuple[list[float], list[np.ndarray], bool, list]:
    """One episode of ``policy`` (observation -> residual) in the residual env: rewards, the task's raw
    observations, success, and the residual_active flags."""
    observation, _ = env.reset(seed=seed)
    rewards, observations, active = [], [], []
    while True:
        observation, reward, terminated, truncated, info = env.step(policy(observation))
        rewards.append(reward)
        observations.append(env.unwrapped.last_raw_observation.copy())
        active.append(info["residual_active"])
        if terminated or truncated:
            return rewards, observations, info["is_success"], active


def test_the_residual_env_passes_the_env_checks():
    env = _residual_env()
    check_env(env)
    observation, _ = env.reset(seed=0)
    assert env.observation_space.shape == (32,) and observation.dtype == np.float32
    # the observation is the training env's, then the scripted action of the state
    assert np.array_equal(observation[-7:], env.scripted_action.astype(np.float32))
    assert np.abs(env.scripted_action).max() > 0.0


@pytest.mark.parametrize("seed", [0, 1])
def test_a_zero_initialised_sac_residual_plays_the_baseline_episode(seed):
    """A SAC model on the residual env with its mean layer zeroed: its deterministic action is exactly 0 and the
    episode is the baseline agent's own on the task env, bitwise (observations, rewards, success)."""
    env = _residual_env()
    model = _tiny_sac(env)
    zero_init_actor(model)
    actions = []

    def policy(observation: np.ndarray) -> np.ndarray:
        actions.append(model.predict(observation, deterministic=True)[0])
        return actions[-1]

    rewards, observations, success, active = _wrapped_episode(env, policy, seed)
    expected_rewards, expected_observations, expected_success = _baseline_episode(seed)
    assert not np.any(actions) and all(active)
    assert rewards == expected_rewards and sum(rewards) == sum(expected_rewards)
    np.testing.assert_array_equal(np.array(observations), np.array(expected_observations))
    assert success == expected_success is True
    # the spread around the zero mean is SAC's exploration: a sampled action is not zero
    assert np.abs(model.predict(env.reset(seed=seed)[0], deterministic=False)[0]).min() > 0.0


def test_the_residual_acts_only_in_its_machine_state():
    """machine_state defend (never entered in these hit episodes): a constant residual is ignored and the episode
    is the baseline's; machine_state hit: the residual acts in exactly the hit steps and changes the episode."""
    def push(observation: np.ndarray) -> np.ndarray:
        return np.full(7, 0.7, dtype=np.float32)

    expected_rewards, expected_observations, _ = _baseline_episode(2)
    rewards, observations, _, active = _wrapped_episode(_residual_env("defend"), push, 2)
    assert not any(active) and rewards == expected_rewards
    np.testing.assert_array_equal(np.array(observations), np.array(expected_observations))
    env = _residual_env("hit")
    rewards, observations, _, active = _wrapped_episode(env, push, 2)
    assert active == [state == "hit" for state in env.agent.trace[:len(active)]]
    assert any(active) and not all(active)
    assert not np.array_equal(observations[1], expected_observations[1])


def test_the_scale_multiplies_the_residual_and_the_action_is_clipped():
    """With scale 0.5 the env steps clip(a_scripted + 0.5 a): the arm moves as in an unscaled env given the
    residual that reaches the same clipped action, and otherwise than in an unscaled env given ``a``."""
    envs = [_residual_env(scale=0.5), _residual_env(), _residual_env()]
    for env in envs:
        env.reset(seed=3)
    scripted = envs[0].scripted_action.copy()
    residual = np.where(scripted >= 0.0, 1.0, -1.0).astype(np.float32)  # away from zero: |a_s| > 0.5 clips
    assert np.abs(scripted + 0.5 * residual).max() > 1.0
    envs[0].step(residual)
    envs[1].step(np.clip(scripted + 0.5 * residual, -1.0, 1.0) - scripted)
    envs[2].step(residual)
    scaled, same, unscaled = (env.unwrapped.last_raw_observation for env in envs)
    np.testing.assert_allclose(scaled, same, rtol=0, atol=1e-12)
    assert np.abs(scaled[6:13] - unscaled[6:13]).max() > 1e-6


def test_zero_init_actor_zeroes_the_mean_layer_and_sets_the_spread():
    model = _tiny_sac(_residual_env())
    before = {name: p.detach().clone() for name, p in model.actor.named_parameters()}
    zero_init_actor(model, initial_std=0.1)
    for name, p in model.actor.named_parameters():
        if name.startswith("mu.") or name == "log_std.weight":
            assert not torch.any(p), name
        elif name == "log_std.bias":
            assert torch.equal(p, torch.full_like(p, math.log(0.1))), name
        else:
            assert torch.equal(p, before[name]) and torch.any(p), name
    observation = torch.as_tensor(np.ones((1, model.observation_space.shape[0]), dtype=np.float32))
    mean, log_std, _ = model.actor.get_action_dist_params(observation)
    assert not torch.any(mean)
    np.testing.assert_allclose(log_std.exp().detach().numpy(), 0.1, rtol=1e-6)
    with pytest.raises(ValueError, match=r"initial_std must be in \(0, 1\]"):
        zero_init_actor(model, initial_std=0.0)
    with pytest.raises(TypeError, match="takes a stable_baselines3 SAC model, got str"):
        zero_init_actor("model")
    sde = SAC("MlpPolicy", _residual_env(), use_sde=True, policy_kwargs={"net_arch": [8]}, buffer_size=10,
              device="cpu")
    with pytest.raises(ValueError, match="without gSDE"):
        zero_init_actor(sde)


def test_the_wrapper_refuses_what_it_cannot_run():
    with pytest.raises(ValueError, match=r"scale must be a number in \(0, 2\.0\], got 0"):
        _residual_env(scale=0)
    with pytest.raises(ValueError, match=r"machine_state must be one of .* got 'attack'"):
        _residual_env("attack")
    env = make_training_env("hit", {"robot": "iiwa14"}, dict(ATACOM_OVERRIDES))
    with pytest.raises(ValueError, match="the agent's ATACOM config differs from the training env's"):
        ResidualAction(env, build_agent, {"atacom_config": {"ee_x_upper": 1.3}})
    with pytest.raises(RuntimeError, match="step before reset"):
        _residual_env().step(np.zeros(7, dtype=np.float32))


def test_a_residual_model_exports_as_a_residual_checkpoint(tmp_path):
    env = _residual_env()
    model = _tiny_sac(env, seed=5)
    path = export_sac_actor(model, tmp_path / "hit", "hit", "iiwa14", agent_atacom_config(), TRAINING, EVALUATION,
                            residual_scale=0.5)
    manifest, tensors = read_checkpoint(path)
    assert (manifest.kind, manifest.residual_scale, manifest.observation.size) == ("residual", 0.5, 32)
    actor = LearnedActor(manifest, tensors)
    observation, _ = env.reset(seed=0)
    observations = [observation]
    for _ in range(20):
        observations.append(env.step(model.predict(observations[-1], deterministic=True)[0])[0])
    expected, _ = model.predict(np.array(observations), deterministic=True)
    np.testing.assert_allclose(np.array([actor(o) for o in observations]), expected, rtol=0, atol=1e-6)
    with pytest.raises(CheckpointError, match=r"the learning layout of iiwa14 with the scripted action has shape "
                                              r"\(32,\)"):
        plain_model = _tiny_sac(make_training_env("hit", {"robot": "iiwa14"}, dict(ATACOM_OVERRIDES)))
        export_sac_actor(plain_model, tmp_path / "x", "hit", "iiwa14", agent_atacom_config(), TRAINING, EVALUATION,
                         residual_scale=0.5)


def test_an_exported_residual_plays_in_the_agent_as_in_its_training_env(tmp_path):
    """A random (nonzero) residual trained in the hit state, exported and played by the baseline's machine on the
    task env: the arm and puck follow the training env's episode to 1e-6 (numpy against torch float32 actors)
    through a re-entry into the hit state (step 69 of episode seed 2), until the strike's contact amplifies the
    rounding (step 240 here)."""
    env = _residual_env("hit", scale=0.2)
    model = _tiny_sac(env, seed=5)
    path = export_sac_actor(model, tmp_path / "hit", "hit", "iiwa14", agent_atacom_config(), TRAINING, EVALUATION,
                            residual_scale=0.2)
    _, trained, _, active = _wrapped_episode(env, lambda o: model.predict(o, deterministic=True)[0], 2)
    task_env = gym.make("AirHockey/Hit-v0", robot="iiwa14")
    task_env.reset(seed=2)
    task = task_env.unwrapped
    agent = build_agent(task.env_info(), learned={"hit": {"checkpoint": str(path), "done_rule": "scripted"}})
    played = []
    compared = 238  # the steps before the contact
    for _ in range(compared):
        task_env.step(agent.draw_action(task.last_raw_observation).reshape(-1))
        played.append(task.last_raw_observation.copy())
    entries = [k for k in range(1, compared) if active[k] and not active[k - 1]]
    assert entries, "the machine must enter the hit state again within the compared steps"
    assert agent.trace == ["hit" if a else "home" for a in active[:compared]]
    np.testing.assert_allclose(np.array(played), np.array(trained[:compared]), rtol=0, atol=1e-6)


def test_a_residual_run_builds_its_envs_from_picklable_arguments():
    """make_residual_training_env from a version name (what a SubprocVecEnv worker unpickles and calls): the
    baseline's machine in shadow, its scripted action after the training env's observation."""
    make = functools.partial(make_residual_training_env, "hit", {"robot": "iiwa14"}, dict(ATACOM_OVERRIDES), 1.0,
                             False, "baseline", "hit", 0.5)
    vec_env = DummyVecEnv([pickle.loads(pickle.dumps(make))] * 2)
    observations = vec_env.reset()
    env = vec_env.envs[0]
    assert isinstance(env, ResidualAction) and (env.machine_state, env.scale) == ("hit", 0.5)
    assert observations.shape == (2, 32)
    np.testing.assert_array_equal(observations[0, -7:], env.scripted_action.astype(np.float32))
    with pytest.raises(AgentVersionError, match="unknown agent version 'nobody'"):
        make_residual_training_env("hit", {"robot": "iiwa14"}, dict(ATACOM_OVERRIDES), 1.0, False, "nobody", None,
                                   1.0)
