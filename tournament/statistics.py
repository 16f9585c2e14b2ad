"""Match statistics summed per participant, and the table that shows them (``airhockey match``, ``leaderboard``).

A game's statistics are ``arena.match.MatchStatistics.summary`` (stored with the game as ``GameResult.stats``; side 1
is the home agent). :func:`participant_statistics` sums one agent's sides over its games: counts are added, shot
speeds pooled (so the median shot speed is over all its shots), possession shares are recomputed from the summed
steps, and step times are the median of the games' medians, the largest p99 and the largest maximum. Games without
statistics (an agent failed to build, or stored before statistics were kept) are left out; ``games`` says how many
were counted, and the per-game figures divide by it.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from dataclasses import asdict, dataclass, field, fields
from typing import Any

import numpy as np
from rich.table import Table

from arena.match import SideStatistics
from tournament.results import GameResult

#: the per-side counts that are summed over games: the integer fields of the referee's per-side statistics
COUNTS = tuple(f.name for f in fields(SideStatistics) if f.type == "int")


@dataclass
class ParticipantStatistics:
    """One agent's statistics over ``games`` games (docs/tournament.md, "Match statistics")."""

    games: int = 0
    steps: int = 0
    moving_steps: int = 0
    touches: int = 0
    shots: int = 0
    shots_on_target: int = 0
    shots_on_target_faced: int = 0
    saves: int = 0
    goals_from_shots: int = 0
    own_goals: int = 0
    other_goals: int = 0
    fault_points: int = 0
    faults: int = 0
    stuck_resets: int = 0
    own_half_steps: int = 0
    moving_steps_in_opponent_half: int = 0
    shot_speeds: list[float] = field(default_factory=list)
    step_ms_medians: list[float] = field(default_factory=list)
    step_ms_p99: float = 0.0
    step_ms_max: float = 0.0
    penalty_points_by_kind: dict[str, float] = field(default_factory=dict)

    def add(self, side: dict[str, Any], game: dict[str, Any]) -> None:
        """Add one game: ``side`` is this agent's entry of ``game["sides"]``."""
        self.games += 1
        self.steps += int(game["steps"])
        self.moving_steps += int(game["moving_steps"])
        for key in COUNTS:
            setattr(self, key, getattr(self, key) + int(side[key]))
        self.shot_speeds += [float(v) for v in side["shot_speeds"]]
        self.step_ms_medians.append(float(side["step_ms_median"]))
        self.step_ms_p99 = max(self.step_ms_p99, float(side["step_ms_p99"]))
        self.step_ms_max = max(self.step_ms_max, float(side["step_ms_max"]))
        for kind, points in side["penalty_points_by_kind"].items():
            self.penalty_points_by_kind[kind] = self.penalty_points_by_kind.get(kind, 0.0) + float(points)

    def per_game(self, count: int) -> float:
        return count / self.games if self.games else 0.0

    @property
    def on_target_share(self) -> float:
        """Shots on target over shots (0 without shots)."""
        return self.shots_on_target / self.shots if self.shots else 0.0

    @property
    def save_share(self) -> float:
        """Saves over the opponents' shots on target it faced (0 when it faced none)."""
        return self.saves / self.shots_on_target_faced if self.shots_on_target_faced else 0.0

    @property
    def own_half_share(self) -> float:
        return self.own_half_steps / self.steps if self.steps else 0.0

    @property
    def opponent_half_share_moving(self) -> float:
        return self.moving_steps_in_opponent_half / self.moving_steps if self.moving_steps else 0.0

    @property
    def fastest_shot(self) -> float:
        return max(self.shot_speeds, default=0.0)

    @property
    def median_shot_speed(self) -> float:
        return float(np.median(self.shot_speeds)) if self.shot_speeds else 0.0

    @property
    def step_ms_median(self) -> float:
        return float(np.median(self.step_ms_medians)) if self.step_ms_medians else 0.0

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: the sums, the per-game and share figures; the pooled shot speeds and per-game step-time
        medians are summarised, not listed."""
        d = asdict(self)
        del d["shot_speeds"], d["step_ms_medians"]
        d.update(shots_per_game=self.per_game(self.shots), touches_per_game=self.per_game(self.touches),
                 own_goals_per_game=self.per_game(self.own_goals), on_target_share=self.on_target_share,
                 save_share=self.save_share, own_half_share=self.own_half_share,
                 opponent_half_share_moving=self.opponent_half_share_moving, fastest_shot=self.fastest_shot,
                 median_shot_speed=self.median_shot_speed, step_ms_median=self.step_ms_median)
        return d


def side_of(result: GameResult, agent: str) -> int:
    """0 for the home agent, 1 for the away agent (the index into ``stats["sides"]``)."""
    if agent == result.home:
        return 0
    if agent == result.away:
        return 1
    raise ValueError(f"game {result.index}: {agent!r} played neither side ({result.home!r} vs {result.away!r})")


def participant_statistics(results: Iterable[GameResult], agent: str) -> ParticipantStatistics:
    """``agent``'s statistics summed over its games in ``results`` that have statistics."""
    total = ParticipantStatistics()
    for r in results:
        if agent in (r.home, r.away) and r.stats:
            total.add(r.stats["sides"][side_of(r, agent)], r.stats)
    return total


