"""The experiment runner: every (arm, seed) a training subprocess; finished runs are skipped, unfinished ones
resumed; arms and their changes; the results JSON and the report rebuilt from it; the scale estimate; the file's
errors; the shipped experiment files."""

from __future__ import annotations

import hashlib
import json
import sys
from pathlib import Path

import pytest
import yaml

from curricula.cli import experiment_main
from curricula.experiment import (
    CHOICES_FIGURE,
    EVALUATION_FIGURE,
    FINISHED,
    FRESH,
    RESULTS_TABLE,
    RESUME,
    SUCCESS_FIGURE,
    ExperimentError,
    collect_results,
    describe_scale,
    load_experiment,
    merge_changes,
    plan_runs,
    report_from_results,
    results_markdown,
    run_experiment,
    scale_estimate,
)
from curricula.experiment_stats import HURTS

ROOT = Path(__file__).resolve().parents[2]

BASE = {
    "skill": "hit",
    "total_steps": 1000,
    "env": {"observe_weights": True, "horizon": 30},
    "schedule": {"classes": {"hard": {}}, "phases": [{"hold": "hard", "steps": 1000, "reward_stage": 3}]},
    "algorithm_kwargs": {"learning_starts": 100, "batch_size": 16, "buffer_size": 1000, "train_freq": 16,
                         "policy_kwargs": {"net_arch": [8]}},
    "reward_scale": 0.001,
    "evaluation": {"episodes": 1, "seed": 5, "every_steps": 160},
    "checkpoint": {"every_steps": 160, "replay_buffer": False},
    "teacher": {"name": "random", "features": ["ee_progress", "puck_progress", "ee_speed", "goal"],
                "target": {"goal": 1.0}},
}
#: a base config without a teacher, for the arms form (nothing trains on it here)
ARMS_BASE = {
    "skill": "defend",
    "total_steps": 1000,
    "env": {"realism": "ideal", "observe_weights": False},
    "schedule": {"classes": {"hard": {}}, "phases": [{"hold": "hard", "steps": 1000, "reward_stage": 3}]},
    "evaluation": {"episodes": 4, "seed": 5, "every_steps": 100},
}
REVERSE = {"classes": {"easy": {"x": [0.7, 0.9]}, "hard": {}},
           "phases": [{"hold": "hard", "steps": 100}, {"move": ["hard", "easy"], "steps": 100},
                      {"hold": "easy", "steps": 100}]}


def _experiment_file(tmp_path, **changes):
    (tmp_path / "configs").mkdir(exist_ok=True)
    (tmp_path / "configs" / "base.yaml").write_text(yaml.safe_dump(BASE))
    experiment = {"config": "configs/base.yaml", "steps": 160, "seeds": [3], "out": "out",
                  "teachers": [{"name": "none"}, {"name": "lp_ucb", "kwargs": {"absolute": True}, "label": "lp_abs"}],
                  **changes}
    path = tmp_path / "exp.yaml"
    path.write_text(yaml.safe_dump(experiment))
    return path


def _arms_file(tmp_path, **changes):
    (tmp_path / "configs").mkdir(exist_ok=True)
    (tmp_path / "configs" / "base.yaml").write_text(yaml.safe_dump(ARMS_BASE))
    (tmp_path / "reverse.yaml").write_text(yaml.safe_dump(REVERSE))
    experiment = {"config": "configs/base.yaml", "steps": 300, "seeds": [0, 1], "out": "out",
                  "arms": [{"label": "flat", "changes": {}},
                           {"label": "reverse", "changes": {"schedule": "reverse.yaml"}}], **changes}
    path = tmp_path / "arms.yaml"
    path.write_text(yaml.safe_dump(experiment))
    return path


def _starts(run_dir):
    return [(s["from_steps"], s["end_steps"]) for s in json.loads((run_dir / "run.json").read_text())["starts"]]


