"""The experiment runner: every (teacher, seed) a training subprocess; finished runs are skipped, unfinished ones
resumed; the report (figures and the table of final success); the file's errors."""

from __future__ import annotations

import json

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
    ExperimentError,
    load_experiment,
    plan_runs,
    results_table,
    run_experiment,
)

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


def _experiment_file(tmp_path, **changes):
    (tmp_path / "configs").mkdir(exist_ok=True)
    (tmp_path / "configs" / "base.yaml").write_text(yaml.safe_dump(BASE))
    experiment = {"config": "configs/base.yaml", "steps": 160, "seeds": [3], "out": "out",
                  "teachers": [{"name": "none"}, {"name": "lp_ucb", "kwargs": {"absolute": True}, "label": "lp_abs"}],
                  **changes}
    path = tmp_path / "exp.yaml"
    path.write_text(yaml.safe_dump(experiment))
    return path


def _starts(run_dir):
    return [(s["from_steps"], s["end_steps"]) for s in json.loads((run_dir / "run.json").read_text())["starts"]]


def test_runs_are_trained_then_skipped_when_finished_and_resumed_when_short(tmp_path):
    path = _experiment_file(tmp_path, teachers=[{"name": "none"}])
    experiment = load_experiment(path)
    assert [(s.label, s.seed, status) for s, status in plan_runs(experiment)] == [("none", 3, FRESH)]
    first = run_experiment(experiment, echo=lambda _: None)
    assert not first.failed and len(first.ran) == 1
    out = tmp_path / "out"
    assert _starts(out / "none" / "s3") == [(0, 160)]
    # a second teacher and more steps: the first run resumes from its checkpoint while the new one starts
    path = _experiment_file(tmp_path)
    longer = load_experiment(path, steps=320)
    assert [status for _, status in plan_runs(longer)] == [RESUME, FRESH]
    assert experiment_main([str(path), "--steps", "320", "--jobs", "2"]) == 0
    assert _starts(out / "none" / "s3") == [(0, 160), (160, 320)] and _starts(out / "lp_abs" / "s3") == [(0, 320)]
    # each label's config is the base one with its teacher, and names the runs' group
    written = yaml.safe_load((out / "lp_abs.yaml").read_text())
    assert written["teacher"]["name"] == "lp_ucb" and written["teacher"]["kwargs"] == {"absolute": True}
    assert json.loads((out / "lp_abs" / "s3" / "run.json").read_text())["name"] == "lp_abs"
    # the same steps again: nothing to do
    again = run_experiment(longer, echo=lambda _: None)
    assert len(again.skipped) == 2 and not again.ran and not again.failed
    assert {status for _, status in plan_runs(longer)} == {FINISHED}
    # the report: the figures and the table of the last evaluations (one episode of one seed per teacher)
    assert all((out / name).read_bytes()[:4] == b"\x89PNG" for name in (EVALUATION_FIGURE, CHOICES_FIGURE))
    table = (out / RESULTS_TABLE).read_text()
    assert table.endswith(results_table(longer))
    rows = [line for line in table.splitlines() if line.startswith(("| none", "| lp_abs"))]
    assert len(rows) == 2 and all(row.split(" | ")[1] == "1" and "/1)" in row and "at 320" in row for row in rows)


@pytest.mark.parametrize(("changes", "message"), [
    ({"seeds": [1, 1]}, "seeds must be a non-empty list of distinct"),
    ({"steps": 0}, "steps must be a positive integer"),
    ({"teachers": [{"name": "none"}, {"name": "none"}]}, "labels must be distinct"),
    ({"teachers": [{"name": "oracle"}]}, "teachers: oracle: teacher.name must be one of"),
    ({"teachers": [{"name": "lp_ucb", "kwargs": {"gamma": 0.9}}]}, "teachers: lp_ucb: teacher.kwargs: "),
    ({"teachers": [{"name": "none", "colour": "red"}]}, r"unknown key teachers\[0\].colour"),
    ({"teachers": [{"name": "none", "label": "a b"}]}, r"teachers\[0\].label must be letters"),
    ({"runs": 3}, "unknown experiment key 'runs'"),
    ({"config": "configs/missing.yaml"}, "config: cannot read"),
])
def test_bad_experiment_files_are_refused_before_any_run(tmp_path, changes, message):
    with pytest.raises(ExperimentError, match=message):
        load_experiment(_experiment_file(tmp_path, **changes))
    assert not (tmp_path / "out").exists()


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
    monkeypatch.setitem(__import__("sys").modules, "ray", None)  # import ray raises ImportError
    assert experiment_main([str(path), "--ray", "auto"]) == 2
    assert "--ray needs the 'ray' package" in capsys.readouterr().err


def test_a_slice_that_ends_between_evaluations_is_named(tmp_path):
    path = _experiment_file(tmp_path, teachers=[{"name": "none"}])
    assert load_experiment(path, steps=320).steps_after_last_evaluation == 0
    between = load_experiment(path, steps=200)
    assert between.steps_after_last_evaluation == 40
    lines: list[str] = []
    assert not run_experiment(between, echo=lines.append).failed
    assert lines[0] == ("note: 200 steps end 40 steps after the runs' last evaluation (every 160); the results "
                        "table shows the evaluation at 160")

