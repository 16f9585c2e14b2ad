"""Schedule maths: the sigmoid of the moves, phase boundaries, interpolated ranges and YAML validation."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from arena.tasks.ranges import DEFEND
from curricula.schedule import Phase, Schedule, ScheduleError, interpolate_ranges, sigmoid_progress

SCHEDULES = Path(__file__).resolve().parents[2] / "curricula" / "schedules"
CLASSES = {"easy": {"x": [0.7, 0.9], "speed": [1.0, 2.0]}, "hard": {}}


def test_sigmoid_endpoints_middle_and_monotone():
    assert sigmoid_progress(0.0) == 0.0 and sigmoid_progress(1.0) == 1.0
    assert sigmoid_progress(0.5) == pytest.approx(0.5, abs=1e-15)
    values = [sigmoid_progress(f) for f in np.linspace(0.0, 1.0, 101)]
    assert all(b > a for a, b in zip(values, values[1:], strict=False))
    # the logistic shape: a slow start (under 2 % of the move in the first tenth), fastest in the middle
    assert sigmoid_progress(0.1) < 0.02
    assert sigmoid_progress(0.55) - sigmoid_progress(0.45) > 5 * (sigmoid_progress(0.1) - sigmoid_progress(0.0))
    assert sigmoid_progress(-3.0) == 0.0 and sigmoid_progress(7.0) == 1.0


def test_phase_boundaries_and_reward_stages():
    schedule = Schedule("defend", "iiwa14", CLASSES, [Phase("hard", 100, reward_stage=1),
                                                      Phase("hard", 50, target="easy"),
                                                      Phase("easy", 30, reward_stage=2)])
    assert schedule.boundaries == [0, 100, 150, 180] and schedule.total_steps == 180
    assert [schedule.phase_index(s) for s in (0, 99, 100, 149, 150, 179, 10_000)] == [0, 0, 1, 1, 2, 2, 2]
    assert schedule.at(99).ranges == DEFEND and schedule.at(99).reward_stage == 1
    assert schedule.at(100).ranges == DEFEND and schedule.at(100).share == 0.0
    assert schedule.at(125).share == pytest.approx(0.5, abs=1e-15)
    assert schedule.at(149).reward_stage == 1  # a move keeps the stage of the phase before
    end = schedule.at(150)
    assert end.ranges.x == (0.7, 0.9) and end.ranges.speed == (1.0, 2.0) and end.reward_stage == 2
    assert end.ranges.angle == DEFEND.angle  # a class changes only what it names
    with pytest.raises(ValueError, match="step"):
        schedule.phase_index(-1)


def test_interpolated_bounds():
    easy = DEFEND.with_changes(x=(0.7, 0.9), speed=(1.0, 2.0))
    half = interpolate_ranges(DEFEND, easy, 0.5)
    assert half.x == pytest.approx((0.495, 0.775)) and half.speed == pytest.approx((1.0, 2.5))
    assert interpolate_ranges(DEFEND, easy, 0.0) == DEFEND
    assert interpolate_ranges(DEFEND, easy, 1.0) == easy


def test_shipped_reverse_schedule():
    schedule = Schedule.from_yaml("defend", "iiwa14", SCHEDULES / "defend-reverse.yaml")
    holds = [(p.start, p.target) for p in schedule.phases]
    assert holds == [("hard", None), ("hard", "easy"), ("easy", None), ("easy", "medium"), ("medium", None),
                     ("medium", "hard"), ("hard", None)]
    assert schedule.at(0).ranges == DEFEND and schedule.at(schedule.total_steps).ranges == DEFEND
    assert [schedule.at(b).reward_stage for b in schedule.boundaries[:-1]] == [1, 1, 1, 2, 2, 3, 3]


@pytest.mark.parametrize("raw, message", [
    ({"classes": CLASSES, "phases": [{"hold": "expert", "steps": 10}]}, "unknown task class 'expert'"),
    ({"classes": CLASSES, "phases": [{"hold": "easy", "steps": 0}]}, "positive integer"),
    ({"classes": CLASSES, "phases": [{"hold": "easy", "move": ["easy", "hard"], "steps": 5}]}, "exactly one"),
    ({"classes": CLASSES, "phases": [{"move": ["easy"], "steps": 5}]}, r"\[FROM, TO\]"),
    ({"classes": CLASSES, "phases": [{"hold": "easy", "steps": 5, "reward_stage": 4}]}, "reward_stage"),
    ({"classes": {"easy": {"x": [0.9, 0.7]}}, "phases": [{"hold": "easy", "steps": 5}]}, "inverted"),
    ({"classes": {"easy": {"z": [0.0, 1.0]}}, "phases": [{"hold": "easy", "steps": 5}]}, "unknown task range"),
    ({"classes": CLASSES, "phases": []}, "at least one phase"),
    ({"classes": CLASSES, "phases": [{"hold": "easy", "steps": 5}], "speed": 3}, "unknown schedule key"),
])
def test_bad_schedules_are_refused(raw, message):
    with pytest.raises(ScheduleError, match=message):
        Schedule.from_mapping("defend", "iiwa14", raw)


def test_malformed_yaml_file(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("classes: {easy: [\nphases: -")
    with pytest.raises(ScheduleError, match="malformed YAML"):
        Schedule.from_yaml("defend", "iiwa14", bad)
    with pytest.raises(ScheduleError, match="cannot read"):
        Schedule.from_yaml("defend", "iiwa14", tmp_path / "missing.yaml")