def test_runs_are_trained_then_skipped_when_finished_and_resumed_when_short(tmp_path):
    path = _experiment_file(tmp_path, teachers=[{"name": "none"}])
    experiment = load_experiment(path)
    assert [(s.label, s.seed, status) for s, status in plan_runs(experiment)] == [("none", 3, FRESH)]
    lines: list[str] = []
    first = run_experiment(experiment, echo=lines.append, cores_estimate=4)
    assert not first.failed and len(first.ran) == 1
    out = tmp_path / "out"
    assert _starts(out / "none" / "s3") == [(0, 160)]
    # how long it took, and the whole experiment (1 run) at the measured speed on 4 cores
    assert lines[-2].startswith("the experiment took ") and lines[-1] == describe_scale(first.scale)
    assert first.scale.measured_runs == 1 and first.scale.runs == 1 and first.scale.cores == 4
    # a second teacher and more steps: the first run resumes from its checkpoint while the new one starts
    path = _experiment_file(tmp_path)
    longer = load_experiment(path, steps=320)
    assert [status for _, status in plan_runs(longer)] == [RESUME, FRESH]
    assert experiment_main([str(path), "--steps", "320", "--jobs", "2"]) == 0
    assert _starts(out / "none" / "s3") == [(0, 160), (160, 320)] and _starts(out / "lp_abs" / "s3") == [(0, 320)]
    # each label's config is the base one with its teacher, and names the runs' group
    written = yaml.safe_load((out / "lp_abs.yaml").read_text())
    assert written["teacher"]["name"] == "lp_ucb" and written["teacher"]["kwargs"] == {"absolute": True}
    assert written["teacher"]["features"] == BASE["teacher"]["features"]
    assert json.loads((out / "lp_abs" / "s3" / "run.json").read_text())["name"] == "lp_abs"
    # the same steps again: nothing to do
    again = run_experiment(longer, echo=lambda _: None)
    assert len(again.skipped) == 2 and not again.ran and not again.failed
    assert {status for _, status in plan_runs(longer)} == {FINISHED}
    # the report: the results JSON beside the experiment file, the figures and the table built from it
    assert all((out / name).read_bytes()[:4] == b"\x89PNG" for name in (EVALUATION_FIGURE, CHOICES_FIGURE,
                                                                         SUCCESS_FIGURE))
    results = json.loads((tmp_path / "results" / "exp.json").read_text())
    assert [arm["label"] for arm in results["arms"]] == ["none", "lp_abs"] and results["control"] == "none"
    assert all(run["steps"][-1] == 320 and run["wall_complete"] for arm in results["arms"] for run in arm["runs"])
    assert results["statistics"]["final_step"] == 320
    assert (out / RESULTS_TABLE).read_text() == results_markdown(results)


def test_arms_merge_their_changes_into_the_base_config(tmp_path):
    path = _arms_file(tmp_path, changes={"env": {"realism": "noisy"}}, control="reverse")
    experiment = load_experiment(path)
    assert [a.label for a in experiment.arms] == ["flat", "reverse"] and experiment.control == "reverse"
    flat, reverse = (experiment.run_config(a) for a in experiment.arms)
    # the file's changes first (one level: the env's other keys stay), then the arm's; the steps the budget
    assert flat["env"] == {"realism": "noisy", "observe_weights": False} and flat["total_steps"] == 300
    assert flat["schedule"] == ARMS_BASE["schedule"]
    # a schedule path resolves from the experiment file's folder and is inlined
    assert reverse["schedule"] == REVERSE
    assert experiment.arm_configs["reverse"].schedule.total_steps == 300
    assert experiment.steps_after_last_evaluation == 0
    # init_from resolves from the experiment file's folder too (the base's from the base's); null removes it
    path = _arms_file(tmp_path, arms=[{"label": "scratch", "changes": {"init_from": None}},
                                      {"label": "other", "changes": {"init_from": "runs/other.zip"}},
                                      {"label": "base", "changes": {}}])
    (tmp_path / "configs" / "base.yaml").write_text(yaml.safe_dump({**ARMS_BASE, "init_from": "defend.zip"}))
    experiment = load_experiment(path)
    configs = experiment.arm_configs
    assert configs["scratch"].init_from is None
    assert configs["other"].init_from == tmp_path.resolve() / "runs" / "other.zip"
    assert configs["base"].init_from == tmp_path.resolve() / "configs" / "defend.zip"
    assert experiment.control == "scratch"
    assert merge_changes({"a": {"x": 1, "y": {"k": 1}}, "b": 1}, {"a": {"y": {}}, "b": None}) == {
        "a": {"x": 1, "y": {}}, "b": None}


