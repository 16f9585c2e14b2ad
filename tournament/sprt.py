"""A sequential probability ratio test (SPRT) of agent A against agent B, the way chess-engine testers run one
(fastchess, cutechess-cli), and :func:`run_sprt`, which plays it as home/away pairs in one tournament of the
tournament's machinery (process isolation, results database, parallel workers, resume).

Hypotheses, on the logistic Elo scale: A's advantage over B is ``elo0`` (H0) or ``elo1`` (H1), ``elo0 < elo1``. An
advantage of e Elo is an expected score per game of s(e) = 1 / (1 + 10^(-e / 400)) (win 1, draw 1/2, loss 0).
``alpha`` is the chance of accepting H1 when H0 holds, ``beta`` that of accepting H0 when H1 holds. Wald's bounds:
lower = ln(beta / (1 - alpha)), upper = ln((1 - beta) / alpha) (+-2.944 for alpha = beta = 0.05). After each
observation the test accepts H1 when LLR >= upper, H0 when LLR <= lower, and otherwise goes on.

Log-likelihood ratio: fastchess's logistic model in its normal approximation of the generalised SPRT, with no draw
model (the draw ratio is whatever the data show, so no BayesElo draw parameter). With N observations of mean score
m and variance v > 0 (the sample's own, divided by N),

    LLR = N (s1 - s0) (2 m - s0 - s1) / (2 v),    s0 = s(elo0), s1 = s(elo1).

That expansion needs spread. A sample without it (v = 0: every observation scored the same x, e.g. only drawn
pairs, or only won ones) gets the exact generalised likelihood ratio instead, which is simple there:
LLR = N ln(p(s1) / p(s0)), where p(s) is the largest probability of x among score distributions on [0, 1] with mean
s: s / x for x > s (the rest of the mass on 0), (1 - s) / (1 - x) for x < s, 1 for x = s. So a clean sweep
accepts H1 of [0, 50] after 23 observations (ln(s1 / s0) = 0.1336 each) and a run of draws accepts H0 after 20
(ln(2 (1 - s1)) = -0.1542 each), where the expansion would divide by zero. (fastchess's approximation returned 0
there, so that a test whose every pair is won never decided.)

- **trinomial**: an observation is one game, scores 0, 1/2, 1 (W/D/L counts);
- **pentanomial**: an observation is one home/away pair, scored by its points / 2: 0, 1/4, 1/2, 3/4, 1 (the pair
  counts LL, LD, WL or DD, WD, WW). Only complete pairs count.

The default is the pentanomial model, as in fastchess when games come in pairs: the two games of a pair share their
seed (the same serves and noise, sides swapped), so they are not independent draws, while the pairs are. Luck of the
serve or of the side then cancels within a pair; the trinomial model, which takes each game as independent, sees
that luck as variance, overestimates the variance and needs more games for the same error rates.

Elo estimate: s^-1(m), with the 95 % interval s^-1(m +- 1.96 sqrt(v / N)) (the normal interval of the mean score
mapped to Elo; a score bound at or beyond 0 or 1 is -inf or +inf Elo).
"""

from __future__ import annotations

import dataclasses
import hashlib
import inspect
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from arena.match import DEFAULT_MATCH_STEPS
from tournament.game import HARD_TIMEOUT_S, MATCH_OPTIONS, play_game, run_match
from tournament.results import GameResult
from tournament.runner import TournamentError, run_tournament
from tournament.schedule import GameSpec
from tournament.standings import Z95, outcome
from tournament.storage import ResultsDB, TournamentInfo

TRINOMIAL = "trinomial"
PENTANOMIAL = "pentanomial"
MODELS = (PENTANOMIAL, TRINOMIAL)
DEFAULT_MODEL = PENTANOMIAL
#: a game's score from one agent's side: loss, draw, win
GAME_SCORES = (0.0, 0.5, 1.0)
#: a pair's points (0, 1/2, 1, 3/2, 2) divided by 2: the pentanomial model's observation values
PAIR_SCORES = (0.0, 0.25, 0.5, 0.75, 1.0)
#: the default worker count: both games of a pair at the same time (each game runs two agent processes)
PAIR_WORKERS = 2
#: the game option that marks a stored tournament as an SPRT test and holds the test's settings
SPRT_OPTION = "sprt"
#: the pairs a test's schedule holds: a test still undecided after them ends without a decision. At [0, 50] and
#: alpha = beta = 0.05 a test lasts on average about ln(19)^2 v / (s1 - s0)^2 pairs at the worst true Elo (midway
#: between the hypotheses), at most about 420 (the largest pair variance, v = 1/4), so the bound is rarely
#: reached; it keeps the stored schedule small (about 100 kB of config).
MAX_PAIRS = 1000
#: run_match's default realism profile, so that an SPRT game and a match default alike
DEFAULT_REALISM: str = inspect.signature(run_match).parameters["realism"].default


