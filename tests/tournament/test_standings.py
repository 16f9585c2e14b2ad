"""Points, tie-breaks, deployability, ratings and the result/forfeit rules on hand-made results."""

from __future__ import annotations

import math

import numpy as np
import pytest
from rich.console import Console
from scipy.optimize import brentq, minimize

from tournament.results import BOTH, GameResult, decide_result, forfeit_result, result_from_match
from tournament.standings import (
    ELO_SCALE,
    Z95,
    bradley_terry,
    compute_standings,
    faults_of,
    standings_json,
    standings_table,
    table_goals_of,
)


def game(i: int, home: str, away: str, hg: int, ag: int, hp: float = 0.0, ap: float = 0.0) -> GameResult:
    return GameResult(index=i, home=home, away=away, home_goals=hg, away_goals=ag, home_penalty=hp, away_penalty=ap,
                      result=decide_result(hg, ag, hp, ap))


def by_agent(rows):
    return {r.agent: r for r in rows}


def test_decide_result_penalty_limit() -> None:
    assert decide_result(2, 1, 0.0, 500.0) == "home"
    assert decide_result(1, 2, 500.0, 0.0) == "away"
    assert decide_result(2, 1, 135.0, 0.0) == "home"  # exactly the limit still wins
    assert decide_result(2, 1, 135.5, 0.0) == "draw"
    assert decide_result(0, 4, 0.0, 136.0) == "draw"
    assert decide_result(3, 3, 0.0, 0.0) == "draw"


def test_forfeit_rule() -> None:
    r = forfeit_result(0, "h", "a", "h", "exception: boom", home_goals=2, away_goals=1)
    assert (r.home_goals, r.away_goals, r.result, r.forfeit) == (0, 3, "away", "h")
    assert r.events[-1] == {"kind": "forfeit", "agent": "h", "reason": "exception: boom"}
    r = forfeit_result(1, "h", "a", "a", "timeout", home_goals=1, away_goals=0)
    assert (r.home_goals, r.away_goals, r.result, r.forfeit) == (3, 0, "home", "a")
    # The opponent keeps its goals when it has more than 3; the forfeiting side's goals go.
    r = forfeit_result(2, "h", "a", "h", "died", home_goals=5, away_goals=6, home_penalty=7.0)
    assert (r.home_goals, r.away_goals, r.result, r.home_penalty) == (0, 6, "away", 7.0)
    r = forfeit_result(3, "h", "a", "a", "died", home_goals=4, away_goals=1)
    assert (r.home_goals, r.away_goals) == (4, 0)
    r = forfeit_result(4, "h", "a", ["h", "a"], "both died", home_goals=5, away_goals=1)
    assert (r.home_goals, r.away_goals, r.result, r.forfeit) == (0, 0, "draw", BOTH)
    assert r.forfeits_of("h") == r.forfeits_of("a") == 1
    # The forfeiting side loses even though its opponent's penalty is above the win limit.
    r = forfeit_result(5, "h", "a", "h", "died", away_penalty=400.0)
    assert r.result == "away"
    with pytest.raises(ValueError):
        forfeit_result(6, "h", "a", "someone", "x")


def test_points_and_counts() -> None:
    results = [game(0, "A", "B", 2, 0), game(1, "B", "A", 1, 1, hp=3.0, ap=2.5), game(2, "A", "C", 0, 1),
               game(3, "C", "A", 4, 2, hp=200.0), game(4, "B", "C", 1, 0), game(5, "C", "B", 0, 0),
               forfeit_result(6, "A", "C", "C", "died")]
    rows = by_agent(compute_standings(results))
    a, b, c = rows["A"], rows["B"], rows["C"]
    # A: W, D, L, D (C's 4-2 win cancelled by its 200 penalty points), W by forfeit
    assert (a.played, a.won, a.drawn, a.lost, a.points) == (5, 2, 2, 1, 8)
    assert (a.goals_for, a.goals_against, a.goal_difference) == (2 + 1 + 0 + 2 + 3, 0 + 1 + 1 + 4 + 0, 2)
    assert a.penalty_points == 2.5
    assert (b.played, b.won, b.drawn, b.lost, b.points, b.penalty_points) == (4, 1, 2, 1, 5, 3.0)
    assert (c.played, c.won, c.drawn, c.lost, c.points, c.forfeits) == (5, 1, 2, 2, 5, 1)
    assert c.penalty_points == 200.0
    assert a.forfeits == b.forfeits == 0


