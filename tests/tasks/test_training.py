"""End to end: a short SAC run on Defend, and the evaluation harness on a few defend episodes."""

from __future__ import annotations

import pytest

from arena.tasks.evaluation import draw_initial_states, evaluate, wilson_interval


@pytest.mark.slow
def test_sac_smoke_on_defend():
    from stable_baselines3 import SAC
    from stable_baselines3.common.monitor import Monitor

    from control.atacom.envs import make_atacom_env

    env = Monitor(make_atacom_env("defend"))
    model = SAC("MlpPolicy", env, learning_starts=500, batch_size=64, buffer_size=5000, train_freq=4,
                gradient_steps=1, policy_kwargs={"net_arch": [32, 32]}, seed=0, device="cpu", verbose=0)
    model.learn(total_timesteps=2000)
    assert model.num_timesteps == 2000 and len(env.get_episode_rewards()) > 0
    obs, _ = env.reset(seed=0)
    action, _ = model.predict(obs, deterministic=True)
    assert env.action_space.contains(action)


def test_evaluate_hold_agent_on_defend():
    result = evaluate("arena.tasks.evaluation:hold_agent", "defend", episodes=6, robot="iiwa14", seed=3, progress=False)
    # holding q0, the arm stops one of these six seeded pucks (deterministic physics, deterministic agent)
    assert result["episodes"] == 6 and result["success_rate"] == 1 / 6
    assert result["success_ci95"] == list(wilson_interval(1, 6))
    assert result["mean_episode_steps"] == pytest.approx(898 / 6, abs=1e-9)
    points = result["penalty_points"]
    assert all(points[k] == 0.0 for k in ("joint_pos", "joint_vel", "ee", "link"))
    # holding q0 costs nothing; only a scheduler hiccup over 20 ms on a loaded machine could charge time points
    if result["step_ms_max"] <= 20.0:
        assert points["total"] == 0.0
    assert points["total"] == points["computation_time"] and result["deployability"] == "deployable"
    assert 0.0 < result["step_ms_median"] <= result["step_ms_p99"] <= result["step_ms_max"]
    again = evaluate("arena.tasks.evaluation:hold_agent", "defend", episodes=6, robot="iiwa14", seed=3, progress=False)
    assert again["success_rate"] == result["success_rate"]


def test_evaluate_with_two_workers_matches_one():
    kw = dict(task="defend", episodes=12, robot="planar3", seed=5, progress=False)
    one = evaluate("arena.tasks.evaluation:hold_agent", workers=1, **kw)
    two = evaluate("arena.tasks.evaluation:hold_agent", workers=2, **kw)
    assert one["success_rate"] == two["success_rate"] == 1 / 12
    assert one["mean_episode_steps"] == two["mean_episode_steps"] == pytest.approx(1364 / 12, abs=1e-9)


def test_initial_states_depend_only_on_seed():
    a = draw_initial_states("defend", "iiwa14", 50, seed=7)
    assert a == draw_initial_states("defend", "iiwa14", 50, seed=7)
    assert a != draw_initial_states("defend", "iiwa14", 50, seed=8)


def test_evaluate_validation_and_wilson():
    with pytest.raises(ValueError, match="unknown task"):
        evaluate("arena.tasks.evaluation:hold_agent", "juggle", episodes=1)
    with pytest.raises(ValueError, match="module:function"):
        evaluate(lambda info: None, "defend", episodes=1, workers=2)
    with pytest.raises(ValueError, match="cannot load"):
        evaluate("arena.tasks.evaluation:nope", "defend", episodes=1)
    # known values (z = 1.96): 50 of 100; 1 of 6; none of 10 reaches z^2 / (n + z^2), all of 10 starts at n / (n + z^2)
    assert wilson_interval(50, 100) == pytest.approx((0.403832, 0.596168), abs=1e-6)
    assert wilson_interval(1, 6) == pytest.approx((0.030053, 0.563503), abs=1e-6)
    assert wilson_interval(0, 10) == pytest.approx((0.0, 0.277533), abs=1e-6)
    assert wilson_interval(10, 10) == pytest.approx((0.722467, 1.0), abs=1e-6)
    assert wilson_interval(0, 0) == (0.0, 1.0)  # no episodes: nothing is known
