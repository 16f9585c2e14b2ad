"""Manual curricula: named task classes of initial-state ranges, and schedules of phases over environment steps.

A *task class* is a named set of :class:`arena.tasks.TaskRanges` changes (e.g. ``easy``: slow pucks near our goal).
A *schedule* is a list of phases, each ``steps`` environment steps long, that either holds one class or moves from
one class to another. A move follows the seed's sigmoid (thesis Eq. 5.3): the bounds go from ``c_init`` to
``c_target`` as ``c = c_init + (c_target - c_init) * s(f)``, where f in [0, 1] is the progress through the phase
and ``s(f) = (sigma(k (2 f - 1)) - sigma(-k)) / (sigma(k) - sigma(-k))`` with ``k = 4.5``: the logistic curve from
-4.5 to +4.5 (the seed's constant), rescaled so that the move starts exactly at ``c_init`` and ends exactly at
``c_target``. Each phase may also set the reward stage (the seed's steps 1/2/3, see :data:`REWARD_STAGES`).

Schedules are read from YAML::

    classes:
      easy: {x: [0.5, 0.65], speed: [1.0, 1.5], angle: [-0.1, 0.1]}
      hard: {}                      # no changes: the task's challenge distribution
    phases:
      - {hold: hard, steps: 20000, reward_stage: 1}
      - {move: [hard, easy], steps: 5000}
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from arena.tasks.ranges import TaskRanges, default_ranges
from arena.yaml_files import read_yaml

#: the seed's sigmoid span (thesis Eq. 5.3): the logistic curve is followed from -4.5 to +4.5
SIGMOID_SPAN = 4.5
#: the seed's reward stages (prior art "curriculum_learning_step1/2/3"): 1 = the shaped outcome alone, 2 = plus the
#: conceded-goal penalty, 3 = plus the constraint slack weighted by penalty points
REWARD_STAGES = (1, 2, 3)
#: the range fields a task class may set (pairs), and the ones interpolated during a move
RANGE_FIELDS = ("x", "y", "speed", "angle", "spin", "x_alt", "y_alt")


class ScheduleError(ValueError):
    """A schedule or task class that cannot be used (the message names the entry)."""


def sigmoid_progress(fraction: float, span: float = SIGMOID_SPAN) -> float:
    """The share of a move done after ``fraction`` of its steps: 0 at 0, 1 at 1, monotone, 0.5 at the middle."""
    f = min(max(float(fraction), 0.0), 1.0)

    def sigma(x: float) -> float:
        return 1.0 / (1.0 + math.exp(-x))

    lo, hi = sigma(-span), sigma(span)
    return (sigma(span * (2.0 * f - 1.0)) - lo) / (hi - lo)


def interpolate_ranges(start: TaskRanges, target: TaskRanges, share: float) -> TaskRanges:
    """The ranges ``share`` of the way from ``start`` to ``target`` (every bound moves linearly in ``share``)."""
    changes: dict[str, Any] = {}
    for name in RANGE_FIELDS:
        a, b = getattr(start, name), getattr(target, name)
        if a is None or b is None:
            if a != b:
                raise ScheduleError(f"cannot move range {name!r} between a class that has it and one that does not")
            continue
        changes[name] = (a[0] + share * (b[0] - a[0]), a[1] + share * (b[1] - a[1]))
    if start.y_abs != target.y_abs:
        raise ScheduleError("cannot move between classes that differ in y_abs")
    changes["p_first"] = start.p_first + share * (target.p_first - start.p_first)
    return start.with_changes(**changes)


@dataclass(frozen=True)
class Phase:
    """``steps`` environment steps holding class ``start`` (``target`` None) or moving from ``start`` to ``target``;
    ``reward_stage`` (1, 2, 3) or None to keep the stage of the phase before."""

    start: str
    steps: int
    target: str | None = None
    reward_stage: int | None = None


@dataclass(frozen=True)
class CurriculumPoint:
    """What the schedule prescribes at one step: the ranges, the reward stage, the phase and the share moved."""

    ranges: TaskRanges
    reward_stage: int
    phase: int
    share: float


class Schedule:
    """Task classes and phases for one task and robot; :meth:`at` says what applies at a given step.

    After the last phase, its end point holds. Phases are validated when built: known classes, positive integer
    lengths, reward stages in :data:`REWARD_STAGES`.
    """

    def __init__(self, task: str, robot: str, classes: Mapping[str, Mapping[str, Any]], phases: list[Phase],
                 initial_reward_stage: int = 3) -> None:
        base = default_ranges(task, robot)
        self.task, self.robot = task, robot
        self.classes: dict[str, TaskRanges] = {}
        for name, changes in classes.items():
            if not isinstance(changes, Mapping):
                raise ScheduleError(f"task class {name!r} must be a mapping of ranges, got {changes!r}")
            try:
                self.classes[name] = base.with_changes(**{k: _as_range(k, v) for k, v in changes.items()})
            except (TypeError, ValueError) as exc:
                raise ScheduleError(f"task class {name!r}: {exc}") from None
        if not phases:
            raise ScheduleError("a schedule needs at least one phase")
        if initial_reward_stage not in REWARD_STAGES:
            raise ScheduleError(f"initial_reward_stage must be one of {REWARD_STAGES}, got {initial_reward_stage!r}")
        for i, phase in enumerate(phases):
            for name in (phase.start, phase.target):
                if name is not None and name not in self.classes:
                    raise ScheduleError(f"phase {i}: unknown task class {name!r}; known: {sorted(self.classes)}")
            if isinstance(phase.steps, bool) or not isinstance(phase.steps, int) or phase.steps < 1:
                raise ScheduleError(f"phase {i}: steps must be a positive integer, got {phase.steps!r}")
            if phase.reward_stage is not None and phase.reward_stage not in REWARD_STAGES:
                raise ScheduleError(f"phase {i}: reward_stage must be one of {REWARD_STAGES}, got "
                                    f"{phase.reward_stage!r}")
            if phase.target is not None:  # fails now, not mid-training, if the two classes cannot be interpolated
                interpolate_ranges(self.classes[phase.start], self.classes[phase.target], 0.5)
        self.phases = list(phases)
        self.initial_reward_stage = initial_reward_stage
        #: first step of each phase, and the end of the schedule
        self.boundaries = [0]
        for phase in self.phases:
            self.boundaries.append(self.boundaries[-1] + phase.steps)

    @property
    def total_steps(self) -> int:
        return self.boundaries[-1]

    def phase_index(self, step: int) -> int:
        """The phase that step ``step`` (0-based) falls in; the last phase after the end."""
        if step < 0:
            raise ValueError(f"step must be >= 0, got {step}")
        for i in range(len(self.phases)):
            if step < self.boundaries[i + 1]:
                return i
        return len(self.phases) - 1

    def at(self, step: int) -> CurriculumPoint:
        i = self.phase_index(step)
        phase = self.phases[i]
        stage = self.initial_reward_stage
        for earlier in self.phases[: i + 1]:
            stage = earlier.reward_stage if earlier.reward_stage is not None else stage
        if phase.target is None:
            return CurriculumPoint(self.classes[phase.start], stage, i, 0.0)
        fraction = (step - self.boundaries[i]) / phase.steps
        share = sigmoid_progress(fraction)
        return CurriculumPoint(interpolate_ranges(self.classes[phase.start], self.classes[phase.target], share),
                               stage, i, share)

    @classmethod
    def from_mapping(cls, task: str, robot: str, raw: Mapping[str, Any]) -> Schedule:
        """Build from the YAML form (see the module docstring); errors name the offending entry."""
        if not isinstance(raw, Mapping):
            raise ScheduleError(f"a schedule must be a mapping with 'classes' and 'phases', got {raw!r}")
        unknown = set(raw) - {"classes", "phases", "initial_reward_stage"}
        if unknown:
            raise ScheduleError(f"unknown schedule key {sorted(unknown)[0]!r}; valid: classes, phases, "
                                "initial_reward_stage")
        classes = raw.get("classes") or {}
        raw_phases = raw.get("phases")
        if not isinstance(classes, Mapping):
            raise ScheduleError("schedule 'classes' must be a mapping of class name -> ranges")
        if not isinstance(raw_phases, list):
            raise ScheduleError("schedule 'phases' must be a list")
        phases = []
        for i, entry in enumerate(raw_phases):
            if not isinstance(entry, Mapping) or ("hold" in entry) == ("move" in entry):
                raise ScheduleError(f"phase {i} needs exactly one of 'hold: CLASS' or 'move: [FROM, TO]', got "
                                    f"{entry!r}")
            extra = set(entry) - {"hold", "move", "steps", "reward_stage"}
            if extra:
                raise ScheduleError(f"phase {i}: unknown key {sorted(extra)[0]!r}")
            if "hold" in entry:
                start, target = entry["hold"], None
            else:
                move = entry["move"]
                if not isinstance(move, list) or len(move) != 2:
                    raise ScheduleError(f"phase {i}: 'move' must be [FROM, TO], got {move!r}")
                start, target = move
            phases.append(Phase(start=start, target=target, steps=entry.get("steps"),
                                reward_stage=entry.get("reward_stage")))
        return cls(task, robot, classes, phases, raw.get("initial_reward_stage", 3))

    @classmethod
    def from_yaml(cls, task: str, robot: str, path: str | Path) -> Schedule:
        return cls.from_mapping(task, robot, read_yaml(path, "schedule", ScheduleError))


def _as_range(name: str, value: Any) -> Any:
    """YAML lists become the tuples TaskRanges holds; scalars (y_abs, p_first) pass through."""
    return tuple(value) if name in RANGE_FIELDS and isinstance(value, list) else value