def elo_to_score(elo: float) -> float:
    """The expected score per game of an advantage of ``elo`` (logistic Elo)."""
    return 1.0 / (1.0 + 10.0 ** (-elo / 400.0))


def score_to_elo(score: float) -> float:
    """The Elo advantage whose expected score is ``score``; -inf at 0 and below, +inf at 1 and above."""
    if score <= 0.0:
        return -math.inf
    if score >= 1.0:
        return math.inf
    return 400.0 * math.log10(score / (1.0 - score))


def sprt_bounds(alpha: float, beta: float) -> tuple[float, float]:
    """Wald's (lower, upper) LLR bounds: ln(beta / (1 - alpha)), ln((1 - beta) / alpha)."""
    _check_error_rate("alpha", alpha)
    _check_error_rate("beta", beta)
    return math.log(beta / (1.0 - alpha)), math.log((1.0 - beta) / alpha)


def _check_error_rate(name: str, value: float) -> None:
    if not isinstance(value, (int, float)) or not 0.0 < value < 0.5:
        raise ValueError(f"{name} must be a probability in (0, 0.5), got {value!r}")


@dataclass(frozen=True)
class SprtHypotheses:
    """H0: A is ``elo0`` Elo stronger than B; H1: ``elo1``; the error rates ``alpha`` and ``beta``. Validated."""

    elo0: float
    elo1: float
    alpha: float
    beta: float

    def __post_init__(self) -> None:
        for name in ("elo0", "elo1"):
            value = getattr(self, name)
            if not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ValueError(f"{name} must be a finite number of Elo, got {value!r}")
        if not self.elo0 < self.elo1:
            raise ValueError(f"elo0 must be less than elo1, got elo0 = {self.elo0:g}, elo1 = {self.elo1:g}")
        sprt_bounds(self.alpha, self.beta)

    @property
    def bounds(self) -> tuple[float, float]:
        """(lower, upper): accept H0 at or below lower, H1 at or above upper."""
        return sprt_bounds(self.alpha, self.beta)

    @property
    def scores(self) -> tuple[float, float]:
        """(s0, s1): the expected score per game under H0 and under H1."""
        return elo_to_score(self.elo0), elo_to_score(self.elo1)


@dataclass(frozen=True)
class SprtState:
    """What the test has seen, from A's side: W/D/L over every finished game, and the complete home/away pairs by
    their points, ``pairs[k]`` = pairs that scored k / 2 points (0 = LL, 1 = LD, 2 = WL or DD, 3 = WD, 4 = WW)."""

    wins: int = 0
    draws: int = 0
    losses: int = 0
    pairs: tuple[int, int, int, int, int] = (0, 0, 0, 0, 0)

    def __post_init__(self) -> None:
        counts = (self.wins, self.draws, self.losses, *self.pairs)
        if len(self.pairs) != len(PAIR_SCORES):
            raise ValueError(f"pairs must hold {len(PAIR_SCORES)} counts (0, 1/2, 1, 3/2, 2 points), "
                             f"got {len(self.pairs)}")
        if any(not isinstance(c, int) or isinstance(c, bool) or c < 0 for c in counts):
            raise ValueError(f"counts must be non-negative integers, got W/D/L {self.wins}/{self.draws}/"
                             f"{self.losses} and pairs {list(self.pairs)}")
        if 2 * self.pair_count > self.games:
            raise ValueError(f"{self.pair_count} pairs need at least {2 * self.pair_count} games, got {self.games}")

    @property
    def games(self) -> int:
        return self.wins + self.draws + self.losses

    @property
    def pair_count(self) -> int:
        return sum(self.pairs)

    def add_game(self, score: float) -> SprtState:
        """This state with one more game (A's score 0, 0.5 or 1) that is not part of a complete pair."""
        if score not in GAME_SCORES:
            raise ValueError(f"a game's score must be one of {GAME_SCORES}, got {score!r}")
        return dataclasses.replace(self, wins=self.wins + (score == 1.0), draws=self.draws + (score == 0.5),
                                   losses=self.losses + (score == 0.0))

    def add_pair(self, first: float, second: float) -> SprtState:
        """This state with one more complete pair: A's scores in its two games."""
        state = self.add_game(first).add_game(second)
        points = list(state.pairs)
        points[int(round(2 * (first + second)))] += 1
        return dataclasses.replace(state, pairs=tuple(points))  # type: ignore[arg-type]


