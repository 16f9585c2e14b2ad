"""Gymnasium/SB3 API conformance, spaces and determinism of every task id."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

from arena.tasks.tasks import HitEnv

from .helpers import ROBOTS, TASK_IDS, hold, make


# The raw joint command is bounded by the joint limits on purpose (control.atacom.envs.AtacomAction gives the learners a
# normalised space), so gymnasium's advice to normalise the Box is expected here and only here.
@pytest.mark.filterwarnings("ignore:.*we recommend using a symmetric and normalized space:UserWarning")
@pytest.mark.parametrize("robot", ROBOTS)
@pytest.mark.parametrize("task_id", TASK_IDS)
def test_check_env_joint(task_id, robot):
    env = make(task_id, robot=robot)
    # the render check builds the env again through its spec for each declared render mode ("rgb_array")
    gym_check_env(env, skip_render_check=False)
    sb3_check_env(env, warn=False)
    env.close()


def test_rgb_array_render_shows_the_moving_scene():
    env = make("AirHockey/Defend-v0", render_mode="rgb_array", render_camera="top")
    assert env.metadata["render_fps"] == 50
    env.reset(seed=0, options={"initial_state": {"position": (0.5, 0.0), "velocity": (-2.0, 0.0, 0.0)}})
    first = env.render()
    assert first.shape == (360, 640, 3) and first.dtype == np.uint8
    for _ in range(10):
        env.step(hold(env))
    later = env.render()
    # the puck travelled 0.4 m: the frames differ where it was and where it is, and nearly nowhere else
    changed = np.abs(first.astype(int) - later.astype(int)).max(axis=2) > 30
    assert 0.0005 < changed.mean() < 0.05
    env.close()


def test_render_without_a_mode_gives_nothing_and_a_bad_mode_is_refused():
    assert make("AirHockey/Hit-v0", robot="planar3").render() is None
    with pytest.raises(ValueError, match="render_mode"):
        HitEnv(render_mode="ansi")
    with pytest.raises(ValueError, match="render_camera"):
        HitEnv(render_mode="rgb_array", render_camera="front")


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
