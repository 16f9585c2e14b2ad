"""A training smoke run (tiny nets, ~2,000 steps): logs, checkpoints, evaluations, and a resume that continues the
step count; the run-folder and init_from refusals; the CLI's exit status."""

from __future__ import annotations

import csv
import dataclasses
import json
import shutil

import numpy as np
import pytest
from stable_baselines3 import SAC

from curricula.cli import build_plot_parser, build_train_parser, export_main, plot_main, train_main
from curricula.config import ConfigError, config_from_mapping
from curricula.plot import plot_runs
from curricula.training import RunError, export_run, train

SMOKE = {
    "skill": "defend",
    "total_steps": 2000,
    "schedule": {"classes": {"easy": {"x": [0.7, 0.9], "speed": [1.0, 1.5]}, "hard": {}},
                 "phases": [{"hold": "easy", "steps": 1000, "reward_stage": 1},
                            {"move": ["easy", "hard"], "steps": 1000, "reward_stage": 3}]},
    "curriculum_update_steps": 250,
    # a few updates only: the smoke run checks the plumbing, not learning
    "algorithm_kwargs": {"learning_starts": 200, "batch_size": 16, "buffer_size": 4000, "train_freq": 16,
                         "policy_kwargs": {"net_arch": [8]}},
    "reward_scale": 0.001,
    "evaluation": {"episodes": 2, "seed": 5, "every_steps": 1000},
    "checkpoint": {"every_steps": 1000, "replay_buffer": True},
}


def _rows(path):
    with path.open(newline="") as f:
        return list(csv.DictReader(f))


@pytest.fixture(scope="module")
def smoke_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("runs") / "smoke"
    config = config_from_mapping(SMOKE, name="smoke")
    result = train(config, seed=1, out_dir=out, progress=False)
    return config, out, result


def test_smoke_run_writes_logs_checkpoints_and_evaluations(smoke_run):
    _, out, result = smoke_run
    assert (result.start_steps, result.end_steps) == (0, 2000)
    latest = json.loads((out / "checkpoints" / "latest.json").read_text())
    assert latest["num_timesteps"] == 2000 and latest["replay_buffer"] == "replay_buffer.pkl"
    assert sorted(p.name for p in (out / "checkpoints").glob("model_*.zip")) == ["model_1000_steps.zip",
                                                                                 "model_2000_steps.zip"]
    assert list((out / "logs").glob("events.out.tfevents.*"))
    evaluations = [json.loads(line) for line in (out / "evaluations.jsonl").read_text().splitlines()]
    assert [e["num_timesteps"] for e in evaluations] == [1000, 2000]
    assert all(e["episodes"] == 2 and e["seed"] == 5 for e in evaluations)
    assert (out / "best" / "model.zip").exists()
    rows = _rows(out / "logs" / "progress.csv")
    eval_rows = [r for r in rows if r["eval/success_rate"] != ""]
    assert [int(r["time/total_timesteps"]) for r in eval_rows] == [1000, 2000]
    # the curriculum's point is logged: phase 0 (easy) at 1000 is over, the move to hard has ended at 2000
    assert [(r["curriculum/phase"], r["curriculum/x_low"]) for r in eval_rows] == [("1", "0.7"), ("1", "0.29")]
    info = json.loads((out / "run.json").read_text())
    assert info["name"] == "smoke" and info["seed"] == 1 and info["starts"][0]["end_steps"] == 2000


def test_resume_continues_the_step_count_and_the_logs(smoke_run):
    config, out, _ = smoke_run
    # 2400: a multiple of train_freq 16 (SB3 ends a run at the end of a rollout of train_freq steps)
    result = train(config, seed=1, out_dir=out, steps=2400, resume=True, progress=False)
    assert (result.start_steps, result.end_steps) == (2000, 2400)
    assert json.loads((out / "checkpoints" / "latest.json").read_text())["num_timesteps"] == 2400
    steps = [int(r["time/total_timesteps"]) for r in _rows(out / "logs" / "progress.csv")]
    # the rows up to the checkpoint kept, then the resumed segment's, ending with the final step
    assert steps == sorted(steps) and steps[:2] == [1000, 2000] and steps[-1] == 2400
    info = json.loads((out / "run.json").read_text())
    assert [(s["from_steps"], s["end_steps"]) for s in info["starts"]] == [(0, 2000), (2000, 2400)]
    with pytest.raises(RunError, match="not below the 2400 asked for"):
        train(config, seed=1, out_dir=out, steps=2400, resume=True, progress=False)
    with pytest.raises(RunError, match="started with seed 1, not 2"):
        train(config, seed=2, out_dir=out, steps=3000, resume=True, progress=False)