def _check_model(model: str) -> None:
    if model not in MODELS:
        raise ValueError(f"the SPRT model must be one of {', '.join(MODELS)}, got {model!r}")


def sample_moments(state: SprtState, model: str = DEFAULT_MODEL) -> tuple[int, float, float]:
    """(N, mean score, variance) of the model's observations: games (trinomial) or complete pairs (pentanomial)."""
    _check_model(model)
    if model == TRINOMIAL:
        counts, values = (state.losses, state.draws, state.wins), GAME_SCORES
    else:
        counts, values = state.pairs, PAIR_SCORES
    n = sum(counts)
    if n == 0:
        return 0, 0.0, 0.0
    mean = sum(c * x for c, x in zip(counts, values, strict=True)) / n
    variance = sum(c * (x - mean) ** 2 for c, x in zip(counts, values, strict=True)) / n
    return n, mean, variance


def _likeliest(score: float, value: float) -> float:
    """The largest probability of one observation ``value`` among score distributions on [0, 1] with mean ``score``
    (the rest of the mass at the far end: 0 above the mean, 1 below it)."""
    if value > score:
        return score / value
    if value < score:
        return (1.0 - score) / (1.0 - value)
    return 1.0


def llr(state: SprtState, hypotheses: SprtHypotheses, model: str = DEFAULT_MODEL) -> float:
    """The log-likelihood ratio of H1 against H0 (module docstring); 0 with no observations. A sample without
    spread gets the exact generalised likelihood ratio, the others its normal approximation."""
    n, mean, variance = sample_moments(state, model)
    if n == 0:
        return 0.0
    s0, s1 = hypotheses.scores
    if variance == 0.0:
        return n * math.log(_likeliest(s1, mean) / _likeliest(s0, mean))
    return n * (s1 - s0) * (2.0 * mean - s0 - s1) / (2.0 * variance)


def decision(state: SprtState, hypotheses: SprtHypotheses, model: str = DEFAULT_MODEL) -> str | None:
    """'H1' once the LLR reaches the upper bound, 'H0' once it reaches the lower bound, else None (go on)."""
    value = llr(state, hypotheses, model)
    lower, upper = hypotheses.bounds
    if value >= upper:
        return "H1"
    if value <= lower:
        return "H0"
    return None


@dataclass(frozen=True)
class EloEstimate:
    """A's Elo advantage over B and its 95 % interval."""

    elo: float
    lower: float
    upper: float


def elo_estimate(state: SprtState, model: str = DEFAULT_MODEL) -> EloEstimate:
    """The Elo of the mean score, with the interval of the mean +- 1.96 standard errors (module docstring)."""
    n, mean, variance = sample_moments(state, model)
    if n == 0:
        raise ValueError(f"no {'games' if model == TRINOMIAL else 'complete pairs'} to estimate an Elo from")
    half = Z95 * math.sqrt(variance / n)
    return EloEstimate(score_to_elo(mean), score_to_elo(mean - half), score_to_elo(mean + half))


def status_line(state: SprtState, hypotheses: SprtHypotheses, model: str = DEFAULT_MODEL) -> str:
    """One line of the running test: LLR against its bounds, the Elo with its interval, W/D/L and the pairs."""
    lower, upper = hypotheses.bounds
    value = llr(state, hypotheses, model)
    elo = f"Elo {_elo_text(elo_estimate(state, model))}" if sample_moments(state, model)[0] else "Elo -"
    return (f"LLR {value:.2f} ({lower:.2f}, {upper:.2f}) [{hypotheses.elo0:g}, {hypotheses.elo1:g}]  {elo}  "
            f"W/D/L {state.wins}/{state.draws}/{state.losses}  pairs(0-2) {list(state.pairs)}")


def _elo_text(estimate: EloEstimate) -> str:
    return f"{estimate.elo:.1f} [{estimate.lower:.1f}, {estimate.upper:.1f}]"


# ---------------------------------------------------------------------------------------------- playing the test
def game_score(result: GameResult, agent: str) -> float:
    """``agent``'s score in ``result``: 1 for a win, 0.5 for a draw, 0 for a loss."""
    return {"win": 1.0, "draw": 0.5, "loss": 0.0}[outcome(result, agent)]


