"""The SPRT's maths on known sequences (bounds, LLR, decisions at hand-computed counts, Elo interval, validation) and
:func:`tournament.sprt.run_sprt` playing real pairs into a results database."""

from __future__ import annotations

import math

import numpy as np
import pytest

from arena.agents import HoldAgent
from tournament.results import GameResult, decide_result
from tournament.runner import TournamentError
from tournament.sprt import (
    PENTANOMIAL,
    TRINOMIAL,
    SprtHypotheses,
    SprtState,
    decision,
    elo_estimate,
    elo_to_score,
    game_score,
    llr,
    pair_seed,
    run_sprt,
    sample_moments,
    score_to_elo,
    side_score,
    sprt_bounds,
    sprt_schedule,
)
from tournament.storage import ResultsDB

H = SprtHypotheses(elo0=0.0, elo1=50.0, alpha=0.05, beta=0.05)
S1 = 1.0 / (1.0 + 10.0 ** (-50.0 / 400.0))  # s(50) = 0.571463...; s(0) = 0.5


def test_bounds_for_five_percent_errors() -> None:
    lower, upper = sprt_bounds(0.05, 0.05)
    assert lower == pytest.approx(-math.log(19.0), abs=1e-15) and upper == pytest.approx(math.log(19.0), abs=1e-15)
    assert (round(lower, 3), round(upper, 3)) == (-2.944, 2.944)
    assert H.bounds == (lower, upper)
    lower, upper = sprt_bounds(0.01, 0.2)  # ln(0.2 / 0.99), ln(0.8 / 0.01)
    assert (lower, upper) == (pytest.approx(-1.5993876), pytest.approx(4.3820266))


def test_elo_and_score_scales() -> None:
    assert elo_to_score(0.0) == 0.5 and elo_to_score(400.0) == pytest.approx(10.0 / 11.0)
    assert H.scores == (0.5, pytest.approx(S1, abs=1e-15))
    for elo in (-350.0, -50.0, 0.0, 88.7, 400.0):
        assert score_to_elo(elo_to_score(elo)) == pytest.approx(elo, abs=1e-9)
    assert (score_to_elo(0.0), score_to_elo(1.0), score_to_elo(1.2)) == (-math.inf, math.inf, math.inf)


def test_trinomial_llr_sign_and_size() -> None:
    # 6 W, 2 D, 2 L: mean 0.7, E[x^2] = (6 + 2 / 4) / 10 = 0.65, variance 0.65 - 0.49 = 0.16.
    state = SprtState(wins=6, draws=2, losses=2)
    assert sample_moments(state, TRINOMIAL) == (10, pytest.approx(0.7), pytest.approx(0.16))
    expected = 10 * (S1 - 0.5) * (2 * 0.7 - 0.5 - S1) / (2 * 0.16)  # = 0.73370
    assert llr(state, H, TRINOMIAL) == pytest.approx(expected, rel=1e-12)
    assert llr(state, H, TRINOMIAL) == pytest.approx(0.733696, abs=1e-6)
    # the mirror image (2 W, 2 D, 6 L: mean 0.3, the same variance) is evidence for H0
    mirrored = SprtState(wins=2, draws=2, losses=6)
    assert llr(mirrored, H, TRINOMIAL) == pytest.approx(10 * (S1 - 0.5) * (0.6 - 0.5 - S1) / 0.32, rel=1e-12)
    assert llr(mirrored, H, TRINOMIAL) < -1.0
    # W/D/L 1/0/1 (mean 1/2, variance 1/4): evidence against H1, as strong as the shift from s0 to s1 allows
    assert llr(SprtState(wins=1, losses=1), H, TRINOMIAL) == pytest.approx(2 * (S1 - 0.5) * (0.5 - S1) / 0.5)