def test_plot_of_the_smoke_run(smoke_run, tmp_path):
    _, out, _ = smoke_run
    png = plot_runs([out, out], tmp_path / "fig.png")
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert plot_main([str(tmp_path / "not-a-run"), "--out", str(tmp_path / "x.png")]) == 2


def test_a_folder_with_a_run_is_not_overwritten_and_resume_needs_a_checkpoint(smoke_run, tmp_path):
    config, out, _ = smoke_run
    with pytest.raises(RunError, match="holds a run already"):
        train(config, seed=1, out_dir=out, progress=False)
    with pytest.raises(RunError, match="has no checkpoint"):
        train(config, seed=1, out_dir=tmp_path / "empty", resume=True, progress=False)


def test_init_from_needs_the_same_network(smoke_run, tmp_path):
    _, out, _ = smoke_run
    other = {**SMOKE, "total_steps": 10, "init_from": str(out / "best" / "model.zip"),
             "algorithm_kwargs": {**SMOKE["algorithm_kwargs"], "policy_kwargs": {"net_arch": [4]}}}
    with pytest.raises(ConfigError, match="has another network"):
        train(config_from_mapping(other), seed=0, out_dir=tmp_path / "other", progress=False)
    # the failed start left no checkpoint: the folder takes a fresh start
    fixed = {**other, "algorithm_kwargs": SMOKE["algorithm_kwargs"]}
    assert train(config_from_mapping(fixed), seed=0, out_dir=tmp_path / "other", progress=False).end_steps == 16
    not_zip = tmp_path / "weights.zip"
    not_zip.write_text("not a zip")
    with pytest.raises(ConfigError, match="cannot read"):
        train(config_from_mapping({**other, "init_from": str(not_zip)}), seed=0, out_dir=tmp_path / "o2",
              progress=False)


def test_cli_exit_status_and_help_defaults(tmp_path, capsys):
    config = tmp_path / "c.yaml"
    config.write_text("skill: defend\ntotal_steps: 10\n")
    assert train_main(["defend", "--config", str(config), "--out", str(tmp_path / "r")]) == 2
    assert "config key 'schedule' is required" in capsys.readouterr().err
    assert train_main(["hit", "--config", str(config), "--out", str(tmp_path / "r")]) == 2
    help_text = build_train_parser().format_help()
    assert "(default: 0)" in help_text and "(default: cpu)" in help_text
    assert "(default: training.png)" in build_plot_parser().format_help()
    assert "(default: None)" not in help_text and "(default: True)" not in help_text


def test_resume_after_a_kill_drops_the_rows_after_the_checkpoint(smoke_run, tmp_path):
    config, out, _ = smoke_run
    killed = tmp_path / "killed"
    shutil.copytree(out, killed)
    # the state of a run killed between its checkpoints at 1000 and 2000 steps: latest.json names the first one
    latest = json.loads((killed / "checkpoints" / "latest.json").read_text())
    latest.update(num_timesteps=1000, model="model_1000_steps.zip")
    (killed / "checkpoints" / "latest.json").write_text(json.dumps(latest))
    before = [int(r["time/total_timesteps"]) for r in _rows(killed / "logs" / "progress.csv")]
    assert max(before) > 1000
    result = train(config, seed=1, out_dir=killed, steps=1192, resume=True, progress=False)
    assert (result.start_steps, result.end_steps) == (1000, 1192)
    after = [int(r["time/total_timesteps"]) for r in _rows(killed / "logs" / "progress.csv")]
    assert after == [s for s in before if s <= 1000] + [1192]
    evaluations = [json.loads(line) for line in (killed / "evaluations.jsonl").read_text().splitlines()]
    assert [e["num_timesteps"] for e in evaluations] == [1000]