def side_score(result: GameResult, side: str) -> float:
    """The score of the agent on ``side`` ('home' or 'away') of ``result``. By side, not by name, so that it also
    holds for an agent playing itself; the away side scores what the home side does not (1 - home score)."""
    if side not in ("home", "away"):
        raise ValueError(f"side must be 'home' or 'away', got {side!r}")
    home = game_score(result, result.home)
    return home if side == "home" else 1.0 - home


def pair_seed(test_seed: int, pair: int) -> int:
    """The 63-bit seed both games of pair ``pair`` of a test play with; stable across Python versions."""
    digest = hashlib.sha256(f"airhockey-sprt-pair:{test_seed}:{pair}".encode()).digest()
    return int.from_bytes(digest[:8], "big") >> 1


def sprt_schedule(a: str, b: str, seed: int, steps: int, options: dict[str, Any],
                  pairs: int = MAX_PAIRS) -> list[GameSpec]:
    """The test's games: pair k is game 2k (``a`` at home) and game 2k + 1 (``b`` at home), both with
    :func:`pair_seed` (``seed``, k), so that they see the same serves and noise with sides swapped; round k.
    ``a`` may equal ``b``."""
    specs: list[GameSpec] = []
    for pair in range(pairs):
        seed_of_pair = pair_seed(seed, pair)
        for home, away in ((a, b), (b, a)):
            specs.append(GameSpec(index=len(specs), home=home, away=away, seed=seed_of_pair, steps=steps,
                                  options=dict(options), round=pair))
    return specs


@dataclass(frozen=True)
class SprtOutcome:
    """Where a test stands after :func:`run_sprt`: its id (the id of its tournament), the state, the decision
    (None when it stopped at ``max_games`` or at the end of its schedule) and the games the test counted, in pair
    order (games still in play when the test decided are stored, but not counted)."""

    test_id: int
    hypotheses: SprtHypotheses
    model: str
    state: SprtState
    decision: str | None
    results: list[GameResult]


#: called after each pair with (pair index from 0, the state after it, the pair's two results)
PairReport = Callable[[int, SprtState, Sequence[GameResult]], None]


class _PairTracker:
    """Takes the test's games in any order and counts complete pairs in pair order, so that the test's course does
    not depend on how many workers played it; finished once it decides or reaches ``max_games``."""

    def __init__(self, hypotheses: SprtHypotheses, model: str, max_games: int | None,
                 on_pair: PairReport | None) -> None:
        self.hypotheses, self.model, self.max_games, self.on_pair = hypotheses, model, max_games, on_pair
        self.games: dict[int, GameResult] = {}
        self.state = SprtState()
        self.results: list[GameResult] = []
        self.verdict: str | None = None
        self.finished = False
        #: a game whose game function failed: the test cannot count past its pair
        self.failed = False

    def add(self, result: GameResult) -> None:
        self.games[result.index] = result
        pair = self.state.pair_count
        while not self.finished and 2 * pair in self.games and 2 * pair + 1 in self.games:
            games = (self.games[2 * pair], self.games[2 * pair + 1])
            self.state = self.state.add_pair(side_score(games[0], "home"), side_score(games[1], "away"))
            self.results.extend(games)
            self.verdict = decision(self.state, self.hypotheses, self.model)
            if self.on_pair is not None:
                self.on_pair(pair, self.state, games)
            reached_max = self.max_games is not None and self.state.games >= self.max_games
            self.finished = self.verdict is not None or reached_max
            pair += 1

    def until(self, spec: GameSpec, result: GameResult | None) -> bool:
        """The runner's stop rule: stop once the test is finished, or at a failed game."""
        if result is None:
            self.failed = True
        else:
            self.add(result)
        return self.finished or self.failed


def _stored_test(db_path: str | Path) -> TournamentInfo:
    """The latest SPRT test in ``db_path`` (one tournament)."""
    if not Path(db_path).exists():
        raise TournamentError(f"nothing to resume: no results database at {db_path}")
    with ResultsDB(db_path, create=False) as db:
        tests = [info for info in db.tournaments() if SPRT_OPTION in info.config.get("options", {})]
    if not tests:
        raise TournamentError(f"nothing to resume: {db_path} holds no SPRT test")
    latest = tests[-1]
    if "pair" in latest.config["options"][SPRT_OPTION]:
        raise TournamentError(f"cannot resume the SPRT test in {db_path}: it was stored one pair per tournament, by "
                              f"an earlier version; start a new test in another database")
    return latest


