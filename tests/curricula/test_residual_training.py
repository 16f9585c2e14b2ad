"""A residual training run (real SAC on the real hit env, a few hundred steps): its step-0 evaluation is the
scripted baseline's on the same episodes, exactly; the export is a residual checkpoint that a version file loads and
plays as the run's last evaluation did; a resume does not zero the trained actor again."""

from __future__ import annotations

import json
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3 import SAC

from agent.versions import build_agent, file_sha256, load_version_file, resolve_participant
from arena.tasks.evaluation import evaluate
from curricula.config import config_from_mapping
from curricula.training import export_run, train
from policies.learned import MANIFEST_FILE, read_checkpoint
from policies.residual import ResidualSkill

STEPS = 300
EPISODES = 4
EVALUATION_SEED = 10_000
RESIDUAL_HIT = {
    "skill": "hit",
    "total_steps": STEPS,
    "observe_command": True,
    "machine_state": "hit",
    "residual": {"agent": "baseline", "scale": 0.5},
    "reward_scale": 0.001,
    "schedule": {"classes": {"hard": {}}, "phases": [{"hold": "hard", "steps": STEPS, "reward_stage": 3}]},
    # updates from step 50 on at a high learning rate: the mean layer leaves zero within the run
    "algorithm_kwargs": {"learning_starts": 50, "batch_size": 32, "buffer_size": 1000, "train_freq": 2,
                         "learning_rate": 0.003, "policy_kwargs": {"net_arch": [16, 16]}},
    "evaluation": {"episodes": EPISODES, "seed": EVALUATION_SEED, "every_steps": STEPS},
    "checkpoint": {"every_steps": STEPS, "replay_buffer": True},
}
#: the penalty kind that is wall-clock time, which differs between two plays of the same actions
TIMING = "computation_time"


def _play(result: dict) -> dict:
    """What two evaluations of the same episodes share when the same actions are played: success, episode
    lengths, the constraint violations and their points (all but the wall-clock computation time)."""
    points = {k: v for k, v in result["penalty_points"].items() if k not in (TIMING, "total")}
    violations = {k: v for k, v in result["violations"].items() if k != TIMING}
    return {"success_rate": result["success_rate"], "mean_episode_steps": result["mean_episode_steps"],
            "points": points, "violations": violations}


def _evaluations(run: Path) -> list[dict]:
    return [json.loads(line) for line in (run / "evaluations.jsonl").read_text().splitlines()]


def _mean_layer(model_path: Path) -> np.ndarray:
    return SAC.load(model_path, device="cpu").actor.mu.weight.detach().numpy().copy()


@pytest.fixture(scope="module")
def residual_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("residual") / "hit"
    train(config_from_mapping(RESIDUAL_HIT, name="hit_residual"), seed=0, out_dir=out, progress=False)
    return out


def test_the_zero_start_is_evaluated_at_the_scripts_strength(residual_run):
    """Step 0 plays the zero residual inside the baseline's machine: the baseline's own result on those episodes
    (success, penalties, episode lengths)."""
    baseline = resolve_participant("baseline")
    script = evaluate(baseline.factory, "hit", episodes=EPISODES, seed=EVALUATION_SEED, progress=False,
                      agent_kwargs=dict(baseline.params))
    start, last = _evaluations(residual_run)
    assert (start["num_timesteps"], last["num_timesteps"]) == (0, STEPS)
    assert _play(start) == _play(script)
    manifest = json.loads((residual_run / "eval_checkpoint" / MANIFEST_FILE).read_text())
    assert (manifest["kind"], manifest["residual_scale"], manifest["skill"]) == ("residual", 0.5, "hit")


def test_the_exported_residual_plays_in_a_version_as_in_its_last_evaluation(residual_run, tmp_path):
    exported = export_run(residual_run, tmp_path / "hit", which="latest")
    manifest, tensors = read_checkpoint(exported)
    assert (manifest.kind, manifest.residual_scale, manifest.skill) == ("residual", 0.5, "hit")
    assert (manifest.observation.command_size, manifest.observation.scripted_action_size) == (21, 7)
    assert manifest.training["steps"] == STEPS and np.abs(tensors["mu.weight"]).max() > 0.01
    version_file = tmp_path / "residual-hit.yaml"
    version_file.write_text(
        "name: residual-hit\nfactory: agent.hierarchical:build_agent\n"
        f"params: {{learned: {{hit: {{checkpoint: {exported}, done_rule: scripted}}}}}}\n"
        f"checkpoints: [{{path: {exported / MANIFEST_FILE}, sha256: {file_sha256(exported / MANIFEST_FILE)}}}]\n")
    version = load_version_file(version_file)
    version.verify_checkpoints()
    played = evaluate(version.factory, "hit", episodes=EPISODES, seed=EVALUATION_SEED, progress=False,
                      agent_kwargs=dict(version.params))
    last = _evaluations(residual_run)[-1]
    assert _play(played) == _play(last)
    # the version's hit skill is the residual, and it corrects the script
    env = gym.make("AirHockey/Hit-v0", robot="iiwa14", observation="challenge")
    env.reset(seed=0)
    task = env.unwrapped
    agent = build_agent(version, task.env_info())
    skill = agent.skills["hit"]
    assert type(skill) is ResidualSkill
    command = agent.draw_action(task.last_raw_observation)
    assert command.shape == (2, 7) and skill.last_scripted_action is not None
    assert np.abs(skill.actor(skill.last_observation)).max() > 1e-3


def test_a_resumed_residual_run_keeps_its_trained_actor(residual_run, tmp_path):
    """The zero start is a fresh run's only: a resume continues from the checkpoint's mean layer."""
    run = tmp_path / "resumed"
    run.mkdir()
    for name in ("run.json", "evaluations.jsonl"):
        (run / name).write_text((residual_run / name).read_text())
    (run / "checkpoints").mkdir()
    for path in (residual_run / "checkpoints").iterdir():
        (run / "checkpoints" / path.name).write_bytes(path.read_bytes())
    trained = _mean_layer(run / "checkpoints" / f"model_{STEPS}_steps.zip")
    result = train(config_from_mapping(RESIDUAL_HIT, name="hit_residual"), seed=0, out_dir=run, steps=STEPS + 2,
                   resume=True, progress=False)
    assert (result.start_steps, result.end_steps) == (STEPS, STEPS + 2)
    resumed = _mean_layer(run / "checkpoints" / f"model_{STEPS + 2}_steps.zip")
    assert np.abs(trained).max() > 0.01
    # one gradient step of Adam moves each weight by about the learning rate
    np.testing.assert_allclose(resumed, trained, rtol=0, atol=0.01)
    assert not np.array_equal(resumed, trained)