def game_statistics(stats: dict[str, Any]) -> tuple[ParticipantStatistics, ParticipantStatistics]:
    """One game's statistics (a ``MatchStatistics.summary``) as the two sides' :class:`ParticipantStatistics`."""
    home, away = ParticipantStatistics(), ParticipantStatistics()
    home.add(stats["sides"][0], stats)
    away.add(stats["sides"][1], stats)
    return home, away


def _percent(share: float) -> str:
    return f"{100.0 * share:.0f}"


def _penalties(by_kind: dict[str, float]) -> str:
    shown = [f"{kind} {points:g}" for kind, points in sorted(by_kind.items()) if points]
    return ", ".join(shown) or "-"


#: the statistics shown per agent: (label, the figure of a ParticipantStatistics with games); the CLI's table and
#: the HTML report use them
FIGURES: tuple[tuple[str, Callable[[ParticipantStatistics], str]], ...] = (
    ("games", lambda s: str(s.games)),
    ("touches", lambda s: f"{s.per_game(s.touches):.1f}"),
    ("shots", lambda s: f"{s.per_game(s.shots):.1f}"),
    ("on target %", lambda s: _percent(s.on_target_share) if s.shots else "-"),
    ("saves % (on target)", lambda s: _percent(s.save_share) if s.shots_on_target_faced else "-"),
    ("goals from shots", lambda s: f"{s.per_game(s.goals_from_shots):.2f}"),
    ("own goals", lambda s: f"{s.per_game(s.own_goals):.2f}"),
    ("other goals", lambda s: f"{s.per_game(s.other_goals):.2f}"),
    ("fault points won", lambda s: f"{s.per_game(s.fault_points):.2f}"),
    ("faults", lambda s: f"{s.per_game(s.faults):.2f}"),
    ("stuck (own half)", lambda s: f"{s.per_game(s.stuck_resets):.1f}"),
    ("puck on own half %", lambda s: _percent(s.own_half_share)),
    ("opp. half, moving %", lambda s: _percent(s.opponent_half_share_moving)),
    ("fastest shot m/s", lambda s: f"{s.fastest_shot:.2f}" if s.shots else "-"),
    ("median shot m/s", lambda s: f"{s.median_shot_speed:.2f}" if s.shots else "-"),
    ("step ms med/p99/max", lambda s: f"{s.step_ms_median:.2f}/{s.step_ms_p99:.2f}/{s.step_ms_max:.1f}"),
    ("penalty by kind", lambda s: _penalties(s.penalty_points_by_kind)),
)


def figure_cells(stats: ParticipantStatistics) -> list[str]:
    """The :data:`FIGURES` of one agent, "-" throughout when it has no game with statistics."""
    return [shown(stats) if stats.games else "-" for _, shown in FIGURES]


def statistics_table(rows: Sequence[tuple[str, ParticipantStatistics]], title: str = "Statistics per game") -> Table:
    """A rich table with one column per (name, statistics) and one line per figure (:data:`FIGURES`, per game):
    counts, shares in %, shot speeds, step times, penalty points by kind."""
    table = Table(title=title)
    table.add_column("per game", justify="left", no_wrap=True)
    for name, _ in rows:
        table.add_column(name, justify="right")
    columns = [figure_cells(stats) for _, stats in rows]
    for k, (label, _) in enumerate(FIGURES):
        table.add_row(label, *[cells[k] for cells in columns])
    return table


def statistics_tables(rows: Sequence[tuple[str, ParticipantStatistics]], title: str, width: int) -> list[Table]:
    """:func:`statistics_table` split into as few tables as keep every column within ``width`` characters (a
    league of many agents gets several tables of the same lines, agents in the given order)."""
    label = max(len(name) for name, _ in FIGURES) + 3
    tables: list[Table] = []
    chunk: list[tuple[str, ParticipantStatistics]] = []
    used = label + 1
    for name, stats in rows:
        column = max(len(name), *(len(cell) for cell in figure_cells(stats))) + 3
        if chunk and used + column > width:
            tables.append(statistics_table(chunk, title))
            chunk, used = [], label + 1
        chunk.append((name, stats))
        used += column
    if chunk or not tables:
        tables.append(statistics_table(chunk, title))
    return tables
