"""Gymnasium/SB3 API conformance, spaces and determinism of every task id."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

from .helpers import ROBOTS, TASK_IDS, make


@pytest.mark.parametrize("robot", ROBOTS)
@pytest.mark.parametrize("task_id", TASK_IDS)
def test_check_env_joint(task_id, robot):
    env = make(task_id, robot=robot)
    gym_check_env(env, skip_render_check=True)
    sb3_check_env(env, warn=False)
    env.close()


@pytest.mark.parametrize("robot", ROBOTS)
def test_challenge_layout_matches_world(robot):
    env = make("AirHockey/Hit-v0", robot=robot, observation="challenge")
    obs, _ = env.reset(seed=3)
    n = env.robot_spec.n_joints
    expected = 23 if robot == "iiwa14" else 12  # iiwa hit has the opponent's EE
    assert obs.shape == (expected,) == env.observation_space.shape
    np.testing.assert_allclose(obs, env.world.true_observation(1))
    assert env.env_info()["joint_pos_ids"] == list(range(6, 6 + n))


def test_learning_layout_scaled():
    env = make("AirHockey/Defend-v0", observe_weights=True)
    obs, _ = env.reset(seed=1)
    n = env.robot_spec.n_joints
    assert obs.shape == (4 + 2 * n + 6 + len(env.features) + 1,)
    assert obs.dtype == np.float32 and np.all(np.abs(obs) <= 1.0)
    rng = np.random.default_rng(0)
    for _ in range(20):
        obs, *_ = env.step(rng.uniform(env.action_space.low, env.action_space.high).astype(np.float32))
        assert np.all(np.abs(obs) <= 1.0)


def _rollout(env, seed: int, steps: int = 40):
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    out = [obs]
    for _ in range(steps):
        a = rng.uniform(env.action_space.low, env.action_space.high).astype(np.float32)
        obs, r, term, trunc, info = env.step(a)
        out.append(np.append(obs, [r, term, trunc]))
        if term or trunc:
            break
    return np.concatenate(out)


@pytest.mark.parametrize("task_id,kwargs", [("AirHockey/Hit-v0", {}), ("AirHockey/Defend-v0", {"realism": "noisy"}),
                                            ("AirHockey/Prepare-v0", {"robot": "planar3"})])
def test_reset_seed_reproduces_episode(task_id, kwargs):
    env = make(task_id, **kwargs)
    a = _rollout(env, 11)
    b = _rollout(env, 11)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a[:10], _rollout(env, 12)[:10])


def test_registered_defaults():
    env = gym.make("AirHockey/Defend-v0")
    assert env.unwrapped.robot == "iiwa14" and env.unwrapped.observation_kind == "learning"
    assert env.action_space.shape == (14,)
    env.close()


def test_bad_kwargs():
    with pytest.raises(TypeError, match="action_interface"):
        make("AirHockey/Defend-v0", action_interface="atacom")
    with pytest.raises(ValueError, match="observation"):
        make("AirHockey/Defend-v0", observation="pixels")
    with pytest.raises(ValueError, match="robot kind"):
        make("AirHockey/Defend-v0", robot="ur5")
    env = make("AirHockey/Defend-v0")
    env.reset(seed=0)
    with pytest.raises(ValueError):
        env.step(np.zeros(3, dtype=np.float32))