def test_export_of_the_best_policy_is_a_weights_only_checkpoint(smoke_run, tmp_path):
    from policies.learned import read_checkpoint

    _, out, _ = smoke_run
    assert export_main([str(out), "--out", str(tmp_path / "defend")]) == 0
    manifest, _ = read_checkpoint(tmp_path / "defend")
    best = json.loads((out / "best" / "best.json").read_text())
    assert manifest.skill == "defend" and manifest.robot == "iiwa14"
    assert manifest.training["steps"] == best["num_timesteps"] and manifest.training["seed"] == 1
    assert manifest.evaluation["success_rate"] == best["success_rate"]
    assert export_main([str(tmp_path / "no-run"), "--out", str(tmp_path / "x")]) == 2


def test_init_from_starts_with_the_other_runs_policy(smoke_run, tmp_path):
    import torch
    from stable_baselines3 import SAC

    _, out, _ = smoke_run
    source = out / "best" / "model.zip"
    # 32 steps, all before learning_starts: no update changes the copied weights
    started = {**SMOKE, "total_steps": 32, "init_from": str(source)}
    train(config_from_mapping(started), seed=0, out_dir=tmp_path / "started", progress=False)
    theirs = SAC.load(source, device="cpu").policy.state_dict()
    ours = SAC.load(tmp_path / "started" / "checkpoints" / "model_32_steps.zip", device="cpu").policy.state_dict()
    assert ours.keys() == theirs.keys()
    assert all(torch.equal(ours[k], theirs[k]) for k in ours)


def test_warm_start_clones_before_training_and_evaluates_the_clone(tmp_path):
    warm = {**SMOKE, "total_steps": 32, "observe_command": True,
            "warm_start": {"episodes": 1, "epochs": 2, "batch_size": 64, "dagger_iterations": 2, "dagger_episodes": 1,
                           "dagger_epochs": 1}}
    train(config_from_mapping(warm), seed=0, out_dir=tmp_path / "warm", progress=False)
    figures = json.loads((tmp_path / "warm" / "run.json").read_text())["warm_start"]
    assert figures["agent"] == "baseline" and figures["episodes"] == 1 and len(figures["epoch_loss"]) == 2
    assert figures["log_likelihood_after"] > figures["log_likelihood_before"]
    # each DAgger round adds the clone's own episode to the labels
    rounds = figures["dagger"]
    assert [r["round"] for r in rounds] == [1, 2] and all(len(r["epoch_loss"]) == 1 for r in rounds)
    assert rounds[0]["labels"] == figures["steps"] + rounds[0]["steps"]
    assert rounds[1]["labels"] == rounds[0]["labels"] + rounds[1]["steps"]
    evaluations = [json.loads(line) for line in (tmp_path / "warm" / "evaluations.jsonl").read_text().splitlines()]
    assert [e["num_timesteps"] for e in evaluations] == [0]