def test_head_to_head_beats_goal_difference() -> None:
    # A and B both have 4 points; B has the far better goal difference, but A took 4 of 6 points off B.
    results = [game(0, "A", "B", 1, 0), game(1, "B", "A", 0, 0), game(2, "A", "D", 0, 1), game(3, "D", "A", 1, 0),
               game(4, "B", "D", 9, 0), game(5, "D", "B", 1, 0)]
    rows = compute_standings(results)
    assert [(r.agent, r.points, r.goal_difference) for r in rows] == [("D", 9, -6), ("A", 4, -1), ("B", 4, 7)]
    assert [r.rank for r in rows] == [1, 2, 3]


def test_goal_difference_then_goals_for() -> None:
    # Three agents all on 5 points with equal head-to-head (they are the whole league): goal difference decides.
    results = [game(0, "A", "B", 1, 0), game(1, "B", "A", 0, 0), game(2, "B", "C", 5, 0), game(3, "C", "A", 1, 0),
               game(4, "A", "C", 0, 0), game(5, "C", "B", 0, 0)]
    assert [(r.agent, r.points, r.goal_difference) for r in compute_standings(results)] == [
        ("B", 5, 4), ("A", 5, 0), ("C", 5, -4)]
    # All draws: points, head-to-head and goal difference equal; goals for decides.
    results = [game(0, "A", "B", 2, 2), game(1, "B", "A", 0, 0), game(2, "A", "C", 0, 0), game(3, "C", "A", 0, 0),
               game(4, "B", "C", 1, 1), game(5, "C", "B", 0, 0)]
    assert [(r.agent, r.goals_for) for r in compute_standings(results)] == [("B", 3), ("A", 2), ("C", 1)]


def test_penalty_then_name() -> None:
    results = [game(0, "zed", "amy", 0, 0, hp=1.0, ap=2.0), game(1, "amy", "zed", 0, 0),
               game(2, "bob", "cat", 0, 0), game(3, "cat", "bob", 0, 0)]
    rows = compute_standings(results, participants=["zed", "amy", "bob", "cat"])
    assert [r.agent for r in rows] == ["bob", "cat", "zed", "amy"]


def test_deployability_per_1000_blocks() -> None:
    # 2 games of 90 blocks each: 90 points in total = 500 per 1000 blocks (deployable, on the boundary).
    def penalties(p_home: float, p_away: float):
        return [game(0, "x", "y", 0, 0, hp=p_home / 2, ap=p_away / 2), game(1, "y", "x", 0, 0, hp=p_away / 2,
                                                                          ap=p_home / 2)]

    rows = by_agent(compute_standings(penalties(90.0, 91.0), blocks_per_game=90))
    assert (rows["x"].deployability, rows["y"].deployability) == ("deployable", "improvable")
    rows = by_agent(compute_standings(penalties(270.0, 271.0), blocks_per_game=90))
    assert (rows["x"].deployability, rows["y"].deployability) == ("improvable", "non-deployable")
    # Short games count fewer blocks: 5 points per 1-block game is 5000 per 1000 blocks.
    rows = by_agent(compute_standings(penalties(10.0, 0.0), blocks_per_game=1))
    assert (rows["x"].deployability, rows["y"].deployability) == ("non-deployable", "deployable")


def test_rating_all_draws_is_1500() -> None:
    results = [game(i, h, a, 1, 1) for i, (h, a) in enumerate([("a", "b"), ("b", "a"), ("a", "c"), ("c", "a")])]
    rows = compute_standings(results, participants=["a", "b", "c"])
    for r in rows:
        assert r.rating == pytest.approx(1500.0, abs=1e-9)
        assert r.rating_ci95[0] < 1500.0 < r.rating_ci95[1]
        assert 1500.0 - r.rating_ci95[0] == pytest.approx(r.rating_ci95[1] - 1500.0)


