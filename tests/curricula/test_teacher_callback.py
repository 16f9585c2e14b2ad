"""The teacher callback on a real DummyVecEnv of two hit training envs: each episode's return goes to the theta it
ran with (read back from the coefficients its observations carried), only the copy whose episode ended gets a new
proposal, the rollout mode shares one; through ``train``: the records, and a resume that continues the teacher."""

from __future__ import annotations

import json

import numpy as np
import pytest
from stable_baselines3 import SAC
from stable_baselines3.common.callbacks import BaseCallback, CallbackList
from stable_baselines3.common.vec_env import DummyVecEnv

from arena.tasks.rewards import normalise_weights
from arena.tasks.tasks import HitEnv
from curricula.coefficients import CoefficientSpace
from curricula.config import config_from_mapping
from curricula.teacher_callback import TEACHER_LOG, TeacherCallback, read_teacher_log
from curricula.training import train
from curricula.wrappers import make_training_env

SPACE = CoefficientSpace(("ee_progress", "puck_progress", "ee_speed", "goal"))
#: observation slots of the five hit coefficients (before the contact flag)
WEIGHT_SLOTS = slice(-1 - len(HitEnv.features), -1)
#: short episodes: many of them end in a few hundred steps, at different steps in the two copies
HORIZON = 25


class ScriptedTeacher:
    """A teacher of distinct thetas in turn that records what it is told."""

    def __init__(self) -> None:
        self.proposed: list[np.ndarray] = []
        self.updates: list[tuple[tuple[float, ...], float, bool]] = []

    def propose(self) -> np.ndarray:
        k = len(self.proposed)
        theta = np.array([0.1 + 0.013 * k, 0.7, 1.4 - 0.011 * k]) % (np.pi / 2)
        self.proposed.append(theta)
        return theta.copy()

    def update(self, theta: np.ndarray, episode_return: float, success: bool) -> None:
        self.updates.append((tuple(float(t) for t in theta), episode_return, success))

    def state_dict(self) -> dict:
        return {"proposed": len(self.proposed)}

    def load_state_dict(self, state: dict) -> None:
        raise AssertionError("not restored in these tests")


class RecordingVecEnv(DummyVecEnv):
    """A DummyVecEnv that records every set_curriculum sent to it: (indices, weights)."""

    def __init__(self, fns: list) -> None:
        super().__init__(fns)
        self.sent: list[tuple[list[int] | None, dict | None]] = []

    def env_method(self, method_name: str, *args, indices=None, **kwargs):
        if method_name == "set_curriculum":
            self.sent.append((None if indices is None else list(indices), kwargs.get("weights")))
        return super().env_method(method_name, *args, indices=indices, **kwargs)


class EpisodeWatcher(BaseCallback):
    """After the teacher callback: per step the copies whose episode ended, the coefficients their last
    observation carried, their return, and how many set_curriculum calls had been sent by then."""

    def __init__(self) -> None:
        super().__init__()
        self.ends: list[tuple[int, int, np.ndarray, float]] = []
        self.sent_by_step: list[tuple[list[int], int]] = []

    def _on_step(self) -> bool:
        done = [i for i, d in enumerate(self.locals["dones"]) if d]
        for i in done:
            info = self.locals["infos"][i]
            self.ends.append((self.num_timesteps, i, info["terminal_observation"][WEIGHT_SLOTS],
                              float(info["episode"]["r"])))
        self.sent_by_step.append((done, len(self.training_env.sent)))
        return True


class CornerTeacher(ScriptedTeacher):
    """Proposes one feature alone, picked at random: consecutive proposals are often 90 degrees apart."""

    CORNERS = (np.zeros(3), np.array([np.pi / 2, 0.0, 0.0]), np.array([np.pi / 2, np.pi / 2, 0.0]),
               np.full(3, np.pi / 2))

    def __init__(self) -> None:
        super().__init__()
        self.rng = np.random.default_rng(0)

    def propose(self) -> np.ndarray:
        theta = self.CORNERS[self.rng.integers(len(self.CORNERS))].copy()
        self.proposed.append(theta)
        return theta.copy()


