"""The ATACOM action wrapper of the task envs: API conformance and the command it sends."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import arena.tasks  # noqa: F401  (registers the ids)
from control.atacom import AtacomController, PostureAction, load_atacom_config
from control.atacom.envs import AtacomAction, EeVelocityAction, make_atacom_env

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


@pytest.mark.filterwarnings("ignore:.*is different from the unwrapped version:UserWarning")
def test_command_observation_ends_the_observation():
    """With observe_command the observation ends with the command state the next action is projected at: at reset the
    observed joints and no action, after a step the integrated command and the (unsmoothed) action."""
    env = make_atacom_env("defend", observe_command=True, robot="iiwa14", observation="learning")
    plain = make_atacom_env("defend", robot="iiwa14", observation="learning")
    gym_check_env(env, skip_render_check=True)
    controller = env.get_wrapper_attr("controller")
    n, m = 7, controller.action_dim
    assert env.observation_space.shape == (plain.observation_space.shape[0] + 2 * n + m,)
    obs, _ = env.reset(seed=3)
    inner, _ = plain.reset(seed=3)
    np.testing.assert_array_equal(obs[: len(inner)], inner)
    q, dq = env.unwrapped.joint_state()
    low, high = controller.spec.joint_pos_limit
    np.testing.assert_allclose(obs[len(inner):len(inner) + n], 2 * (q - low) / (high - low) - 1, atol=1e-6)
    np.testing.assert_allclose(obs[len(inner) + n:len(inner) + 2 * n], dq / controller.spec.joint_vel_limit[1],
                               atol=1e-6)
    np.testing.assert_array_equal(obs[-m:], np.zeros(m))
    action = np.linspace(-0.5, 0.5, m).astype(np.float32)
    command = controller.step(action, q, dq)  # what the wrapper's step will send (from the same state)
    controller.reset(q, dq)
    obs, *_ = env.step(action)
    assert controller.cfg.action_smoothing == 1.0
    np.testing.assert_allclose(obs[-m:], action, atol=1e-7)
    np.testing.assert_allclose(obs[len(inner):len(inner) + n], 2 * (command[0] - low) / (high - low) - 1, atol=1e-6)
    env.close()
    plain.close()


@pytest.mark.filterwarnings("ignore:.*is different from the unwrapped version:UserWarning")
@pytest.mark.parametrize("robot", ["iiwa14", "planar3"])
def test_check_env_ee_velocity(robot):
    env = EeVelocityAction(make_atacom_env("hit", robot=robot), speed_max=1.5)
    gym_check_env(env, skip_render_check=True)
    sb3_check_env(env, warn=False)
    assert env.action_space.shape == (2,)
    env.close()


@pytest.mark.parametrize("robot", ["iiwa14", "planar3"])
def test_ee_velocity_action_moves_the_mallet_the_way_it_asks(robot):
    """Asking for +x (toward the opponent) then +y moves the EE that way at about the asked speed, inside the
    constraints; the action is the controller's projection of that velocity at its command state."""
    env = EeVelocityAction(make_atacom_env("hit", robot=robot), speed_max=1.0)
    task = env.unwrapped
    env.reset(seed=1)
    start = task.world.ee_position(1, "world")[:2].copy()
    for _ in range(15):
        *_, info = env.step(np.array([0.5, 0.0]))
        assert info["penalty"]["points"] == 0.0
    moved = task.world.ee_position(1, "world")[:2] - start
    assert 0.1 < moved[0] < 0.5 * 15 * 0.02 + 0.01 and abs(moved[1]) < 0.3 * moved[0]
    middle = task.world.ee_position(1, "world")[:2].copy()
    for _ in range(15):
        env.step(np.array([0.0, 0.5]))
    assert task.world.ee_position(1, "world")[1] - middle[1] > 0.1
    reference = AtacomController(robot, env.controller.cfg)
    reference.copy_state_from(env.controller)
    q, dq = reference.command_state
    np.testing.assert_array_equal(env.action(np.array([0.3, -0.2])),
                                  reference.project_ee_velocity(q, dq, np.array([0.3, -0.2])))


def test_ee_velocity_caps_the_speed_and_takes_non_finite_actions_as_rest():
    env = EeVelocityAction(make_atacom_env("hit", robot="planar3"), speed_max=1.0)
    env.reset(seed=0)
    controller = env.controller
    q, dq = controller.command_state
    # the corner (1, 1) asks for |v| = 1, along the diagonal
    diagonal = np.array([1.0, 1.0]) / np.sqrt(2.0)
    np.testing.assert_array_equal(env.action(np.array([1.0, 1.0])), controller.project_ee_velocity(q, dq, diagonal))
    np.testing.assert_array_equal(env.action(np.array([3.0, 3.0])), controller.project_ee_velocity(q, dq, diagonal))
    rest = controller.project_ee_velocity(q, dq, np.zeros(2))
    np.testing.assert_array_equal(env.action(np.array([np.nan, 0.0])), rest)
    assert controller.warnings["nonfinite_action"] == 1
    with pytest.raises(ValueError, match="speed_max must be > 0"):
        EeVelocityAction(make_atacom_env("hit", robot="planar3"), speed_max=0.0)