def test_rating_two_agents_closed_form() -> None:
    # A wins both games. With one virtual draw each against strength 0, by symmetry theta_A = -theta_B = t, where
    # d/dt loglik = 4 s(-2t) + s(-t) - s(t) = 0; the centred variance is 1 / (2 (4 w + p)) with
    # w = s(2t) s(-2t) per game (2 games) and p = s(t) s(-t) from the prior.
    def s(x: float) -> float:
        return 1.0 / (1.0 + math.exp(-x))

    t = brentq(lambda x: 4 * s(-2 * x) + s(-x) - s(x), 0.0, 10.0, xtol=1e-14)
    w, p = s(2 * t) * s(-2 * t), s(t) * s(-t)
    se = math.sqrt(1.0 / (2.0 * (4.0 * w + p)))
    rows = by_agent(compute_standings([game(0, "A", "B", 3, 0), game(1, "B", "A", 0, 1)]))
    assert rows["A"].rating == pytest.approx(1500.0 + ELO_SCALE * t, abs=1e-6)
    assert rows["B"].rating == pytest.approx(1500.0 - ELO_SCALE * t, abs=1e-6)
    half = Z95 * ELO_SCALE * se
    assert rows["A"].rating_ci95 == pytest.approx([rows["A"].rating - half, rows["A"].rating + half], abs=1e-6)
    assert 1500 + ELO_SCALE * t == pytest.approx(1675.8026, abs=1e-3)


def test_rating_matches_direct_maximum_likelihood() -> None:
    # An undefeated agent (A) still gets a finite rating; compare with a generic optimiser on the same likelihood.
    names = ["A", "B", "C"]
    results = [game(0, "A", "B", 2, 0), game(1, "B", "A", 1, 1), game(2, "A", "C", 1, 0), game(3, "C", "A", 0, 3),
               game(4, "B", "C", 1, 0), game(5, "C", "B", 2, 0)]
    theta, se = bradley_terry(names, results)

    def neg_loglik(th: np.ndarray) -> float:
        ll = 0.0
        for r in results:
            d = th[names.index(r.home)] - th[names.index(r.away)]
            s = {"home": 1.0, "away": 0.0, "draw": 0.5}[r.result]
            ll += s * math.log(1 / (1 + math.exp(-d))) + (1 - s) * math.log(1 / (1 + math.exp(d)))
        ll += sum(0.5 * math.log(1 / (1 + math.exp(-x))) + 0.5 * math.log(1 / (1 + math.exp(x))) for x in th)
        return -ll

    optimum = minimize(neg_loglik, np.zeros(3), method="BFGS", options={"gtol": 1e-10}).x
    best = optimum - optimum.mean()
    assert [theta[n] for n in names] == pytest.approx(list(best), abs=1e-5)
    assert theta["A"] > theta["B"] > theta["C"]  # B drew with A; C took nothing off A
    # The standard errors: the inverse of the likelihood's Hessian (here by central differences), centred.
    h, k = 1e-4, len(names)
    unit, f = np.eye(k) * h, neg_loglik
    hessian = np.array([[(f(optimum + unit[i] + unit[j]) - f(optimum + unit[i] - unit[j])
                          - f(optimum - unit[i] + unit[j]) + f(optimum - unit[i] - unit[j])) / (4 * h * h)
                         for j in range(k)] for i in range(k)])
    centring = np.eye(k) - np.full((k, k), 1.0 / k)
    expected_se = np.sqrt(np.diag(centring @ np.linalg.inv(hessian) @ centring.T))
    assert [se[name] for name in names] == pytest.approx(list(expected_se), rel=1e-4)


def test_json_and_table() -> None:
    rows = compute_standings([game(0, "A", "B", 1, 0), game(1, "B", "A", 1, 0)])
    data = standings_json(rows)
    keys = {"agent", "played", "won", "drawn", "lost", "goals_for", "goals_against", "points", "penalty_points",
            "forfeits", "rating", "rating_ci95", "goal_difference", "deployability"}
    assert keys <= set(data["standings"][0])
    console = Console(record=True, width=200)
    console.print(standings_table(rows))
    text = console.export_text()
    assert "A" in text and "B" in text and "deployable" in text