@pytest.mark.parametrize(("changes", "message"), [
    ({"seeds": [1, 1]}, "seeds must be a non-empty list of distinct"),
    ({"steps": 0}, "steps must be a positive integer"),
    ({"teachers": [{"name": "none"}, {"name": "none"}]}, "teachers: labels must be distinct"),
    ({"teachers": [{"name": "oracle"}]}, "teachers: oracle: teacher.name must be one of"),
    ({"teachers": [{"name": "lp_ucb", "kwargs": {"gamma": 0.9}}]}, "teachers: lp_ucb: teacher.kwargs: "),
    ({"teachers": [{"name": "none", "colour": "red"}]}, r"unknown key teachers\[0\].colour"),
    ({"teachers": [{"name": "none", "label": "a b"}]}, r"teachers\[0\].label must be letters"),
    ({"runs": 3}, "unknown experiment key 'runs'"),
    ({"config": "configs/missing.yaml"}, "config: cannot read"),
    ({"control": "oracle"}, r"control must be the label of one of the teachers \['none', 'lp_abs'\]"),
    ({"arms": [{"label": "a"}]}, "exactly one of the keys 'arms' and 'teachers'"),
])
def test_bad_experiment_files_are_refused_before_any_run(tmp_path, changes, message):
    with pytest.raises(ExperimentError, match=message):
        load_experiment(_experiment_file(tmp_path, **changes))
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize(("changes", "message"), [
    ({"arms": []}, "arms must be a non-empty list"),
    ({"arms": [{"changes": {}}]}, r"arms\[0\] must be a mapping with a label"),
    ({"arms": [{"label": "a", "colour": "red"}]}, r"unknown key arms\[0\].colour; valid: label, changes"),
    ({"arms": [{"label": "a"}, {"label": "a"}]}, r"arms: labels must be distinct"),
    ({"arms": [{"label": "a/b"}]}, r"arms\[0\].label must be letters"),
    ({"arms": [{"label": "a", "changes": [1]}]}, r"arms\[0\].changes must be a mapping"),
    ({"arms": [{"label": "a", "changes": {"skill": "hit"}}]}, r"arms\[0\].changes.skill cannot change"),
    ({"arms": [{"label": "a", "changes": {"total_steps": 5}}]}, r"arms\[0\].changes.total_steps cannot change"),
    ({"arms": [{"label": "a", "changes": {"n_envs": 0}}]}, "arms: a: n_envs must be a positive integer"),
    ({"arms": [{"label": "a", "changes": {"colour": 1}}]}, "arms: a: unknown config key 'colour'"),
    ({"arms": [{"label": "a", "changes": {"schedule": "nowhere.yaml"}}]}, "cannot read schedule"),
    ({"control": "reversed"}, r"control must be the label of one of the arms \['flat', 'reverse'\]"),
    ({"changes": {"skill": "hit"}}, "changes.skill cannot change"),
])
def test_bad_arms_are_refused_naming_the_key(tmp_path, changes, message):
    with pytest.raises(ExperimentError, match=message):
        load_experiment(_arms_file(tmp_path, **changes))


def _crafted_runs(out):
    """Run folders of the arms file without training: evaluations (4 episodes each) and run.json starts."""
    runs = {("flat", 0): ([0, 2, 4], [(0, 300, 3.0)]), ("flat", 1): ([1, 1, 3], [(0, 200, 1.0), (200, None, None)]),
            ("reverse", 0): ([1, 1, 2, 4], [(0, 400, 2.0)]), ("reverse", 1): ([1, 1, 2], [(0, 300, 2.0)])}
    for (arm, seed), (successes, starts) in runs.items():
        folder = out / arm / f"s{seed}"
        folder.mkdir(parents=True)
        (folder / "evaluations.jsonl").write_text("".join(
            json.dumps({"num_timesteps": 100 * (k + 1), "success_rate": s / 4, "episodes": 4}) + "\n"
            for k, s in enumerate(successes)))
        records = [{"from_steps": a, **({} if b is None else {"end_steps": b, "wall_s": w})} for a, b, w in starts]
        (folder / "run.json").write_text(json.dumps({"name": arm, "seed": seed, "starts": records}))


