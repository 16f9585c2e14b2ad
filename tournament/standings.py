"""League standings from game results: 3/1/0 points, documented tie-breaks, deployability and a rating with a 95 % CI.

Tie-breaks, in order (applied to agents level on points):
  1. head-to-head points: the points each earned in the games among the agents level on points (a mini-league);
  2. goal difference over all games; 3. goals for; 4. fewer penalty points; 5. name (alphabetical, so the order is
  always total).

Goals and faults per game: ``goals_per_game`` counts the goals an agent scored on the table (the referee's ``goal``
events in :attr:`GameResult.events`), not the points it got from its opponent's faults or forfeits, which ``goals_for``
includes; ``faults_per_game`` counts the faults it committed (the puck over 15 s on its side: the referee's ``fault``
and ``fault_point`` events, whose ``side`` is the faulting agent, 1 = home). A game that ended before it was played
(an agent failed to build) has no such events and counts 0 of each.

Deployability: the challenge classes are defined on the penalty points of 1000 task episodes (<= 500 deployable,
<= 1500 improvable, else non-deployable), and a game counts as ``steps / 500`` such episodes (90 for a full game).
So an agent's class is :func:`arena.penalties.deployability_class` of its mean penalty per 500-step block scaled to
1000 episodes: ``penalty_points / (played * blocks_per_game) * 1000``. Its improvable/non-deployable boundary is then
135 points per full game, the same threshold the result rule uses to cancel a win.

Statistics: each row also carries the agent's match statistics summed over its games (``tournament.statistics``).

Rating: a Bradley-Terry model, P(i beats j) = 1 / (1 + exp(theta_j - theta_i)), with a draw counted as half a win
for each side, fitted by maximum likelihood (Newton's method). Every agent also plays one virtual draw against a fixed
agent of strength 0: a weak prior that makes the maximum exist when an agent is undefeated or winless, and shrinks
small samples toward the mean. Ratings are reported on the Elo scale, ``1500 + 400 / ln(10) * (theta - mean theta)``,
with a 95 % interval of +-1.96 standard errors from the inverse observed Fisher information (of the centred
strengths). Home advantage is not modelled: in a double round-robin every pair plays once on each side.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Sequence
from dataclasses import asdict, dataclass, field

import numpy as np
from rich.table import Table

from arena.penalties import MATCH_BLOCK_STEPS, deployability_class
from tournament.results import GameResult
from tournament.statistics import participant_statistics

POINTS = {"win": 3, "draw": 1, "loss": 0}
ELO_SCALE = 400.0 / math.log(10.0)
ELO_MEAN = 1500.0
#: virtual draws per agent against the mean (the prior that keeps the maximum-likelihood estimate finite)
PRIOR_DRAWS = 1.0
Z95 = 1.959963984540054


@dataclass
class StandingRow:
    """One agent's line in the table (``rank`` 1 = top)."""

    agent: str
    played: int = 0
    won: int = 0
    drawn: int = 0
    lost: int = 0
    goals_for: int = 0
    goals_against: int = 0
    goal_difference: int = 0
    points: int = 0
    penalty_points: float = 0.0
    deployability: str = "deployable"
    forfeits: int = 0
    table_goals: int = 0
    faults: int = 0
    goals_per_game: float = 0.0
    faults_per_game: float = 0.0
    rating: float = ELO_MEAN
    rating_ci95: list[float] = field(default_factory=lambda: [ELO_MEAN, ELO_MEAN])
    rank: int = 0
    #: the match statistics summed over its games (``tournament.statistics.ParticipantStatistics.to_dict``)
    statistics: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        return asdict(self)


def blocks_for_steps(steps: int) -> float:
    """How many 500-step penalty blocks (challenge episodes) a game of ``steps`` control steps counts as."""
    return steps / MATCH_BLOCK_STEPS


def _side(result: GameResult, agent: str) -> int:
    """The referee's side number of ``agent`` in ``result``: 1 at home, 2 away."""
    if agent == result.home:
        return 1
    if agent == result.away:
        return 2
    raise ValueError(f"game {result.index}: {agent!r} played neither side ({result.home!r} vs {result.away!r})")


def outcome(result: GameResult, agent: str) -> str:
    """'win', 'draw' or 'loss' from ``agent``'s side of ``result``."""
    side = _side(result, agent)
    if result.result == "draw":
        return "draw"
    return "win" if result.result == ("home" if side == 1 else "away") else "loss"


#: the referee's event kinds that are a fault of the agent on ``side``
FAULT_EVENTS = ("fault", "fault_point")