def test_keep_best_starts_from_the_best_measured_actor_and_records_the_choice(tmp_path, monkeypatch):
    """keep: best scores each actor on episodes it was not fitted on (the next round's, and one more batch for the
    last), takes the highest success, then the lowest |action error| there, and starts SAC from exactly that actor:
    the actor an unbroken run with that many rounds ends with (a warm start is deterministic for a seed). A run
    stopped in its second round resumes with every earlier actor to choose from."""
    import torch
    from stable_baselines3 import SAC

    import curricula.training as training

    def warm(rounds: int, keep: str) -> dict:
        return {**SMOKE, "total_steps": 0, "observe_command": True, "evaluation": {"episodes": 1, "seed": 5},
                "warm_start": {"episodes": 1, "seed": 20003, "epochs": 1, "batch_size": 64,
                               "dagger_iterations": rounds,
                               "dagger_episodes": 1, "dagger_epochs": 1, "keep": keep}}

    train(config_from_mapping(warm(2, "best")), seed=5, out_dir=tmp_path / "best", progress=False)
    figures = json.loads((tmp_path / "best" / "run.json").read_text())["warm_start"]
    rounds, kept = figures["dagger"], figures["kept"]
    scores = [(r["clone_success_rate"], -r["visited_abs_error"]) for r in rounds]
    scores.append((kept["last_check"]["success_rate"], -kept["last_check"]["abs_error"]))
    assert len(scores) == 3 and kept["stage"] == scores.index(max(scores))
    assert kept["stage"] == 0  # for this seed the clone: an earlier actor than the last wins
    assert (kept["success_rate"], -kept["abs_error"]) == max(scores)
    # the same rounds as keep: last plays (the choice comes after them)
    train(config_from_mapping(warm(2, "last")), seed=5, out_dir=tmp_path / "last", progress=False)
    last = json.loads((tmp_path / "last" / "run.json").read_text())["warm_start"]
    assert [r["visited_abs_error"] for r in last["dagger"]] == [r["visited_abs_error"] for r in rounds]
    assert "kept" not in last
    train(config_from_mapping(warm(kept["stage"], "last")), seed=5, out_dir=tmp_path / "same", progress=False)
    original, calls = training.behaviour_clone, []

    def clone_until_the_third_fit(*args, **kwargs):
        calls.append(1)
        if len(calls) == 3:  # the cloning, round 1, then round 2 is stopped
            raise KeyboardInterrupt
        return original(*args, **kwargs)

    monkeypatch.setattr(training, "behaviour_clone", clone_until_the_third_fit)
    with pytest.raises(KeyboardInterrupt):
        train(config_from_mapping(warm(2, "best")), seed=5, out_dir=tmp_path / "broken", progress=False)
    assert sorted(p.name for p in (tmp_path / "broken" / "warm_start").glob("actor_*.pt")) == ["actor_0.pt",
                                                                                           "actor_1.pt"]
    train(config_from_mapping(warm(2, "best")), seed=5, out_dir=tmp_path / "broken", progress=False, resume=True)
    resumed = json.loads((tmp_path / "broken" / "run.json").read_text())["warm_start"]["kept"]
    assert resumed == kept
    actors = [SAC.load(tmp_path / name / "checkpoints" / "model_0_steps.zip", device="cpu").actor.state_dict()
              for name in ("best", "same", "broken")]
    assert all(torch.equal(actors[0][k], other[k]) for other in actors[1:] for k in actors[0])


def test_a_warm_start_stopped_between_dagger_rounds_resumes_after_its_last_round(tmp_path, monkeypatch):
    """A run killed in its second DAgger round (here: interrupted in that round's cloning) keeps the cloning and
    the first round; --resume plays only the second round and makes the clone an unbroken run makes."""
    import torch
    from stable_baselines3 import SAC

    import curricula.training as training

    warm = config_from_mapping({**SMOKE, "total_steps": 0, "evaluation": {"episodes": 1, "seed": 5},
                                "warm_start": {"episodes": 1, "epochs": 1, "batch_size": 64, "dagger_iterations": 2,
                                               "dagger_episodes": 1, "dagger_epochs": 1}})
    train(warm, seed=0, out_dir=tmp_path / "unbroken", progress=False)
    assert not (tmp_path / "unbroken" / "warm_start").exists()  # the record goes when the run ends
    original, calls = training.behaviour_clone, []

    def clone_until_the_third_fit(*args, **kwargs):
        calls.append(args[1].steps)
        if len(calls) == 3:  # the cloning, round 1, then round 2 is stopped
            raise KeyboardInterrupt
        return original(*args, **kwargs)

    monkeypatch.setattr(training, "behaviour_clone", clone_until_the_third_fit)
    with pytest.raises(KeyboardInterrupt):
        train(warm, seed=0, out_dir=tmp_path / "broken", progress=False)
    state = json.loads((tmp_path / "broken" / "warm_start" / "state.json").read_text())
    assert state["stage"] == 1 and [r["round"] for r in state["rounds"]] == [1]
    with pytest.raises(RunError, match="holds a run already; pass --resume"):
        train(warm, seed=0, out_dir=tmp_path / "broken", progress=False)
    other = dataclasses.replace(warm, warm_start=dataclasses.replace(warm.warm_start, dagger_epochs=2))
    for config, seed in ((warm, 1), (other, 0)):
        with pytest.raises(RunError, match="records the warm start of another config or seed"):
            train(config, seed=seed, out_dir=tmp_path / "broken", progress=False, resume=True)
    calls.clear()
    train(warm, seed=0, out_dir=tmp_path / "broken", progress=False, resume=True)
    assert len(calls) == 1  # round 2 only, on all the labels
    unbroken, resumed = (json.loads((tmp_path / name / "run.json").read_text()) for name in ("unbroken", "broken"))
    assert [r["labels"] for r in resumed["warm_start"]["dagger"]] == [r["labels"] for r in
                                                                        unbroken["warm_start"]["dagger"]]
    assert calls == [unbroken["warm_start"]["dagger"][1]["labels"]]
    assert len(resumed["starts"]) == 2 and not (tmp_path / "broken" / "warm_start").exists()
    # the whole policy: the resumed actor is the unbroken one's, the critics are still the seed's
    ours, theirs = (SAC.load(tmp_path / name / "checkpoints" / "model_0_steps.zip", device="cpu").policy.state_dict()
                    for name in ("broken", "unbroken"))
    assert ours.keys() == theirs.keys() and all(torch.equal(ours[k], theirs[k]) for k in ours)