@pytest.mark.filterwarnings("ignore:.*is different from the unwrapped version:UserWarning")
def test_check_env_ee_velocity_posture():
    env = EeVelocityAction(make_atacom_env("hit", robot="iiwa14"), speed_max=1.5, posture=PostureAction((1, 3, 5), 0.6))
    gym_check_env(env, skip_render_check=True)
    sb3_check_env(env, warn=False)
    assert env.action_space.shape == (5,)
    assert np.all(env.action_space.low == -1.0) and np.all(env.action_space.high == 1.0)
    env.close()
    with pytest.raises(ValueError, match=r"posture joints \[1, 3, 5\] must be below the planar3's 3 joints"):
        EeVelocityAction(make_atacom_env("hit", robot="planar3"), posture=PostureAction())
    for bad, message in [(((1, 1), 0.6), "distinct joint indices"), (((-1,), 0.6), "distinct joint indices"),
                         (((), 0.6), "distinct joint indices"), (((1,), 0.0), "finite number > 0"),
                         (((1,), float("nan")), "finite number > 0")]:
        with pytest.raises(ValueError, match=message):
            PostureAction(*bad)


def _posture_run(p: np.ndarray, steps: int = 60) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The iiwa14 hit env with the EE velocity 0 and the posture entries ``p`` on q2, q4, q6 (range 0.6) for
    ``steps`` steps: q at the start and the end, the EE's start and end (world x, y), no penalty on the way."""
    env = EeVelocityAction(make_atacom_env("hit", robot="iiwa14"), speed_max=1.5,
                           posture=PostureAction((1, 3, 5), 0.6))
    task = env.unwrapped
    env.reset(seed=0)
    q_start, ee_start = task.joint_state()[0].copy(), task.world.ee_position(1, "world")[:2].copy()
    for _ in range(steps):
        *_, info = env.step(np.array([0.0, 0.0, *p]))
        assert info["penalty"]["points"] == 0.0
    q_end, ee_end = task.joint_state()[0].copy(), task.world.ee_position(1, "world")[:2].copy()
    env.close()
    return q_start, q_end, ee_start, ee_end


def test_the_posture_entries_pull_the_chosen_joints_toward_q0_plus_the_offset():
    """With the EE velocity 0 the posture entries p = 1 pull q2, q4, q6 toward q0 + 0.6 through the EE's null
    space: each moves most of the way there, the posture error shrinks and the mallet stays where it was; with
    p = 0 (the target q0) the arm stays at q0."""
    chosen = [1, 3, 5]
    q_start, q_end, ee_start, ee_end = _posture_run(np.ones(3))
    q0 = AtacomController("iiwa14").spec.q0
    np.testing.assert_allclose(q_start, q0, atol=1e-3)
    target = q0.copy()
    target[chosen] += 0.6
    moved = q_end[chosen] - q_start[chosen]
    assert np.all(moved > 0.3), moved
    assert np.linalg.norm(q_end - target) < 0.4 * np.linalg.norm(q_start - target)
    assert np.linalg.norm(ee_end - ee_start) < 0.03
    q_start, q_end, *_ = _posture_run(np.zeros(3))
    assert np.abs(q_end - q_start).max() < 0.01


def test_the_posture_action_is_the_projection_toward_its_clipped_target_and_rests_when_non_finite():
    env = EeVelocityAction(make_atacom_env("hit", robot="iiwa14"), speed_max=1.0, posture=PostureAction((1, 3), 0.6))
    env.reset(seed=2)
    controller = env.controller
    q, dq = controller.command_state
    q0 = controller.spec.q0
    # the velocity as ee_velocity's (clipped, norm capped); p = -1 on q4 would pass its ATACOM bound: clipped to it
    target = q0.copy()
    target[1] += 0.6 * 0.5
    target[3] = controller.q_low[3]
    assert q0[3] - 0.6 < controller.q_low[3]
    diagonal = np.array([1.0, 1.0]) / np.sqrt(2.0)
    np.testing.assert_array_equal(env.action(np.array([3.0, 3.0, 0.5, -1.0])),
                                  controller.project_ee_velocity(q, dq, diagonal, posture=target))
    np.testing.assert_array_equal(env.action(np.array([1.0, 1.0, 0.5, -4.0])),
                                  controller.project_ee_velocity(q, dq, diagonal, posture=target))
    # p = 0 is the ee_velocity action
    np.testing.assert_array_equal(env.action(np.array([0.3, -0.2, 0.0, 0.0])),
                                  controller.ee_velocity_action(np.array([0.3, -0.2]), 1.0))
    # a non-finite entry anywhere: rest, toward q0
    rest = controller.project_ee_velocity(q, dq, np.zeros(2))
    assert not np.array_equal(rest, env.action(np.array([0.0, 0.0, 1.0, 1.0])))
    np.testing.assert_array_equal(env.action(np.array([0.5, 0.0, np.inf, 0.0])), rest)
    np.testing.assert_array_equal(env.action(np.array([np.nan, 0.0, 0.0, 0.0])), rest)
    assert controller.warnings["nonfinite_action"] == 2
    with pytest.raises(ValueError):
        env.action(np.zeros(3))  # the action has 2 + k entries


def test_the_puck_relative_block_is_the_puck_minus_the_ee_scaled():
    from arena.tasks.observations import RELATIVE_HALF

    plain = make_atacom_env("hit", robot="planar3", observation="learning")
    relative = make_atacom_env("hit", robot="planar3", observation="learning", observe_puck_relative=True)
    a, _ = plain.reset(seed=3)
    b, _ = relative.reset(seed=3)
    assert b.shape == (a.shape[0] + 2,)
    np.testing.assert_array_equal(b[:a.shape[0] - 1], a[:-1])  # the same entries before it, the flag last
    task = relative.unwrapped
    offset = task.last_raw_observation[0:2] - task.world.ee_position(1, "robot")[:2]
    np.testing.assert_allclose(b[-3:-1], np.clip(offset / RELATIVE_HALF, -1.0, 1.0), atol=1e-6)
    assert b[-1] == a[-1]