def _resume_test(db_path: str | Path, given: dict[str, Any], tracker: _PairTracker) -> int:
    """The id of the latest test in ``db_path``, whose stored settings must equal ``given`` (steps, game options
    and the test's settings); its stored games go to ``tracker``."""
    stored = _stored_test(db_path)
    options = stored.config["options"]
    kept = {"steps": stored.config["steps"], **{k: options.get(k) for k in MATCH_OPTIONS}, **options[SPRT_OPTION]}
    differ = sorted(k for k in given if given[k] != kept.get(k))
    if differ:
        raise TournamentError(f"cannot resume SPRT test {stored.id}: its {', '.join(differ)} differ from this run's")
    with ResultsDB(db_path, create=False) as db:
        for result in db.results(stored.id):
            tracker.add(result)
    return stored.id


def _check_run_settings(workers: int, max_games: int | None) -> None:
    if not isinstance(workers, int) or workers < 1:
        raise ValueError(f"workers must be at least 1, got {workers}")
    if max_games is not None and (max_games < 2 or max_games % 2):
        raise ValueError(f"max_games must be a positive even number (games come in pairs), got {max_games}")
    if max_games is not None and max_games > 2 * MAX_PAIRS:
        raise ValueError(f"max_games must be at most {2 * MAX_PAIRS} (a test's schedule holds {MAX_PAIRS} pairs), "
                         f"got {max_games}")


def run_sprt(a: str, b: str, db_path: str | Path, elo0: float = 0.0, elo1: float = 50.0, alpha: float = 0.05,
             beta: float = 0.05, steps: int = DEFAULT_MATCH_STEPS, workers: int = PAIR_WORKERS,
             max_games: int | None = None, seed: int = 0, realism: str = DEFAULT_REALISM,
             timeout_s: float = HARD_TIMEOUT_S, model: str = DEFAULT_MODEL, resume: bool = False,
             on_pair: PairReport | None = None) -> SprtOutcome:
    """Play home/away pairs of ``a`` against ``b`` until the SPRT decides, ``max_games`` are counted or the
    schedule's :data:`MAX_PAIRS` pairs are played.

    The test is one stored tournament of :func:`sprt_schedule` played by ``run_tournament`` with
    :func:`tournament.game.play_game` in ``workers`` worker processes; each stored pair updates the test, and once
    it decides no further game starts (the games in play finish and are stored, uncounted). ``a`` may equal ``b``
    (a version against itself, where H0 of elo0 = 0 holds). ``resume`` continues the latest test in ``db_path``:
    every setting but ``workers`` and ``max_games`` must equal the stored one; its stored pairs are counted first
    (an unfinished pair is finished), then the test goes on. ``on_pair`` sees the state after every pair. Raises
    ValueError for bad settings and :class:`TournamentError` for an impossible resume or a game whose game
    function failed.
    """
    hypotheses = SprtHypotheses(float(elo0), float(elo1), float(alpha), float(beta))
    _check_model(model)
    _check_run_settings(workers, max_games)
    settings = {"agents": [a, b], "elo0": hypotheses.elo0, "elo1": hypotheses.elo1, "alpha": hypotheses.alpha,
                "beta": hypotheses.beta, "model": model, "seed": int(seed)}
    game_options = {"realism": realism, "timeout_s": float(timeout_s)}
    options = {**game_options, SPRT_OPTION: settings}
    tracker = _PairTracker(hypotheses, model, max_games, on_pair)

    # a resume counts the stored pairs first; a new test, or a resumed one that is not finished, plays on
    stored_id = _resume_test(db_path, {"steps": int(steps), **game_options, **settings}, tracker) if resume else None
    test_id = stored_id
    if stored_id is None or not tracker.finished:
        participants = [a] if a == b else [a, b]
        schedule = sprt_schedule(a, b, int(seed), int(steps), options)
        test_id, _ = run_tournament(participants, play_game, db_path, steps=int(steps), seed=int(seed),
                                    workers=workers, resume=resume, tournament_id=stored_id, progress=False,
                                    options=options, schedule=schedule, until=tracker.until, limit=max_games)
        if tracker.failed and not tracker.finished:
            with ResultsDB(db_path, create=False) as db:
                errors = db.errors(test_id)
            index, message = next(iter(errors.items()))
            raise TournamentError(f"SPRT test {test_id}: game {index} (pair {index // 2 + 1}) failed "
                                  f"({message.splitlines()[0]}); {len(errors)} game(s) failed in all; run it again "
                                  f"with --resume to replay them")
    return SprtOutcome(test_id=test_id, hypotheses=hypotheses, model=model, state=tracker.state,
                       decision=tracker.verdict, results=tracker.results)