def test_a_machine_state_clone_is_evaluated_inside_the_machine(tmp_path):
    """machine_state with total_steps 0: the warm start alone, evaluated once as the defend state of the
    baseline's machine through an exported checkpoint; export_run names the skill after the state."""
    warm = {**SMOKE, "total_steps": 0, "observe_command": True,
            "machine_state": "defend",
            "warm_start": {"episodes": 2, "epochs": 2, "batch_size": 16, "realisms": ["ideal", "noisy"]}}
    result = train(config_from_mapping(warm), seed=0, out_dir=tmp_path / "m", progress=False)
    assert result.end_steps == 0
    assert json.loads((tmp_path / "m" / "run.json").read_text())["warm_start"]["episodes"] == 2  # one per profile
    evaluations = [json.loads(line) for line in (tmp_path / "m" / "evaluations.jsonl").read_text().splitlines()]
    assert [e["num_timesteps"] for e in evaluations] == [0] and evaluations[0]["episodes"] == 2
    manifest = json.loads((tmp_path / "m" / "eval_checkpoint" / "manifest.json").read_text())
    assert manifest["skill"] == "defend" and manifest["observation"]["command_size"] == 21
    exported = export_run(tmp_path / "m", tmp_path / "ckpt")
    assert json.loads((exported / "manifest.json").read_text())["training"]["steps"] == 0
    with pytest.raises(ConfigError, match="total_steps 0 trains nothing"):
        config_from_mapping({**SMOKE, "total_steps": 0})


def test_a_version_file_edited_during_the_warm_start_does_not_fail_the_run(tmp_path, monkeypatch):
    """The machine's version is read when the run starts: a demonstrator file broken while a long warm start runs
    (as a new version file once broke the registry) leaves the run to evaluate its clone."""
    import curricula.training as training

    demonstrator = tmp_path / "demonstrator.yaml"
    demonstrator.write_text("name: demonstrator\nfactory: agent.hierarchical:build_agent\n")
    original = training.warm_start

    def warm_start_then_break_the_file(*args, **kwargs):
        figures = original(*args, **kwargs)
        demonstrator.write_text("name: [unclosed\n")
        return figures

    monkeypatch.setattr(training, "warm_start", warm_start_then_break_the_file)
    warm = {**SMOKE, "total_steps": 0, "observe_command": True,
            "machine_state": "defend",
            "warm_start": {"agent": str(demonstrator), "episodes": 1, "epochs": 1, "batch_size": 16}}
    train(config_from_mapping(warm), seed=0, out_dir=tmp_path / "m", progress=False)
    evaluations = [json.loads(line) for line in (tmp_path / "m" / "evaluations.jsonl").read_text().splitlines()]
    assert [e["num_timesteps"] for e in evaluations] == [0]


def _best_exports_as_its_model(run, out, model, algorithm: str) -> None:
    """``airhockey export`` of the run's best model writes a checkpoint of ``algorithm`` whose numpy actor acts as
    the loaded ``model``'s deterministic predict."""
    import numpy as np

    from policies.learned import LearnedActor, read_checkpoint

    assert export_main([str(run), "--out", str(out)]) == 0
    manifest, tensors = read_checkpoint(out)
    assert manifest.training["config"]["algorithm"] == algorithm and manifest.hidden_sizes == (8,)
    observations = np.random.default_rng(3).uniform(-1.0, 1.0, (20, manifest.observation.size)).astype(np.float32)
    actor = LearnedActor(manifest, tensors)
    np.testing.assert_allclose(np.array([actor(o) for o in observations]),
                               model.predict(observations, deterministic=True)[0], atol=1e-5)