def test_report_only_writes_the_results_json_and_the_report_rebuilds_from_it(tmp_path, capsys):
    path = _arms_file(tmp_path)
    _crafted_runs(tmp_path / "out")
    assert experiment_main([str(path), "--report-only", "--cores-estimate", "3"]) == 0
    printed = capsys.readouterr().out.splitlines()
    # speed over the runs whose every start has a wall time: (300 + 400 + 300) steps in (3 + 2 + 2) s; 4 runs of
    # 300 steps on 3 cores: 2 rounds of 300 / (1000 / 7) = 2.1 s
    assert printed[0] == ("scale: 143 env steps/s per run (over 3 runs); 4 runs of 300 steps take 0 min 04 s on 3 "
                          "cores (0 min 02 s a run, one run per core)")
    results = json.loads((tmp_path / "results" / "arms.json").read_text())
    assert results["command"].endswith("arms.yaml --steps 300") and results["control"] == "flat"
    flat, reverse = results["arms"]
    assert flat["config_sha256"] == hashlib.sha256((tmp_path / "out" / "flat.yaml").read_bytes()).hexdigest()
    assert flat["changes"] == {} and reverse["changes"] == {"schedule": "reverse.yaml"}
    assert flat["runs"][1] == {"seed": 1, "steps": [100, 200, 300], "success": [0.25, 0.25, 0.75],
                               "episodes": [4, 4, 4], "wall_s": 1.0, "trained_steps": 200, "wall_complete": False}
    assert reverse["runs"][0]["steps"] == [100, 200, 300, 400]
    # the statistics at the common steps (test_experiment_stats.py computes these by hand)
    statistics = results["statistics"]
    assert statistics["common_steps"] == [100, 200, 300]
    rev = statistics["arms"][1]
    assert (rev["final_success"], rev["area"], rev["verdict"]) == (0.5, 0.3125, HURTS)
    assert rev["final_difference"] == {"value": -0.375, "low": -0.5, "high": -0.25, "verdict": HURTS}
    estimate = scale_estimate(results, cores=3)
    assert (estimate.measured_runs, estimate.runs, estimate.total_s) == (3, 4, pytest.approx(4.2))
    # table and figure from the JSON alone, in another folder: the same table
    table = (tmp_path / "out" / RESULTS_TABLE).read_text()
    assert "| reverse | 2 | 0.500 [0.215, 0.785] (4/8) | 0.312 | -0.375 [-0.500, -0.250] |" in table
    assert "| flat | 1 | 300 | 0.750 | 200 | 0 min 01 s (incomplete) |" in table
    rebuilt = report_from_results(results, tmp_path / "rebuilt")
    assert [p.name for p in rebuilt] == [RESULTS_TABLE, SUCCESS_FIGURE]
    assert (tmp_path / "rebuilt" / RESULTS_TABLE).read_text() == table
    assert (tmp_path / "rebuilt" / SUCCESS_FIGURE).read_bytes()[:4] == b"\x89PNG"


def test_results_before_any_evaluation_say_why(tmp_path):
    experiment = load_experiment(_arms_file(tmp_path))
    results = collect_results(experiment)
    assert results["statistics"] is None and results["statistics_note"] == "no run has an evaluation yet"
    assert scale_estimate(results, cores=2) is None
    assert "No comparison yet: no run has an evaluation yet." in results_markdown(results)
    assert report_from_results(results, tmp_path / "report") == [tmp_path / "report" / RESULTS_TABLE]