def test_pentanomial_llr_uses_pair_scores() -> None:
    # pairs LL, WL, WD, WW: scores 0, 1/2, 3/4, 1; mean 0.5625, variance (0.31640625 + 0.00390625 + 0.03515625 +
    # 0.19140625) / 4 = 0.13671875. Their W/D/L (4/1/3) would give the trinomial mean 0.5625, variance 0.2148438.
    state = SprtState().add_pair(0.0, 0.0).add_pair(1.0, 0.0).add_pair(1.0, 0.5).add_pair(1.0, 1.0)
    assert (state.wins, state.draws, state.losses, state.pairs) == (4, 1, 3, (1, 0, 1, 1, 1))
    assert sample_moments(state, PENTANOMIAL) == (4, pytest.approx(0.5625), pytest.approx(0.13671875))
    assert llr(state, H) == pytest.approx(4 * (S1 - 0.5) * (1.125 - 0.5 - S1) / (2 * 0.13671875), rel=1e-12)
    assert llr(state, H, TRINOMIAL) == pytest.approx(8 * (S1 - 0.5) * (1.125 - 0.5 - S1) / (2 * 0.21484375),
                                                     rel=1e-12)
    # a game outside a complete pair counts for the trinomial model only
    extra = state.add_game(1.0)
    assert (extra.games, extra.pair_count) == (9, 4) and llr(extra, H) == llr(state, H)
    assert llr(extra, H, TRINOMIAL) != llr(state, H, TRINOMIAL)


def _first_decision(observations, add, model: str) -> tuple[SprtState, SprtState, str]:
    """Feed the repeating pattern until the test decides: (state before the decision, at it, the decision)."""
    state = SprtState()
    for k in range(10_000):
        before, state = state, add(state, observations[k % len(observations)])
        verdict = decision(state, H, model)
        if verdict is not None:
            return before, state, verdict
    raise AssertionError("no decision")


def test_winning_pairs_accept_h1_at_pair_31() -> None:
    # Pairs repeating WW, WL, WD, LD: scores 1, 1/2, 3/4, 1/4, mean 0.625 (+88.7 Elo). After 31 pairs (7 patterns +
    # WW, WL, WD): 8 WW, 8 WL, 8 WD, 7 LD; mean 19.75 / 31 = 0.637097, E[x^2] = 14.9375 / 31 = 0.481855, variance
    # 0.075963; LLR = 31 (s1 - s0) (2 m - s0 - s1) / (2 v) = 31 * 0.0714631 * 0.202731 / 0.151926 = 2.9562 >= 2.9444.
    # After 30 pairs (8 WW, 8 WL, 7 WD, 7 LD): mean 0.633333, variance 0.078056, LLR = 2.6807, still inside.
    pattern = [(1.0, 1.0), (1.0, 0.0), (1.0, 0.5), (0.0, 0.5)]
    before, state, verdict = _first_decision(pattern, lambda s, p: s.add_pair(*p), PENTANOMIAL)
    assert verdict == "H1" and state.pair_count == 31 and state.pairs == (0, 7, 8, 8, 8)
    assert llr(state, H) == pytest.approx(2.9562, abs=1e-4)
    assert llr(before, H) == pytest.approx(2.6807, abs=1e-4)
    assert elo_estimate(state).elo == pytest.approx(score_to_elo(19.75 / 31), rel=1e-12)


def test_winning_games_accept_h1_at_game_71_trinomial() -> None:
    # Games repeating W, W, D, L (mean 0.625). After 71 games (17 patterns + W, W, D): 36 W, 18 D, 17 L; mean
    # 45 / 71 = 0.633803, variance 40.5 / 71 - 0.633803^2 = 0.168717; LLR = 71 * 0.0714631 * 0.196143 / 0.337434
    # = 2.9493. After 70 (36 W, 17 D, 17 L): mean 0.635714, variance 0.170867, LLR = 2.9272, just inside.
    before, state, verdict = _first_decision([1.0, 1.0, 0.5, 0.0], lambda s, g: s.add_game(g), TRINOMIAL)
    assert verdict == "H1" and (state.wins, state.draws, state.losses) == (36, 18, 17)
    assert llr(state, H, TRINOMIAL) == pytest.approx(2.9493, abs=1e-4)
    assert llr(before, H, TRINOMIAL) == pytest.approx(2.9272, abs=1e-4)