def test_a_tqc_run_trains_resumes_and_exports_an_actor_that_plays_as_its_model(tmp_path):
    """algorithm TQC (sb3-contrib): the run trains, resumes from its checkpoint with its replay buffer, and its best
    actor exports to a weights-only checkpoint whose numpy actor acts as the TQC model's deterministic predict."""
    from sb3_contrib import TQC

    raw = {**SMOKE, "algorithm": "TQC", "total_steps": 992,  # multiples of train_freq 16
           "schedule": {"classes": {"hard": {}}, "phases": [{"hold": "hard", "steps": 992}]},
           "algorithm_kwargs": {**SMOKE["algorithm_kwargs"], "top_quantiles_to_drop_per_net": 1,
                                "policy_kwargs": {"net_arch": [8], "n_quantiles": 5, "n_critics": 2}},
           "evaluation": {"episodes": 1, "seed": 5, "every_steps": 500},
           "checkpoint": {"every_steps": 500, "replay_buffer": True}}
    config = config_from_mapping(raw, name="tqc")
    out = tmp_path / "tqc"
    assert train(config, seed=0, out_dir=out, progress=False).end_steps == 992
    resumed = train(config, seed=0, out_dir=out, progress=False, resume=True, steps=1248)
    assert (resumed.start_steps, resumed.end_steps) == (992, 1248)
    _best_exports_as_its_model(out, tmp_path / "c", TQC.load(out / "best" / "model.zip", device="cpu"), "TQC")


def test_an_sbx_run_trains_resumes_and_exports_an_actor_that_plays_as_its_model(tmp_path):
    """algorithm SBX_SAC (the optional jax extra; skipped where sbx is not installed): the run trains and resumes
    like an SB3 one, and its Flax actor exports to the same weights-only checkpoint, whose numpy actor acts as the
    model's deterministic predict. It starts from another SBX run (init_from: actor and critics, online and target),
    and refuses a torch run's checkpoint and another network."""
    sbx = pytest.importorskip("sbx")
    import jax

    jax_leaves = jax.tree_util.tree_leaves
    raw = {**SMOKE, "algorithm": "SBX_SAC", "total_steps": 496,  # multiples of train_freq 16
           "schedule": {"classes": {"hard": {}}, "phases": [{"hold": "hard", "steps": 496}]},
           "evaluation": {"episodes": 1, "seed": 5, "every_steps": 400},
           "checkpoint": {"every_steps": 400, "replay_buffer": True}}
    config = config_from_mapping(raw, name="sbx")
    out = tmp_path / "sbx"
    assert train(config, seed=0, out_dir=out, progress=False).end_steps == 496
    resumed = train(config, seed=0, out_dir=out, progress=False, resume=True, steps=752)
    assert (resumed.start_steps, resumed.end_steps) == (496, 752)
    _best_exports_as_its_model(out, tmp_path / "c", sbx.SAC.load(out / "best" / "model.zip"), "SBX_SAC")
    source = out / "best" / "model.zip"
    # 16 steps, all before learning_starts: no update moves the loaded weights before the first checkpoint
    start = {**raw, "total_steps": 16, "init_from": str(source),
             "schedule": {"classes": {"hard": {}}, "phases": [{"hold": "hard", "steps": 16}]},
             "checkpoint": {"every_steps": 16, "replay_buffer": False}}
    started_run = train(config_from_mapping(start, name="sbx"), seed=3, out_dir=tmp_path / "from", progress=False)
    assert started_run.end_steps == 16
    started = sbx.SAC.load(tmp_path / "from" / "checkpoints" / "model_16_steps.zip").policy
    loaded = sbx.SAC.load(source).policy
    for state, tree in (("actor_state", "params"), ("qf_state", "params"), ("qf_state", "target_params")):
        mine_leaves = jax_leaves(getattr(getattr(started, state), tree))
        their_leaves = jax_leaves(getattr(getattr(loaded, state), tree))
        assert len(mine_leaves) == len(their_leaves) > 0
        for mine, theirs in zip(mine_leaves, their_leaves, strict=True):
            np.testing.assert_array_equal(mine, theirs)
    other_net = {**start, "algorithm_kwargs": {**raw["algorithm_kwargs"], "policy_kwargs": {"net_arch": [4]}}}
    with pytest.raises(ConfigError, match="has another actor network"):
        train(config_from_mapping(other_net, name="sbx"), seed=0, out_dir=tmp_path / "o1", progress=False)
    torch_zip = tmp_path / "torch.zip"
    SAC("MlpPolicy", "Pendulum-v1", device="cpu").save(torch_zip)
    with pytest.raises(ConfigError, match="holds torch weights"):
        train(config_from_mapping({**start, "init_from": str(torch_zip)}, name="sbx"), seed=0, out_dir=tmp_path / "o2",
              progress=False)


