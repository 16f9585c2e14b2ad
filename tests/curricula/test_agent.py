"""The evaluation agent builds, from the challenge observation, the learning observation the training env gives
(same state, same vector), and sends the command the training env's ATACOM wrapper sends for the same action."""

from __future__ import annotations

import gymnasium as gym
import numpy as np

import arena.tasks  # noqa: F401  (registers the task ids)
from control.atacom import load_atacom_config
from control.atacom.envs import make_atacom_env
from curricula.agent import PolicyAgent

STEPS = 40


def _actions(env: gym.Env) -> np.ndarray:
    return np.random.default_rng(4).uniform(-1.0, 1.0, size=(STEPS, env.action_space.shape[0]))


def test_learning_observation_matches_the_training_env():
    learning = make_atacom_env("defend", robot="iiwa14", observation="learning")
    challenge = make_atacom_env("defend", robot="iiwa14", observation="challenge")
    agent = PolicyAgent(lambda obs: np.zeros(7), "iiwa14", load_atacom_config())
    obs, _ = learning.reset(seed=11)
    challenge.reset(seed=11)
    agent.reset()
    for action in _actions(learning):
        mine = agent.observation(challenge.unwrapped.last_raw_observation)
        np.testing.assert_allclose(mine, obs, atol=1e-6)
        obs, *_ = learning.step(action)
        challenge.step(action)


def test_command_matches_the_atacom_wrapper():
    wrapped = make_atacom_env("defend", robot="iiwa14", observation="challenge")
    raw = gym.make("AirHockey/Defend-v0", robot="iiwa14", observation="challenge").unwrapped
    actions = _actions(wrapped)
    step = iter(range(STEPS))
    agent = PolicyAgent(lambda obs: actions[next(step)], "iiwa14", load_atacom_config())
    wrapped.reset(seed=2)
    raw.reset(seed=2)
    agent.reset()
    for action in actions:
        wrapped.step(action)
        raw.step(agent.draw_action(raw.last_raw_observation).reshape(-1))
        np.testing.assert_array_equal(raw.last_raw_observation, wrapped.unwrapped.last_raw_observation)


def test_command_observation_matches_the_training_env():
    """With observe_command the evaluation agent appends its own controller's command observation, and it equals
    the training env's (CommandObservation) step by step, the command state included."""
    learning = make_atacom_env("defend", observe_command=True, robot="iiwa14", observation="learning")
    raw = gym.make("AirHockey/Defend-v0", robot="iiwa14", observation="challenge").unwrapped
    actions = _actions(learning)
    seen: list[np.ndarray] = []

    def policy(obs: np.ndarray) -> np.ndarray:
        seen.append(obs)
        return actions[len(seen) - 1]

    agent = PolicyAgent(policy, "iiwa14", load_atacom_config(), observe_command=True)
    obs, _ = learning.reset(seed=5)
    raw.reset(seed=5)
    agent.reset()
    for k, action in enumerate(actions):
        raw.step(agent.draw_action(raw.last_raw_observation).reshape(-1))
        np.testing.assert_allclose(seen[k], obs, atol=1e-6)
        obs, *_ = learning.step(action)
    command = np.array([s[-21:] for s in seen])
    assert np.ptp(command[:, :7], axis=0).max() > 0.05  # the command state moved