def test_losing_pairs_accept_h0_at_pair_19() -> None:
    # Pairs repeating LL, WL, LD, WD: scores 0, 1/2, 1/4, 3/4, mean 0.375 (-88.7 Elo). After 19 pairs (4 patterns +
    # LL, WL, LD): 5 LL, 5 LD, 5 WL, 4 WD; mean 6.75 / 19 = 0.355263, E[x^2] = 3.8125 / 19 = 0.200658, variance
    # 0.074446; LLR = 19 * 0.0714631 * (0.710526 - 1.071463) / 0.148892 = -3.2915 <= -2.9444. At 18: -2.8823.
    pattern = [(0.0, 0.0), (1.0, 0.0), (0.0, 0.5), (1.0, 0.5)]
    before, state, verdict = _first_decision(pattern, lambda s, p: s.add_pair(*p), PENTANOMIAL)
    assert verdict == "H0" and state.pairs == (5, 5, 5, 4, 0)
    assert llr(state, H) == pytest.approx(-3.2915, abs=1e-4)
    assert llr(before, H) == pytest.approx(-2.8823, abs=1e-4)


def test_a_sample_without_spread_gets_the_exact_ratio() -> None:
    # Every pair won twice: the likeliest distribution with mean s puts s / 1 on a won pair (the rest on 0), so each
    # pair adds ln(s1 / s0) = ln(1.142926) = 0.133592; 2.944439 / 0.133592 = 22.04, so H1 at pair 23.
    before, state, verdict = _first_decision([(1.0, 1.0)], lambda s, p: s.add_pair(*p), PENTANOMIAL)
    assert verdict == "H1" and state.pairs == (0, 0, 0, 0, 23)
    assert llr(state, H) == pytest.approx(23 * math.log(S1 / 0.5), rel=1e-12)
    assert llr(before, H) == pytest.approx(2.9390, abs=1e-4)
    # Every pair drawn (x = 1/2 < s1): (1 - s1) / (1 - 1/2) under H1, 1 under H0: ln(0.857074) = -0.154231 per
    # pair; 2.944439 / 0.154231 = 19.09, so H0 at pair 20.
    before, state, verdict = _first_decision([(0.5, 0.5)], lambda s, p: s.add_pair(*p), PENTANOMIAL)
    assert verdict == "H0" and state.pairs == (0, 0, 20, 0, 0)
    assert llr(state, H) == pytest.approx(20 * math.log(2 * (1 - S1)), rel=1e-12)
    # Every game lost (trinomial, x = 0): ln((1 - s1) / (1 - s0)), the same -0.154231 per game
    state = SprtState(losses=5)
    assert llr(state, H, TRINOMIAL) == pytest.approx(5 * math.log((1 - S1) / 0.5), rel=1e-12)
    # no observation, no evidence
    assert llr(SprtState(), H) == 0.0 and decision(SprtState(), H) is None
    assert llr(SprtState().add_game(1.0), H) == 0.0  # a game outside a complete pair
    with pytest.raises(ValueError, match="no complete pairs to estimate an Elo from"):
        elo_estimate(SprtState().add_game(1.0))


def test_elo_estimate_with_its_interval() -> None:
    # mean 0.7 +- 1.96 sqrt(0.16 / 10) = [0.452079, 0.947921] in score
    estimate = elo_estimate(SprtState(wins=6, draws=2, losses=2), TRINOMIAL)
    assert estimate.elo == pytest.approx(400 * math.log10(0.7 / 0.3), rel=1e-12)  # 147.19
    half = 1.959963984540054 * math.sqrt(0.016)
    assert estimate.lower == pytest.approx(400 * math.log10((0.7 - half) / (0.3 + half)), rel=1e-12)
    assert estimate.upper == pytest.approx(400 * math.log10((0.7 + half) / (0.3 - half)), rel=1e-12)
    assert (round(estimate.lower, 1), round(estimate.upper, 1)) == (-33.4, 504.0)
    # an interval reaching a score of 1 is unbounded above
    assert elo_estimate(SprtState(wins=9, draws=0, losses=1), TRINOMIAL).upper == math.inf