def test_result_from_match() -> None:
    from arena.match import MatchResult

    match = MatchResult(score=[0, 4], goals=[0, 4], faults=[0, 0], penalty_points=[3.0, 1.5], result="away",
                        steps=120, forfeit=1, forfeit_reason="timeout: no answer",
                        events=[{"step": 120, "kind": "forfeit", "agent": 1}], wall_s=2.5)
    r = result_from_match(7, "red", "blue", match)
    assert (r.index, r.home, r.away, r.home_goals, r.away_goals, r.result) == (7, "red", "blue", 0, 4, "away")
    assert (r.home_penalty, r.away_penalty, r.forfeit, r.forfeit_reason) == (3.0, 1.5, "red", "timeout: no answer")
    assert r.events == match.events and r.wall_s == 2.5
    match.forfeit, match.forfeit_reason, match.result = None, "", "draw"
    r = result_from_match(7, "red", "blue", match)
    assert (r.forfeit, r.forfeit_reason, r.result) == (None, None, "draw")


def test_goals_and_faults_per_game_from_the_events() -> None:
    # A (home) scores twice on the table and faults three times, the third a point for B: score 2-1.
    first = GameResult(index=0, home="A", away="B", home_goals=2, away_goals=1, home_penalty=0.0, away_penalty=0.0,
                       result="home", events=[
                           {"step": 0, "kind": "serve", "side": 1}, {"step": 90, "kind": "goal", "side": 1},
                           {"step": 900, "kind": "fault", "side": 1}, {"step": 1700, "kind": "fault", "side": 1},
                           {"step": 2500, "kind": "fault_point", "side": 1}, {"step": 2600, "kind": "goal", "side": 1},
                           {"kind": "summary", "faults": [3, 0], "goals": [2, 0]}])
    # B (home) scores once and faults once
    second = GameResult(index=1, home="B", away="A", home_goals=1, away_goals=0, home_penalty=0.0, away_penalty=0.0,
                        result="home", events=[{"step": 0, "kind": "serve", "side": 2},
                                               {"step": 40, "kind": "goal", "side": 1},
                                               {"step": 800, "kind": "fault", "side": 1}])
    # B fails to build: A gets the forfeit's 3 goals, none of them on the table
    third = forfeit_result(2, "A", "B", "B", "build: no such module")
    assert (table_goals_of(first, "A"), table_goals_of(first, "B"), faults_of(first, "A"), faults_of(first, "B")) == (
        2, 0, 3, 0)
    assert (table_goals_of(second, "A"), table_goals_of(second, "B"), faults_of(second, "B")) == (0, 1, 1)
    with pytest.raises(ValueError, match="'C' played neither side"):
        faults_of(first, "C")
    rows = by_agent(compute_standings([first, second, third]))
    a, b = rows["A"], rows["B"]
    assert (a.goals_for, a.table_goals, a.faults, a.played) == (5, 2, 3, 3)
    assert (a.goals_per_game, a.faults_per_game) == (pytest.approx(2 / 3), 1.0)
    assert (b.goals_for, b.table_goals, b.faults) == (2, 1, 1)
    assert (b.goals_per_game, b.faults_per_game) == (pytest.approx(1 / 3), pytest.approx(1 / 3))
    data = {row["agent"]: row for row in standings_json(compute_standings([first, second, third]))["standings"]}
    assert (data["A"]["goals_per_game"], data["A"]["faults_per_game"]) == (pytest.approx(2 / 3), 1.0)
    console = Console(record=True, width=250)
    console.print(standings_table(compute_standings([first, second, third])))
    text = console.export_text()
    assert "goals/game" in text and "faults/game" in text
    line_a = next(line for line in text.splitlines() if " A " in line)
    assert "0.67" in line_a and "1.00" in line_a
    # an agent without games has 0 of each
    idle = by_agent(compute_standings([first], participants=["A", "B", "C"]))["C"]
    assert (idle.goals_per_game, idle.faults_per_game) == (0.0, 0.0)