def _run(tmp_path, assign: str, steps: int, train_freq: int = 1, smoother=None, teacher=None
         ) -> tuple[ScriptedTeacher, TeacherCallback, EpisodeWatcher, RecordingVecEnv]:
    make = [lambda: make_training_env("hit", {"robot": "iiwa14", "observe_weights": True, "horizon": HORIZON})] * 2
    env = RecordingVecEnv(make)
    teacher = teacher or ScriptedTeacher()
    stage = {"constraint": 1.0}
    callback = TeacherCallback(teacher, SPACE, HitEnv.features, tmp_path / TEACHER_LOG, assign,
                               stage_weights=lambda step: stage, smoother=smoother)
    watcher = EpisodeWatcher()
    # SAC acts at random before learning_starts: the steps cost the envs only
    model = SAC("MlpPolicy", env, learning_starts=10_000, train_freq=train_freq, buffer_size=1000,
                policy_kwargs={"net_arch": [8]}, seed=3)
    model.learn(steps, callback=CallbackList([callback, watcher]))
    env.close()
    return teacher, callback, watcher, env


def _coefficients(theta: tuple[float, ...]) -> np.ndarray:
    raw = {**SPACE.coefficients(np.array(theta)), "constraint": 1.0}
    return np.array(list(normalise_weights(raw, HitEnv.features).values()))


def test_each_return_goes_to_the_theta_its_episode_ran_with(tmp_path):
    teacher, callback, watcher, env = _run(tmp_path, "episode", 300)
    assert len(watcher.ends) >= 10 and {i for _, i, _, _ in watcher.ends} == {0, 1}
    assert len(teacher.updates) == len(watcher.ends)
    for (theta, reported, success), (_, _, observed, episode_return) in zip(teacher.updates, watcher.ends,
                                                                            strict=True):
        assert reported == episode_return and success is False
        np.testing.assert_allclose(observed, _coefficients(theta), atol=1e-6)
    # every theta proposed at the start (two first episodes, two pending) or at an episode end; none twice
    ran = [theta for theta, _, _ in teacher.updates]
    assert len(set(ran)) == len(ran)
    rows = read_teacher_log(tmp_path / TEACHER_LOG)
    assert [(r["step"], r["copy"], r["return"]) for r in rows] == [(s, i, r) for s, i, _, r in watcher.ends]
    assert [tuple(r["theta"]) for r in rows] == ran
    assert all(abs(sum(c * c for c in r["coefficients"].values()) - 1.0) < 1e-9 for r in rows)
    assert all(set(r["features"]) == set(HitEnv.features) and r["length"] <= HORIZON for r in rows)
    assert callback.episodes == len(rows) and callback.proposals == len(teacher.proposed) == len(rows) + 4


def test_only_the_copy_whose_episode_ended_gets_a_new_proposal(tmp_path):
    _, _, watcher, env = _run(tmp_path, "episode", 300)
    # the start: first and pending assignment of each copy, one copy at a time
    start_calls = watcher.sent_by_step[0][1] - len(watcher.sent_by_step[0][0])
    assert [indices for indices, _ in env.sent[:start_calls]] == [[0], [1], [0], [1]]
    before = start_calls
    for done, count in watcher.sent_by_step:
        # each ended copy had exactly one proposal queued, to it alone
        assert [indices for indices, _ in env.sent[before:count]] == [[i] for i in done]
        before = count


def test_rollout_mode_shares_one_proposal_per_rollout(tmp_path):
    teacher, _, watcher, env = _run(tmp_path, "rollout", 300, train_freq=50)
    # 300 steps of two copies are 150 VecEnv steps: 3 rollouts of 50, each queueing one proposal to both copies,
    # after the start's shared one
    assert [indices for indices, _ in env.sent] == [[0], [1]] + [[0, 1]] * 3
    assert len(teacher.proposed) == 4 and len(watcher.ends) >= 6
    for (theta, reported, _), (_, _, observed, episode_return) in zip(teacher.updates, watcher.ends, strict=True):
        assert reported == episode_return
        np.testing.assert_allclose(observed, _coefficients(theta), atol=1e-6)


def test_a_smoother_turns_each_copys_coefficients_gradually_and_the_teacher_hears_its_proposals(tmp_path):
    from curricula.teachers import CoefficientSmoother

    smoother = CoefficientSmoother(SPACE, {"goal": 1.0}, episodes=8)
    teacher, _, watcher, _ = _run(tmp_path, "episode", 300, smoother=smoother, teacher=CornerTeacher())
    proposed = {tuple(float(t) for t in theta) for theta in teacher.proposed}
    assert all(theta in proposed for theta, _, _ in teacher.updates)
    rows = read_teacher_log(tmp_path / TEACHER_LOG)
    for (_, _, observed, _), row in zip(watcher.ends, rows, strict=True):
        np.testing.assert_allclose(observed, list(row["coefficients"].values()), atol=1e-6)
    angles = []
    for copy in (0, 1):
        played = [np.array([r["coefficients"][f] for f in SPACE.features]) for r in rows if r["copy"] == copy]
        for a, b in zip(played, played[1:], strict=False):
            angles.append(np.arccos(np.clip(a @ b / np.linalg.norm(a) / np.linalg.norm(b), -1.0, 1.0)))
    # proposals 90 degrees apart, played at most (pi/2) / 8 apart from one episode to the next, the cap reached
    assert len(angles) >= 8 and max(angles) <= np.pi / 16 + 1e-6
    assert sum(abs(a - np.pi / 16) < 1e-6 for a in angles) >= 3


