"""The ATACOM action wrapper of the task envs: API conformance and the command it sends."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import arena.tasks  # noqa: F401  (registers the ids)
from control.atacom import AtacomController, load_atacom_config
from control.atacom.envs import AtacomAction, make_atacom_env

TASKS = ["hit", "defend", "prepare", "counter_attack"]


# the wrapper is what learners use, so it is what the checkers must see (gymnasium suggests checking env.unwrapped)
@pytest.mark.filterwarnings("ignore:.*is different from the unwrapped version:UserWarning")
@pytest.mark.parametrize("robot", ["iiwa14", "planar3"])
@pytest.mark.parametrize("task", TASKS)
def test_check_env_atacom(task, robot):
    env = make_atacom_env(task, robot=robot)
    gym_check_env(env, skip_render_check=True)
    sb3_check_env(env, warn=False)
    assert env.action_space.shape == (env.controller.action_dim,)
    assert np.all(env.action_space.low == -1.0) and np.all(env.action_space.high == 1.0)
    env.close()


def test_wrapper_sends_the_controllers_command():
    """One step through the wrapper equals a controller driven by hand from the same observed joint state."""
    env = make_atacom_env("defend")
    env.reset(seed=5)
    q, dq = env.task.joint_state()
    reference = AtacomController("iiwa14", load_atacom_config(None))
    reference.reset(q.copy(), dq.copy())
    action = np.linspace(-0.8, 0.8, env.action_space.shape[0])
    expected = reference.step(action, q.copy(), dq.copy())
    np.testing.assert_array_equal(env.action(action), expected.reshape(-1))


def test_overrides_and_bad_config():
    env = make_atacom_env("hit", atacom_config={"ee_x_upper": 1.4})
    assert env.controller.cfg.ee_x_upper == 1.4
    with pytest.raises(ValueError, match="nonsense"):
        make_atacom_env("hit", atacom_config={"nonsense": 1.0})
    with pytest.raises(TypeError, match="task env"):
        AtacomAction(gym.make("CartPole-v1"))
    with pytest.raises(ValueError, match="unknown task"):
        make_atacom_env("juggle")