@pytest.mark.parametrize("kwargs, message", [
    ({"alpha": 0.0}, "alpha must be a probability in (0, 0.5), got 0.0"),
    ({"alpha": 0.5}, "alpha must be a probability in (0, 0.5), got 0.5"),
    ({"beta": -0.1}, "beta must be a probability in (0, 0.5), got -0.1"),
    ({"elo0": 50.0}, "elo0 must be less than elo1, got elo0 = 50, elo1 = 50"),
    ({"elo1": -10.0}, "elo0 must be less than elo1, got elo0 = 0, elo1 = -10"),
    ({"elo1": math.nan}, "elo1 must be a finite number of Elo, got nan"),
])
def test_hypotheses_are_validated(kwargs, message) -> None:
    settings = {"elo0": 0.0, "elo1": 50.0, "alpha": 0.05, "beta": 0.05, **kwargs}
    with pytest.raises(ValueError) as info:
        SprtHypotheses(**settings)
    assert str(info.value) == message


def test_states_and_models_are_validated() -> None:
    with pytest.raises(ValueError, match="non-negative integers"):
        SprtState(wins=-1)
    with pytest.raises(ValueError, match="3 pairs need at least 6 games, got 4"):
        SprtState(wins=4, pairs=(0, 0, 0, 0, 3))
    with pytest.raises(ValueError, match="pairs must hold 5 counts"):
        SprtState(pairs=(1, 2))  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="a game's score must be one of"):
        SprtState().add_game(0.75)
    with pytest.raises(ValueError, match="the SPRT model must be one of pentanomial, trinomial, got 'binomial'"):
        llr(SprtState(wins=1, losses=1), H, "binomial")


def test_game_score_from_either_side() -> None:
    def result(hg: int, ag: int) -> GameResult:
        return GameResult(index=0, home="a", away="b", home_goals=hg, away_goals=ag, home_penalty=0.0,
                          away_penalty=0.0, result=decide_result(hg, ag, 0.0, 0.0))

    assert (game_score(result(2, 1), "a"), game_score(result(2, 1), "b")) == (1.0, 0.0)
    assert (game_score(result(0, 3), "a"), game_score(result(1, 1), "b")) == (0.0, 0.5)
    with pytest.raises(ValueError, match="'c' played neither side"):
        game_score(result(1, 0), "c")


def test_side_score_holds_for_an_agent_against_itself() -> None:
    won_away = GameResult(index=1, home="a", away="a", home_goals=0, away_goals=2, home_penalty=0.0,
                          away_penalty=0.0, result="away")
    assert (side_score(won_away, "home"), side_score(won_away, "away")) == (0.0, 1.0)
    drawn = GameResult(index=0, home="a", away="b", home_goals=1, away_goals=1, home_penalty=0.0,
                       away_penalty=0.0, result="draw")
    assert (side_score(drawn, "home"), side_score(drawn, "away")) == (0.5, 0.5)
    with pytest.raises(ValueError, match="side must be 'home' or 'away', got 'a'"):
        side_score(drawn, "a")


def test_the_schedule_pairs_games_with_one_seed_and_sides_swapped() -> None:
    games = sprt_schedule("x", "x", seed=7, steps=300, options={"realism": "ideal"}, pairs=3)
    assert [(g.index, g.round, g.seed) for g in games] == [(2 * k + i, k, pair_seed(7, k)) for k in range(3)
                                                           for i in range(2)]
    assert all(g.home == g.away == "x" and g.steps == 300 and g.options == {"realism": "ideal"} for g in games)
    assert [(g.home, g.away) for g in sprt_schedule("x", "y", 7, 300, {}, pairs=2)] == [("x", "y"), ("y", "x")] * 2
    # sha256 of the test seed and the pair: the same value in every Python version and process
    assert pair_seed(7, 3) != pair_seed(7, 4) and pair_seed(7, 3) != pair_seed(8, 3)
    assert len(sprt_schedule("x", "y", 0, 300, {})) == 2000


# ------------------------------------------------------------------------------------------- real pairs
WIDE_SERVE_Y = 0.2