def table_goals_of(result: GameResult, agent: str) -> int:
    """Goals ``agent`` scored on the table in ``result`` (its ``goal`` events; fault points and forfeits excluded)."""
    side = _side(result, agent)
    return sum(1 for e in result.events if e.get("kind") == "goal" and e.get("side") == side)


def faults_of(result: GameResult, agent: str) -> int:
    """Faults ``agent`` committed in ``result`` (its ``fault`` and ``fault_point`` events)."""
    side = _side(result, agent)
    return sum(1 for e in result.events if e.get("kind") in FAULT_EVENTS and e.get("side") == side)


def game_points(result: GameResult) -> dict[str, int]:
    """League points each side earned in one game (3 / 1 / 0)."""
    return {a: POINTS[outcome(result, a)] for a in (result.home, result.away)}


def head_to_head_points(results: Iterable[GameResult], group: set[str]) -> dict[str, int]:
    """Points each agent of ``group`` earned in the games played between two members of ``group``."""
    pts = dict.fromkeys(group, 0)
    for r in results:
        if r.home in group and r.away in group:
            for a, p in game_points(r).items():
                pts[a] += p
    return pts


def bradley_terry(agents: Sequence[str], results: Iterable[GameResult], prior_draws: float = PRIOR_DRAWS
                  ) -> tuple[dict[str, float], dict[str, float]]:
    """Bradley-Terry strengths (natural-log scale, centred on 0) and their standard errors, per agent.

    Draws are half a win for each side; each agent has ``prior_draws`` virtual draws against a fixed strength-0
    agent (see the module docstring). Returns ``(theta, se)``.
    """
    idx = {a: i for i, a in enumerate(agents)}
    n = len(agents)
    pairs_i, pairs_j, score = [], [], []
    for r in results:
        s = {"home": 1.0, "away": 0.0, "draw": 0.5}[r.result]
        pairs_i.append(idx[r.home])
        pairs_j.append(idx[r.away])
        score.append(s)
    I, J, S = np.array(pairs_i, dtype=int), np.array(pairs_j, dtype=int), np.array(score, dtype=float)
    theta = np.zeros(n)

    def grad_hess(th: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        # Gradient and Hessian of the log-likelihood (games + virtual draws against strength 0).
        g = np.zeros(n)
        H = np.zeros((n, n))
        if I.size:
            p = 1.0 / (1.0 + np.exp(-(th[I] - th[J])))
            resid = S - p
            w = p * (1.0 - p)
            np.add.at(g, I, resid)
            np.add.at(g, J, -resid)
            np.add.at(H, (I, I), -w)
            np.add.at(H, (J, J), -w)
            np.add.at(H, (I, J), w)
            np.add.at(H, (J, I), w)
        p0 = 1.0 / (1.0 + np.exp(-th))
        g += prior_draws * (0.5 - p0)
        H[np.diag_indices(n)] -= prior_draws * p0 * (1.0 - p0)
        return g, H

    def loglik(th: np.ndarray) -> float:
        d = th[I] - th[J]
        # log sigma(x) = -log(1 + exp(-x)), written with logaddexp so large |x| does not overflow
        ll = -np.sum(S * np.logaddexp(0.0, -d) + (1.0 - S) * np.logaddexp(0.0, d))
        return float(ll - prior_draws * np.sum(0.5 * np.logaddexp(0.0, -th) + 0.5 * np.logaddexp(0.0, th)))

    # The log-likelihood is strictly concave (the prior makes it so): Newton with step halving converges.
    ll = loglik(theta)
    for _ in range(200):
        g, H = grad_hess(theta)
        step = np.linalg.solve(H, -g)
        t = 1.0
        while t > 1e-6 and loglik(theta + t * step) < ll - 1e-12:
            t *= 0.5
        theta = theta + t * step
        ll = loglik(theta)
        if np.max(np.abs(t * step)) < 1e-12:
            break
    _, H = grad_hess(theta)
    cov = np.linalg.inv(-H)
    # Report centred strengths: theta - mean(theta) = C theta, whose covariance is C cov C^T.
    C = np.eye(n) - np.full((n, n), 1.0 / n)
    centred = C @ theta
    se = np.sqrt(np.clip(np.diag(C @ cov @ C.T), 0.0, None))
    return ({a: float(centred[i]) for a, i in idx.items()}, {a: float(se[i]) for a, i in idx.items()})


def compute_standings(results: Iterable[GameResult], participants: Sequence[str] | None = None,
                      blocks_per_game: float = 45_000 / MATCH_BLOCK_STEPS) -> list[StandingRow]:
    """The ranked table. ``participants`` adds agents without results; ``blocks_per_game`` = steps / 500."""
    results = list(results)
    names = list(participants or [])
    for r in results:
        for a in (r.home, r.away):
            if a not in names:
                names.append(a)
    rows = {a: StandingRow(agent=a) for a in names}
    for r in results:
        pts = game_points(r)
        for a, gf, ga, pen in ((r.home, r.home_goals, r.away_goals, r.home_penalty),
                               (r.away, r.away_goals, r.home_goals, r.away_penalty)):
            row = rows[a]
            row.played += 1
            result_for_a = outcome(r, a)
            row.won += result_for_a == "win"
            row.drawn += result_for_a == "draw"
            row.lost += result_for_a == "loss"
            row.goals_for += gf
            row.goals_against += ga
            row.points += pts[a]
            row.penalty_points += pen
            row.forfeits += r.forfeits_of(a)
            row.table_goals += table_goals_of(r, a)
            row.faults += faults_of(r, a)
    for row in rows.values():
        row.statistics = participant_statistics(results, row.agent).to_dict()
        row.goal_difference = row.goals_for - row.goals_against
        if row.played:
            row.goals_per_game = row.table_goals / row.played
            row.faults_per_game = row.faults / row.played
            per_1000 = row.penalty_points / (row.played * blocks_per_game) * 1000.0
            row.deployability = deployability_class(per_1000)
    if names:
        theta, se = bradley_terry(names, results)
        for a, row in rows.items():
            row.rating = ELO_MEAN + ELO_SCALE * theta[a]
            half = Z95 * ELO_SCALE * se[a]
            row.rating_ci95 = [row.rating - half, row.rating + half]
    ordered = rank_rows(list(rows.values()), results)
    for k, row in enumerate(ordered, start=1):
        row.rank = k
    return ordered


def rank_rows(rows: list[StandingRow], results: list[GameResult]) -> list[StandingRow]:
    """Sort by points, then the tie-breaks of the module docstring."""
    by_points: dict[int, list[StandingRow]] = {}
    for row in rows:
        by_points.setdefault(row.points, []).append(row)
    ordered: list[StandingRow] = []
    for points in sorted(by_points, reverse=True):
        group = by_points[points]
        h2h = head_to_head_points(results, {r.agent for r in group}) if len(group) > 1 else {group[0].agent: 0}
        group.sort(key=lambda r: (-h2h[r.agent], -r.goal_difference, -r.goals_for, r.penalty_points, r.agent))
        ordered.extend(group)
    return ordered


def standings_json(rows: Sequence[StandingRow]) -> dict:
    """The JSON form: ``{"standings": [row, ...]}`` in rank order."""
    return {"standings": [row.to_dict() for row in rows]}


#: the table's columns: (heading, justification, the cell of a row); the CLI's table and the HTML report use them
STANDINGS_COLUMNS: tuple[tuple[str, str, Callable[[StandingRow], str]], ...] = (
    ("#", "right", lambda r: str(r.rank)),
    ("agent", "left", lambda r: r.agent),
    ("P", "right", lambda r: str(r.played)),
    ("W", "right", lambda r: str(r.won)),
    ("D", "right", lambda r: str(r.drawn)),
    ("L", "right", lambda r: str(r.lost)),
    ("GF", "right", lambda r: str(r.goals_for)),
    ("GA", "right", lambda r: str(r.goals_against)),
    ("GD", "right", lambda r: f"{r.goal_difference:+d}"),
    ("Pts", "right", lambda r: str(r.points)),
    ("penalty", "right", lambda r: f"{r.penalty_points:.1f}"),
    ("class", "left", lambda r: r.deployability),
    ("forfeits", "right", lambda r: str(r.forfeits)),
    ("goals/game", "right", lambda r: f"{r.goals_per_game:.2f}"),
    ("faults/game", "right", lambda r: f"{r.faults_per_game:.2f}"),
    ("rating", "right", lambda r: f"{r.rating:.0f}"),
    ("95% CI", "right", lambda r: f"{r.rating_ci95[0]:.0f}-{r.rating_ci95[1]:.0f}"),
)


def standings_table(rows: Sequence[StandingRow], title: str = "Standings") -> Table:
    """A rich table of the standings, one line per agent in rank order."""
    table = Table(title=title)
    for name, justify, _ in STANDINGS_COLUMNS:
        table.add_column(name, justify=justify)
    for row in rows:
        table.add_row(*[cell(row) for _, _, cell in STANDINGS_COLUMNS])
    return table
