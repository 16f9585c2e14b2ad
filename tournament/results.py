"""The outcome of one tournament game, and the rules that turn scores, penalties and faults into a result.

Result rule (the challenge's; docs/tournament.md): the agent with the higher score wins only if its own penalty for
the game is at most :data:`arena.penalties.MATCH_PENALTY_LIMIT` (135 points = 1.5 x 90 blocks); otherwise the game
is a draw.

Forfeit rule (this project's, applied by the game function through :func:`forfeit_result`): an agent whose process
fails during a game (fails to build, raises, exceeds the hard time limit, dies, or returns a NaN/inf action or one of
the wrong shape) loses that game, however the penalties stand. The forfeiting agent's score is set to 0 and its
opponent's to max(3, the opponent's score so far) (:data:`FORFEIT_GOALS`), the same rule as ``arena.match``'s. The
forfeit counts in the agent's ``forfeits`` column. If both agents fail in the same game, it is a 0-0 draw and both
forfeits are counted (``forfeit`` is then ``"both"`` and the reason names both agents). Penalties accumulated before
the fault are kept as they were measured.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Any

from arena.match import decide_result as arena_decide_result

#: the least score the opponent of a forfeiting agent gets (the forfeiting agent gets 0)
FORFEIT_GOALS = 3
#: ``GameResult.forfeit`` when both agents failed in the same game
BOTH = "both"
RESULTS = ("home", "away", "draw")


def decide_result(home_goals: int, away_goals: int, home_penalty: float, away_penalty: float) -> str:
    """'home', 'away' or 'draw': the referee's rule (:func:`arena.match.decide_result`) in home/away terms."""
    return arena_decide_result([home_goals, away_goals], [home_penalty, away_penalty])


@dataclass
class GameResult:
    """One finished game as the standings and the results database see it.

    ``forfeit`` is None, the name of the agent that forfeited, or :data:`BOTH`; ``events`` is a JSON-ready list
    of the referee's events (goals, faults, forfeits, ...). ``seed`` is the seed the game was played with: set by a
    game function that plays another seed than the schedule's, otherwise filled in by the runner from the schedule,
    so that a stored result says how to replay it.
    """

    index: int
    home: str
    away: str
    home_goals: int
    away_goals: int
    home_penalty: float
    away_penalty: float
    result: str
    forfeit: str | None = None
    forfeit_reason: str | None = None
    events: list[dict[str, Any]] = field(default_factory=list)
    wall_s: float = 0.0
    seed: int | None = None
    #: the game's match statistics (``arena.match.MatchStatistics.summary``: side 1 = home); None for a game that
    #: ended before it began (an agent failed to build) or one stored before statistics were kept
    stats: dict[str, Any] | None = None

    def __post_init__(self) -> None:
        if self.result not in RESULTS:
            raise ValueError(f"game {self.index}: result must be one of {RESULTS}, got {self.result!r}")
        if self.forfeit not in (None, BOTH, self.home, self.away):
            raise ValueError(f"game {self.index}: forfeit {self.forfeit!r} is neither player nor {BOTH!r}")
        for name in ("home_penalty", "away_penalty"):
            if not math.isfinite(getattr(self, name)):
                raise ValueError(f"game {self.index}: {name} is not finite")

    def forfeits_of(self, agent: str) -> int:
        """1 if ``agent`` forfeited this game (alone or together with its opponent), else 0."""
        return int(self.forfeit == agent or (self.forfeit == BOTH and agent in (self.home, self.away)))

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> GameResult:
        return cls(**d)


def forfeit_result(index: int, home: str, away: str, failed: str | list[str], reason: str,
                   home_goals: int = 0, away_goals: int = 0, home_penalty: float = 0.0, away_penalty: float = 0.0,
                   events: list[dict[str, Any]] | None = None, wall_s: float = 0.0,
                   stats: dict[str, Any] | None = None) -> GameResult:
    """The result of a game that ended because ``failed`` (one agent name, or both) faulted.

    ``home_goals``/``away_goals`` and the penalties are the game's state at the moment of the fault.
    """
    failed_set = {failed} if isinstance(failed, str) else set(failed)
    if not failed_set or not failed_set <= {home, away}:
        raise ValueError(f"game {index}: the failed agents {sorted(failed_set)} must be among {home!r}, {away!r}")
    events = list(events or [])
    if failed_set == {home, away}:
        hg, ag, result, who = 0, 0, "draw", BOTH
    elif home in failed_set:
        hg, ag, result, who = 0, max(FORFEIT_GOALS, away_goals), "away", home
    else:
        hg, ag, result, who = max(FORFEIT_GOALS, home_goals), 0, "home", away
    if not any(e.get("kind") == "forfeit" for e in events):  # a match log already records its forfeit
        events.append({"kind": "forfeit", "agent": who, "reason": reason})
    return GameResult(index=index, home=home, away=away, home_goals=hg, away_goals=ag, home_penalty=home_penalty,
                      away_penalty=away_penalty, result=result, forfeit=who, forfeit_reason=reason, events=events,
                      wall_s=wall_s, stats=stats)


def result_from_match(index: int, home: str, away: str, match: Any) -> GameResult:
    """A :class:`GameResult` from an ``arena.match.MatchResult`` (agent 1 = home, agent 2 = away).

    Goals are the match ``score`` (goals on the table plus the points from the opponent's faults), the numbers the
    result is decided on; a match that ended in a forfeit is scored by :func:`forfeit_result`.
    """
    if match.forfeit is not None:
        failed: str | list[str] = [home, away] if match.forfeit == 0 else (home, away)[int(match.forfeit) - 1]
        return forfeit_result(index, home, away, failed, match.forfeit_reason, home_goals=int(match.score[0]),
                              away_goals=int(match.score[1]), home_penalty=float(match.penalty_points[0]),
                              away_penalty=float(match.penalty_points[1]), events=list(match.events),
                              wall_s=float(match.wall_s), stats=match.statistics or None)
    return GameResult(index=index, home=home, away=away, home_goals=int(match.score[0]),
                      away_goals=int(match.score[1]), home_penalty=float(match.penalty_points[0]),
                      away_penalty=float(match.penalty_points[1]), result=match.result, forfeit=None,
                      events=list(match.events), wall_s=float(match.wall_s), stats=match.statistics or None)
