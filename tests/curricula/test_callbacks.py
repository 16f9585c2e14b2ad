"""The curriculum callback reaches every env copy of a VecEnv (DummyVecEnv and SubprocVecEnv) and its changes take
effect at each copy's next reset; updates follow the update grid and the phase boundaries."""

from __future__ import annotations

import functools

import pytest
from stable_baselines3 import SAC
from stable_baselines3.common.logger import configure
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

from arena.tasks.rewards import normalise_weights
from arena.tasks.tasks import DefendEnv
from curricula.callbacks import CurriculumCallback
from curricula.rewards import stage_weights
from curricula.schedule import Schedule
from curricula.wrappers import make_training_env

SCHEDULE = {"classes": {"easy": {"x": [0.7, 0.9], "speed": [1.0, 1.5]}, "hard": {}},
            "phases": [{"hold": "easy", "steps": 250, "reward_stage": 1},
                       {"move": ["easy", "hard"], "steps": 100, "reward_stage": 3}]}


def _callback(update_steps: int = 1000) -> CurriculumCallback:
    schedule = Schedule.from_mapping("defend", "iiwa14", SCHEDULE)
    return CurriculumCallback(schedule, DefendEnv.features, dict(DefendEnv.default_weights), 1.0, update_steps)


def _model(vec_env) -> SAC:
    model = SAC("MlpPolicy", vec_env, seed=0, device="cpu", learning_starts=10_000, buffer_size=1000,
                policy_kwargs={"net_arch": [8]})
    model.set_logger(configure(None, []))
    return model


def _check_every_copy(vec_env) -> None:
    callback = _callback()
    callback.init_callback(_model(vec_env))
    before = vec_env.env_method("curriculum_state")
    callback.on_training_start({}, {})
    # queued, not applied: the running episodes keep their ranges and weights
    assert vec_env.env_method("curriculum_state") == before
    assert all(s["ranges"]["x"] == (0.29, 0.65) for s in before)
    vec_env.reset()
    stage_1 = normalise_weights(stage_weights(DefendEnv.features, DefendEnv.default_weights, 1), DefendEnv.features)
    for state in vec_env.env_method("curriculum_state"):
        assert state["ranges"]["x"] == (0.7, 0.9) and state["ranges"]["speed"] == (1.0, 1.5)
        assert state["coefficients"] == stage_1
    vec_env.close()


def test_reaches_every_copy_of_a_dummy_vec_env_at_reset():
    _check_every_copy(DummyVecEnv([functools.partial(make_training_env, "defend", {"robot": "iiwa14"})] * 3))


def test_reaches_every_copy_of_a_subproc_vec_env_at_reset():
    _check_every_copy(SubprocVecEnv([functools.partial(make_training_env, "defend", {"robot": "iiwa14"})] * 2,
                                    start_method="fork"))  # fork: the copies start without importing again


def test_updates_on_the_grid_and_at_each_phase_boundary():
    vec_env = DummyVecEnv([functools.partial(make_training_env, "defend", {"robot": "iiwa14"})])
    model = _model(vec_env)
    callback = _callback(update_steps=40)
    callback.init_callback(model)
    applied = []
    for step in range(0, 400):
        model.num_timesteps = step
        if step == 0:
            callback.on_training_start({}, {})
        else:
            callback.on_step()
        if callback.applied_at == step:
            applied.append(step)
    # every 40 steps, and the phase boundaries 250 and 350 (the end of the move)
    assert applied == [0, 40, 80, 120, 160, 200, 240, 250, 280, 320, 350, 360]
    model.num_timesteps = 300
    point = callback.apply(300)
    assert point.phase == 1 and point.reward_stage == 3
    assert point.share == pytest.approx(0.5)
    assert point.ranges.x == pytest.approx((0.495, 0.775))
    vec_env.close()


def test_update_steps_must_be_positive():
    schedule = Schedule.from_mapping("defend", "iiwa14", SCHEDULE)
    with pytest.raises(ValueError, match="update_steps must be >= 1"):
        CurriculumCallback(schedule, DefendEnv.features, dict(DefendEnv.default_weights), 1.0, 0)