class _WideServeForfeiter(HoldAgent):
    """Holds its pose, but raises (and so forfeits) when the puck starts wider than 0.2 m off the centre line: its
    results depend on the pair's seed, the same way in both games of a pair (|y| is the same in either frame)."""

    def draw_action(self, obs: np.ndarray) -> np.ndarray:
        if abs(obs[1]) > WIDE_SERVE_Y:
            raise RuntimeError(f"puck served wide (y = {obs[1]:.3f})")
        return super().draw_action(obs)


def wide_serve_forfeiter(env_info: dict) -> _WideServeForfeiter:
    return _WideServeForfeiter(env_info)


FORFEITER = "tests.tournament.test_sprt:wide_serve_forfeiter"


def test_run_sprt_stops_at_its_decision_and_pairs_share_their_seed(tmp_path) -> None:
    seen: list[tuple[int, SprtState]] = []
    db = tmp_path / "sprt.sqlite"
    outcome = run_sprt(FORFEITER, "statue", db, elo0=0.0, elo1=200.0, steps=20, workers=1, max_games=40,
                       on_pair=lambda pair, state, games: seen.append((pair, state)))
    # A forfeits both games of a pair (wide serve) or draws both: pairs LL or DD, a losing record
    assert outcome.state.pairs[1] == outcome.state.pairs[3] == outcome.state.pairs[4] == 0
    assert outcome.state.pairs[0] > 0 and outcome.state.pairs[2] > 0
    assert outcome.decision == "H0"
    # it stopped at the first pair whose state decides, and reported every pair
    hypotheses = SprtHypotheses(0.0, 200.0, 0.05, 0.05)
    assert [decision(state, hypotheses) for _, state in seen] == [None] * (len(seen) - 1) + ["H0"]
    assert [pair for pair, _ in seen] == list(range(len(seen))) and seen[-1][1] == outcome.state
    assert len(outcome.results) == outcome.state.games == 2 * len(seen)
    for home_game, away_game in zip(outcome.results[::2], outcome.results[1::2], strict=True):
        assert (home_game.home, away_game.home) == (FORFEITER, "statue")
        # the same seed with sides swapped: the same first serve (on the home side) in both games
        serves = [next(e for e in g.events if e["kind"] == "serve") for g in (home_game, away_game)]
        assert serves[0] == serves[1]
    assert len({g.events[0]["puck"][1] for g in outcome.results if g.events[0]["kind"] == "serve"}) > 1
    # the test is one tournament, and each game is stored with the seed it was played with: its pair's
    with ResultsDB(db, create=False) as store:
        assert [info.id for info in store.tournaments()] == [outcome.test_id] == [1]
        assert [r.seed for r in store.results(1)] == [pair_seed(0, k // 2) for k in range(outcome.state.games)]


def test_run_sprt_refuses_bad_settings(tmp_path) -> None:
    db = tmp_path / "sprt.sqlite"
    with pytest.raises(ValueError, match="max_games must be a positive even number"):
        run_sprt("guard", "statue", db, max_games=3)
    with pytest.raises(ValueError, match=r"max_games must be at most 2000 \(a test's schedule holds 1000 pairs\)"):
        run_sprt("guard", "statue", db, max_games=2002)
    with pytest.raises(ValueError, match="workers must be at least 1, got 0"):
        run_sprt("guard", "statue", db, workers=0)
    with pytest.raises(ValueError, match="alpha must be a probability"):
        run_sprt("guard", "statue", db, alpha=0.7)
    assert not db.exists()


def test_a_resume_finds_the_latest_test_and_refuses_the_old_layout(tmp_path) -> None:
    db = tmp_path / "sprt.sqlite"
    with ResultsDB(db) as store:
        store.create_tournament({"steps": 10, "options": {"realism": "ideal"}}, ["guard", "statue"])
    with pytest.raises(TournamentError, match=f"^nothing to resume: {db} holds no SPRT test$"):
        run_sprt("guard", "statue", db, resume=True)
    with ResultsDB(db) as store:  # one pair per tournament, as the first version stored a test
        store.create_tournament({"steps": 10, "options": {"sprt": {"pair": 0, "test": None}}}, ["guard", "statue"])
    with pytest.raises(TournamentError, match="it was stored one pair per tournament, by an earlier version"):
        run_sprt("guard", "statue", db, resume=True)
