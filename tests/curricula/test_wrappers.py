"""The curriculum wrapper: ranges and weights queued mid-episode take effect at the next reset, and with
observe_weights the first observation of the episode already carries them."""

from __future__ import annotations

import numpy as np
import pytest

from arena.tasks.rewards import normalise_weights
from arena.tasks.tasks import DefendEnv
from control.atacom.envs import make_atacom_env
from curricula.wrappers import CurriculumWrapper, JudgedHit, make_training_env

EASY = {"x": (0.7, 0.9), "speed": (1.0, 1.5), "angle": (-0.1, 0.1), "spin": (0.0, 0.0)}
STAGE_3 = {"ee_puck_distance": 1.0, "defend_hit": 1.0, "defend_stop": 1.0, "defend_conceded": 1.0, "constraint": 3.0}


def _curriculum(env):
    return env.get_wrapper_attr("set_curriculum"), env.get_wrapper_attr("curriculum_state")


def test_changes_wait_for_the_next_reset_and_the_first_observation_carries_the_weights():
    env = make_training_env("defend", {"robot": "iiwa14", "observe_weights": True})
    set_curriculum, state = _curriculum(env)
    n_weights = len(DefendEnv.features)
    obs, _ = env.reset(seed=3)
    before = state()
    env.action_space.seed(3)
    env.step(env.action_space.sample())
    set_curriculum(EASY, STAGE_3)
    obs, reward, *_ , info = env.step(env.action_space.sample())
    # mid-episode: the reward and the observed weights are still those of the episode's start
    assert state() == before
    old = np.array([before["coefficients"][k] for k in DefendEnv.features], dtype=np.float32)
    np.testing.assert_array_equal(obs[-1 - n_weights:-1], old)
    assert reward == pytest.approx(sum(info["reward_features"][k] * c for k, c in before["coefficients"].items()))
    obs, info = env.reset()
    after = state()
    new = normalise_weights(STAGE_3, DefendEnv.features)
    assert after["coefficients"] == new
    assert after["ranges"]["x"] == (0.7, 0.9) and after["ranges"]["speed"] == (1.0, 1.5)
    np.testing.assert_array_equal(obs[-1 - n_weights:-1],
                                  np.array([new[k] for k in DefendEnv.features], dtype=np.float32))
    x, y = info["initial_state"]["position"]
    assert 0.7 <= x <= 0.9
    env.close()


def test_bad_changes_are_refused_when_queued_and_leave_nothing_pending():
    env = make_training_env("defend", {"robot": "iiwa14"})
    set_curriculum, state = _curriculum(env)
    env.reset(seed=0)
    before = state()
    with pytest.raises(ValueError, match="inverted or empty"):
        set_curriculum({"x": (0.9, 0.7)})
    with pytest.raises(ValueError, match="unknown reward feature"):
        set_curriculum(None, {"goal": 1.0})
    env.reset()
    assert state() == before
    env.close()


def test_the_wrapper_needs_a_task_env():
    import gymnasium as gym

    with pytest.raises(TypeError, match="arena task env"):
        CurriculumWrapper(gym.make("CartPole-v1"))


def _toward_puck(task) -> np.ndarray:
    d = task._puck - task.world.ee_position(1, "world")[:2]
    return d / np.linalg.norm(d)


def test_a_judged_hit_ends_the_episode_with_the_rewards_of_the_hit_and_what_follows():
    """Driving at the puck: the judged env's episode ends on the hit step, terminated, and its reward is the sum of
    the rewards the same env gives on that step and on the braking steps after it, played by hand; is_success is
    the task's test where the judging stopped."""
    kwargs = {"robot": "planar3"}
    judged = make_training_env("hit", kwargs, None, ee_speed_max=1.0, judge_steps=40)
    plain = make_training_env("hit", kwargs, None, ee_speed_max=1.0)
    judged.reset(seed=2)
    plain.reset(seed=2)
    steps = 0
    while True:
        steps += 1
        action = _toward_puck(judged.unwrapped)
        _, reward, terminated, truncated, info = judged.step(action)
        _, expected, plain_end, plain_truncated, plain_info = plain.step(action)
        if info["hit"]:
            break
        assert reward == expected and not (terminated or truncated)
    assert terminated and not truncated and plain_info["hit"]
    judged_steps = info["judged_steps"]
    assert 0 < judged_steps <= 40
    for _ in range(judged_steps):
        _, r, plain_end, plain_truncated, plain_info = plain.step(np.zeros(2))  # zero EE velocity: the brake
        expected += r
    assert reward == pytest.approx(expected, rel=1e-12)
    assert info["is_success"] == plain.unwrapped.success_now()
    if judged_steps < 40:  # the task ended while judged: the plain env ends on the same step
        assert plain_end or plain_truncated


def test_judged_steps_must_be_a_count():
    with pytest.raises(ValueError, match="judge_steps must be an integer >= 0"):
        JudgedHit(make_atacom_env("hit", robot="planar3"), judge_steps=-1)