TEACHER_RUN = {
    "skill": "hit",
    "total_steps": 320,
    "env": {"observe_weights": True, "horizon": 30},
    "schedule": {"classes": {"hard": {}}, "phases": [{"hold": "hard", "steps": 320, "reward_stage": 3}]},
    "algorithm_kwargs": {"learning_starts": 100, "batch_size": 16, "buffer_size": 1000, "train_freq": 16,
                         "policy_kwargs": {"net_arch": [8]}},
    "reward_scale": 0.001,
    "n_envs": 2,
    "evaluation": {"episodes": 1, "seed": 5, "every_steps": 320},
    "checkpoint": {"every_steps": 160, "replay_buffer": True},
    # the smoother's per-copy state goes through the checkpoint too
    "teacher": {"name": "random", "features": ["ee_progress", "puck_progress", "ee_speed", "goal"],
                "target": {"goal": 1.0}, "smoothing": {"episodes": 4}},
}


def test_a_resumed_run_continues_the_teachers_proposals(tmp_path):
    config = config_from_mapping(TEACHER_RUN, name="teacher")
    whole, cut = tmp_path / "whole", tmp_path / "cut"
    train(config, seed=4, out_dir=whole, progress=False)
    # killed at the checkpoint of step 160 (a steps limit), then resumed to the same 320
    train(config, seed=4, out_dir=cut, steps=160, progress=False)
    latest = json.loads((cut / "checkpoints" / "latest.json").read_text())
    saved = json.loads((cut / "checkpoints" / latest["teacher_state"]).read_text())
    train(config, seed=4, out_dir=cut, resume=True, progress=False)
    rows_whole, rows_cut = read_teacher_log(whole / TEACHER_LOG), read_teacher_log(cut / TEACHER_LOG)
    first = [r for r in rows_whole if r["step"] <= 160]
    assert first and rows_cut[:len(first)] == first and saved["episodes"] == len(first)
    assert sorted(saved["smoother"]["current"]) == ["0", "1"]
    after = rows_cut[len(first):]
    # the copies rerun the assignments the checkpoint cut off, then go on with the restored pending ones
    assert sorted(r["proposal"] for r in after[:2]) == sorted(a["proposal"] for a in saved["active"])
    # the random teacher's k-th proposal is the same in both runs: its generator was restored
    theta_whole = {r["proposal"]: r["theta"] for r in rows_whole}
    theta_cut = {r["proposal"]: r["theta"] for r in rows_cut}
    shared = sorted(set(theta_whole) & set(theta_cut))
    assert len(shared) > len(first) and all(theta_whole[k] == theta_cut[k] for k in shared)
    evaluation = json.loads((cut / "evaluations.jsonl").read_text().splitlines()[-1])
    assert evaluation["num_timesteps"] == 320 and evaluation["returns"]["episodes"] == 1
    assert set(evaluation["returns"]["features"]) == set(HitEnv.features)


def test_a_saved_state_of_another_setup_is_refused(tmp_path):
    from curricula.teachers import make_teacher

    def callback(assign: str, name: str = "random") -> TeacherCallback:
        return TeacherCallback(make_teacher(name, SPACE.dims, 0), SPACE, HitEnv.features, tmp_path / TEACHER_LOG,
                               assign)

    saved = callback("episode").state_dict()
    assert json.loads(json.dumps(saved)) == saved
    with pytest.raises(ValueError, match="assigned per episode, not"):
        callback("rollout").load_state_dict(saved)
    with pytest.raises(ValueError, match="state of teacher .random. cannot be loaded into .lp_ucb."):
        callback("episode", "lp_ucb").load_state_dict(saved)
    with pytest.raises(ValueError, match="not a teacher callback state"):
        callback("episode").load_state_dict({"version": 0})
    with pytest.raises(ValueError, match="are not the task's"):
        TeacherCallback(make_teacher("random", 3, 0), CoefficientSpace(("a", "b", "c", "goal")), HitEnv.features,
                        tmp_path / TEACHER_LOG)