def test_a_run_on_episodes_that_end_at_the_hit_is_evaluated_braking_after_the_contact(tmp_path, monkeypatch):
    """The trainer's evaluation plays a policy trained with episode.end_at_hit as its skill agent will: braking
    after its contact (PolicyAgent.brake_after_contact); a whole-episode policy is asked every step."""
    import curricula.callbacks as callbacks

    built = []
    original = callbacks.EvaluationCallback.make_agent

    def recording(self, env_info, **kwargs):
        agent = original(self, env_info, **kwargs)
        built.append(agent.brake_after_contact)
        return agent

    monkeypatch.setattr(callbacks.EvaluationCallback, "make_agent", recording)
    for end_at_hit in (True, False):
        raw = {**SMOKE, "skill": "hit", "robot": "planar3", "total_steps": 256,
               "schedule": {"classes": {"hard": {}}, "phases": [{"hold": "hard", "steps": 256}]},
               "action": {"interface": "ee_velocity"}, "episode": {"end_at_hit": end_at_hit},
               "evaluation": {"episodes": 1, "seed": 5, "every_steps": 256},
               "checkpoint": {"every_steps": 256, "replay_buffer": False}}
        train(config_from_mapping(raw, name="judged"), seed=0, out_dir=tmp_path / str(end_at_hit), progress=False)
    assert built == [True, False]


def test_an_ee_velocity_posture_run_trains_exports_and_plays_its_checkpoint(tmp_path):
    """action.interface ee_velocity_posture: a tiny iiwa14 hit run trains a model of 2 + 3 actions, its evaluation
    plays it through the posture mapping, and the exported checkpoint records the interface and plays an
    episode of the hit task as a skill agent."""
    from arena.tasks.evaluation import evaluate
    from control.atacom import PostureAction
    from policies.learned import read_manifest

    raw = {**SMOKE, "skill": "hit", "total_steps": 256,
           "schedule": {"classes": {"hard": {}}, "phases": [{"hold": "hard", "steps": 256}]},
           "algorithm_kwargs": {**SMOKE["algorithm_kwargs"], "learning_starts": 64},
           "action": {"interface": "ee_velocity_posture", "speed_max": 1.5, "posture_joints": [1, 3, 5],
                      "posture_range": 0.6},
           "evaluation": {"episodes": 1, "seed": 5, "every_steps": 256},
           "checkpoint": {"every_steps": 256, "replay_buffer": False}}
    run = tmp_path / "posture"
    assert train(config_from_mapping(raw, name="posture"), seed=0, out_dir=run, progress=False).end_steps == 256
    evaluations = [json.loads(line) for line in (run / "evaluations.jsonl").read_text().splitlines()]
    assert [(e["num_timesteps"], e["episodes"]) for e in evaluations] == [(256, 1)]
    out = tmp_path / "hit"
    assert export_main([str(run), "--out", str(out)]) == 0
    manifest = read_manifest(out)
    assert (manifest.action_dim, manifest.ee_speed_max, manifest.ee_posture) == (5, 1.5, PostureAction((1, 3, 5), 0.6))
    result = evaluate("agent.policy_agent:build_skill_agent", "hit", episodes=1, robot="iiwa14", seed=7,
                      progress=False, agent_kwargs={"checkpoint": str(out)})
    assert result["episodes"] == 1
