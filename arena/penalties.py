"""Penalty points and deployability (docs/arena.md): one accounting module for tasks and matches.

An *episode* is a task episode, or a 500-step block of a match. Within an episode every constraint kind costs
its points at most once; computation time costs 0.5 / 1 / 2 points by the slowest (and the mean) step. Points
are summed over all episodes of an evaluation; the total decides the deployability class.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

#: points for a kind violated at least once in an episode
KIND_POINTS: dict[str, float] = {"joint_pos": 2.0, "joint_vel": 1.0, "ee": 3.0, "link": 3.0}
COMPUTATION_KIND = "computation_time"
DEPLOYABLE_MAX = 500.0
IMPROVABLE_MAX = 1500.0
MATCH_BLOCK_STEPS = 500
#: a match win needs the winner's penalty at most 1.5 x (45,000 / 500) = 135 points
MATCH_PENALTY_LIMIT = 135.0


def computation_time_points(step_times_s: np.ndarray | list[float]) -> float:
    """Points for one episode's measured agent step times (seconds)."""
    t = np.asarray(step_times_s, dtype=float)
    if t.size == 0:
        return 0.0
    worst, mean = float(t.max()), float(t.mean())
    if worst > 0.2 or mean > 0.02:
        return 2.0
    if worst > 0.1:
        return 1.0
    if worst > 0.02:
        return 0.5
    return 0.0


def deployability_class(total_points: float) -> str:
    """'deployable' (<= 500), 'improvable' (<= 1500) or 'non-deployable'."""
    if total_points <= DEPLOYABLE_MAX:
        return "deployable"
    if total_points <= IMPROVABLE_MAX:
        return "improvable"
    return "non-deployable"


@dataclass
class KindReport:
    """Per-kind totals over an evaluation."""

    points: float = 0.0
    episodes_violated: int = 0
    steps_violated: int = 0
    worst_value: float = float("-inf")


@dataclass
class PenaltyAccount:
    """Accumulates violations step by step, closes episodes, and reports points per kind and the class.

    ``record_step`` takes the worst constraint value of each kind (> 0 = violated, see
    :meth:`arena.constraints.ConstraintList.worst_by_kind`) and optionally the agent's step time in seconds.
    """

    kinds: tuple[str, ...] = tuple(KIND_POINTS)
    reports: dict[str, KindReport] = field(default_factory=dict)
    episodes: int = 0
    episode_points: list[float] = field(default_factory=list)
    _violated: set[str] = field(default_factory=set)
    _times: list[float] = field(default_factory=list)
    _steps_in_episode: int = 0

    def __post_init__(self) -> None:
        for k in (*self.kinds, COMPUTATION_KIND):
            self.reports.setdefault(k, KindReport())

    def record_step(self, worst_by_kind: dict[str, float], step_time_s: float | None = None) -> list[str]:
        """Record one control step; returns the kinds violated in it."""
        violated = []
        for kind, value in worst_by_kind.items():
            rep = self.reports[kind]
            rep.worst_value = max(rep.worst_value, value)
            if value > 0.0:
                rep.steps_violated += 1
                self._violated.add(kind)
                violated.append(kind)
        if step_time_s is not None:
            self._times.append(step_time_s)
        self._steps_in_episode += 1
        return violated

    def end_episode(self) -> float:
        """Close the current episode (or match block); returns its points."""
        points = 0.0
        for kind in self._violated:
            rep = self.reports[kind]
            rep.points += KIND_POINTS[kind]
            rep.episodes_violated += 1
            points += KIND_POINTS[kind]
        time_points = computation_time_points(self._times)
        if time_points > 0:
            rep = self.reports[COMPUTATION_KIND]
            rep.points += time_points
            rep.episodes_violated += 1
            points += time_points
        if self._times:
            rep = self.reports[COMPUTATION_KIND]
            rep.worst_value = max(rep.worst_value, max(self._times))
        self.episodes += 1
        self.episode_points.append(points)
        self._violated = set()
        self._times = []
        self._steps_in_episode = 0
        return points

    @property
    def open_kinds(self) -> list[str]:
        """Kinds violated so far in the open episode (block)."""
        return sorted(self._violated)

    @property
    def open_steps(self) -> int:
        """Steps recorded since the last closed episode."""
        return self._steps_in_episode

    @property
    def total_points(self) -> float:
        return float(sum(r.points for r in self.reports.values()))

    @property
    def deployability(self) -> str:
        return deployability_class(self.total_points)

    def points_by_kind(self) -> dict[str, float]:
        return {k: r.points for k, r in self.reports.items()}

    def merge(self, other: PenaltyAccount) -> None:
        """Add another account's closed episodes (e.g. from a parallel worker)."""
        for k, r in other.reports.items():
            mine = self.reports.setdefault(k, KindReport())
            mine.points += r.points
            mine.episodes_violated += r.episodes_violated
            mine.steps_violated += r.steps_violated
            mine.worst_value = max(mine.worst_value, r.worst_value)
        self.episodes += other.episodes
        self.episode_points.extend(other.episode_points)

    def report(self) -> dict:
        """A JSON-ready per-kind violation report."""
        return {
            "episodes": self.episodes,
            "total_points": self.total_points,
            "deployability": self.deployability,
            "kinds": {k: {"points": r.points, "episodes_violated": r.episodes_violated,
                          "steps_violated": r.steps_violated,
                          "worst_value": None if r.worst_value == float("-inf") else r.worst_value}
                      for k, r in self.reports.items()},
        }