def test_a_base_config_without_a_teacher_and_ray_missing(tmp_path, monkeypatch, capsys):
    path = _experiment_file(tmp_path)
    (tmp_path / "configs" / "base.yaml").write_text(yaml.safe_dump({k: v for k, v in BASE.items()
                                                                    if k != "teacher"}))
    with pytest.raises(ExperimentError, match="has no teacher section"):
        load_experiment(path)
    path = _experiment_file(tmp_path)
    # nothing listens on port 1: a clear line at once instead of Ray's minutes of retries
    assert experiment_main([str(path), "--ray", "127.0.0.1:1"]) == 2
    assert "cannot connect to Ray at '127.0.0.1:1'" in capsys.readouterr().err
    monkeypatch.setitem(sys.modules, "ray", None)  # import ray raises ImportError
    assert experiment_main([str(path), "--ray", "auto"]) == 2
    assert "--ray needs the 'ray' package" in capsys.readouterr().err


def test_a_slice_that_ends_between_evaluations_is_named(tmp_path, monkeypatch):
    path = _experiment_file(tmp_path, teachers=[{"name": "none"}])
    assert load_experiment(path, steps=320).steps_after_last_evaluation == 0
    between = load_experiment(path, steps=200)
    assert between.steps_after_last_evaluation == 40
    commands: list[list[str]] = []
    # the training subprocess itself is the end-to-end test's: here only its command line
    monkeypatch.setattr("curricula.experiment.run_command", lambda argv, log: commands.append(argv) or 0)
    lines: list[str] = []
    assert not run_experiment(between, echo=lines.append).failed
    out = tmp_path.resolve() / "out"
    assert commands == [[sys.executable, "-m", "curricula.cli", "train", "hit", "--config", str(out / "none.yaml"),
                         "--seed", "3", "--out", str(out / "none" / "s3"), "--steps", "200", "--no-progress"]]
    assert lines[0] == ("note: 200 steps end 40 steps after the runs' last evaluation; the comparison ends at the "
                        "evaluation at 160")


@pytest.mark.parametrize("name", sorted(p.name for p in (ROOT / "curricula" / "experiments").glob("*.yaml")))
def test_every_shipped_experiment_file_loads(name):
    experiment = load_experiment(ROOT / "curricula" / "experiments" / name)
    assert experiment.seeds == (0, 1, 2) and experiment.steps_after_last_evaluation == 0
    # the folder is runs/<name> (resolved: runs/<name> may be a link to a folder outside the work tree)
    assert experiment.out == (ROOT / "runs" / experiment.out.name).resolve()
    assert experiment.results_path.parent.name == "results"


def test_the_issue_33_experiments_compare_what_they_say():
    folder = ROOT / "curricula" / "experiments"
    defend = load_experiment(folder / "defend-schedule.yaml")
    assert [a.label for a in defend.arms] == ["flat", "reverse"] and defend.control == "flat"
    reverse = defend.arm_configs["reverse"].schedule
    # the seed's reverse schedule at twice its length, stage 3 throughout like the recipe's flat one
    assert reverse.total_steps == defend.steps == 600_000
    assert [(p.start, p.target) for p in reverse.phases] == [
        ("hard", None), ("hard", "easy"), ("easy", None), ("easy", "medium"), ("medium", None), ("medium", "hard"),
        ("hard", None)]
    assert {reverse.at(s).reward_stage for s in range(0, 600_000, 10_000)} == {3}
    counter = load_experiment(folder / "counter-init.yaml")
    assert counter.control == "from_scratch" and counter.arm_configs["from_scratch"].init_from is None
    assert counter.arm_configs["from_defend"].init_from.name == "model.zip"
    hit = load_experiment(folder / "hit-teachers-scratch.yaml")
    old = load_experiment(folder / "hit-teachers.yaml")
    assert [a.label for a in hit.arms] == [a.label for a in old.arms] and hit.control == "none"
    assert {label: (c.teacher.name, c.teacher.kwargs, c.teacher.smoothing) for label, c in hit.arm_configs.items()} \
        == {label: (c.teacher.name, c.teacher.kwargs, c.teacher.smoothing) for label, c in old.arm_configs.items()}
    assert hit.arm_configs["none"].action.interface == "ee_velocity"
