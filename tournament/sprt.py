"""A sequential probability ratio test (SPRT) of agent A against agent B, the way chess-engine testers run one
(fastchess, cutechess-cli), and :func:`run_sprt`, which plays it as home/away pairs through the tournament's
machinery (process isolation, results database, resume).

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
from tournament.game import HARD_TIMEOUT_S, play_game, run_match
from tournament.results import GameResult
from tournament.runner import TournamentError, run_tournament
from tournament.schedule import GameSpec
from tournament.standings import Z95, outcome
from tournament.storage import ResultsDB, ResultsDBError, TournamentInfo

TRINOMIAL = "trinomial"
PENTANOMIAL = "pentanomial"
MODELS = (PENTANOMIAL, TRINOMIAL)
DEFAULT_MODEL = PENTANOMIAL
#: a game's score from one agent's side: loss, draw, win
GAME_SCORES = (0.0, 0.5, 1.0)
#: a pair's points (0, 1/2, 1, 3/2, 2) divided by 2: the pentanomial model's observation values
PAIR_SCORES = (0.0, 0.25, 0.5, 0.75, 1.0)
#: both games of a pair at the same time (each game runs two agent processes)
PAIR_WORKERS = 2
#: the game option that carries a pair's seed to :func:`play_paired_game`
PAIR_SEED_OPTION = "pair_seed"
#: the game option that marks a stored tournament as one pair of an SPRT test
SPRT_OPTION = "sprt"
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


def pair_seed(test_seed: int, pair: int) -> int:
    """The 63-bit seed both games of pair ``pair`` of a test play with; stable across Python versions."""
    digest = hashlib.sha256(f"airhockey-sprt-pair:{test_seed}:{pair}".encode()).digest()
    return int.from_bytes(digest[:8], "big") >> 1


def play_paired_game(spec: GameSpec) -> GameResult:
    """The SPRT's game function: :func:`tournament.game.play_game` with the pair's seed (the option
    :data:`PAIR_SEED_OPTION`) in place of the schedule's per-game seed, so that the two games of a pair see the
    same serves and noise with sides swapped. (The runner stores the schedule's seed with each game; the seed a
    game was played with is the option, see :func:`played_seed`.)"""
    return play_game(dataclasses.replace(spec, seed=int(spec.options[PAIR_SEED_OPTION])))


def played_seed(config: dict[str, Any], result: GameResult) -> int | None:
    """The seed a stored game was played with: its pair's seed for an SPRT game, else the stored one."""
    seed = config.get("options", {}).get(PAIR_SEED_OPTION)
    return result.seed if seed is None else int(seed)


@dataclass(frozen=True)
class SprtOutcome:
    """Where a test stands after :func:`run_sprt`: its id (the tournament id of its first pair), the state, the
    decision (None when it stopped at ``max_games``) and every game of the test in pair order."""

    test_id: int
    hypotheses: SprtHypotheses
    model: str
    state: SprtState
    decision: str | None
    results: list[GameResult]


#: called after each pair with (pair index from 0, the state after it, the pair's two results)
PairReport = Callable[[int, SprtState, Sequence[GameResult]], None]


def _stored_pairs(db_path: str | Path) -> tuple[int, list[TournamentInfo]]:
    """The latest SPRT test in ``db_path``: its id and its pairs' tournaments by pair index."""
    if not Path(db_path).exists():
        raise TournamentError(f"nothing to resume: no results database at {db_path}")
    with ResultsDB(db_path, create=False) as db:
        latest = db.latest_tournament()
        infos: dict[int, TournamentInfo] = {}
        for tid in range(1, (latest or 0) + 1):
            try:
                infos[tid] = db.tournament(tid)
            except ResultsDBError:
                continue  # an id that was never used
    marked = {tid: info for tid, info in infos.items() if SPRT_OPTION in info.config.get("options", {})}
    if not marked:
        raise TournamentError(f"nothing to resume: {db_path} holds no SPRT test")
    last = marked[max(marked)].config["options"][SPRT_OPTION]
    test_id = max(marked) if last["pair"] == 0 else int(last["test"])
    pairs = sorted((info for tid, info in marked.items()
                    if tid == test_id or info.config["options"][SPRT_OPTION].get("test") == test_id),
                   key=lambda info: info.config["options"][SPRT_OPTION]["pair"])
    indices = [info.config["options"][SPRT_OPTION]["pair"] for info in pairs]
    if indices != list(range(len(pairs))):
        raise TournamentError(f"SPRT test {test_id} in {db_path} has pairs {indices}, not 0, 1, ...")
    return test_id, pairs


def run_sprt(a: str, b: str, db_path: str | Path, elo0: float = 0.0, elo1: float = 50.0, alpha: float = 0.05,
             beta: float = 0.05, steps: int = DEFAULT_MATCH_STEPS, workers: int = PAIR_WORKERS,
             max_games: int | None = None, seed: int = 0, realism: str = DEFAULT_REALISM,
             timeout_s: float = HARD_TIMEOUT_S, model: str = DEFAULT_MODEL, resume: bool = False,
             on_pair: PairReport | None = None) -> SprtOutcome:
    """Play home/away pairs of ``a`` against ``b`` until the SPRT decides or ``max_games`` are played.

    Each pair is one stored tournament of the two agents (``run_tournament`` with :func:`play_paired_game`): ``a``
    at home in its first game, ``b`` in its second, both with the pair's seed. ``resume`` continues the latest test
    in ``db_path``: every setting but ``workers`` and ``max_games`` must equal the stored one; an unfinished pair
    is finished first, then the test goes on. ``on_pair`` sees the state after every pair. Raises ValueError for
    bad settings and :class:`TournamentError` for an impossible resume or a game whose game function failed.
    """
    hypotheses = SprtHypotheses(float(elo0), float(elo1), float(alpha), float(beta))
    _check_model(model)
    if a == b:
        raise ValueError(f"the two agents must differ, got {a!r} twice (to test a version against itself, name "
                         f"one copy by its version file)")
    if workers not in (1, PAIR_WORKERS):
        raise ValueError(f"workers must be 1 (a pair's games one after the other) or {PAIR_WORKERS} (side by "
                         f"side), got {workers}")
    if max_games is not None and (max_games < 2 or max_games % 2):
        raise ValueError(f"max_games must be a positive even number (games come in pairs), got {max_games}")
    settings = {"elo0": hypotheses.elo0, "elo1": hypotheses.elo1, "alpha": hypotheses.alpha,
                "beta": hypotheses.beta, "model": model, "seed": int(seed)}
    game_options = {"realism": realism, "timeout_s": float(timeout_s)}

    test_id: int | None = None
    stored: list[TournamentInfo] = []
    if resume:
        test_id, stored = _stored_pairs(db_path)
        first = stored[0].config
        given = {"agents": [a, b], "steps": int(steps), **game_options, **settings}
        kept = {"agents": first["participants"], "steps": first["steps"],
                **{k: first["options"].get(k) for k in game_options}, **first["options"][SPRT_OPTION]}
        differ = sorted(k for k in given if given[k] != kept.get(k))
        if differ:
            raise TournamentError(f"cannot resume SPRT test {test_id}: its {', '.join(differ)} differ from this "
                                  f"run's")

    def play_pair(pair: int, tournament_id: int | None) -> tuple[int, list[GameResult]]:
        ps = pair_seed(int(seed), pair)
        options = {**game_options, PAIR_SEED_OPTION: ps,
                   SPRT_OPTION: {**settings, "pair": pair, "test": None if pair == 0 else test_id}}
        tid, games = run_tournament([a, b], play_paired_game, db_path, steps=int(steps), seed=ps, workers=workers,
                                    resume=tournament_id is not None, tournament_id=tournament_id, progress=False,
                                    options=options)
        if len(games) != 2:
            with ResultsDB(db_path, create=False) as db:
                errors = db.errors(tid)
            first_error = next(iter(errors.values()), "no result")
            raise TournamentError(f"pair {pair + 1} of SPRT test {test_id if test_id is not None else tid}: "
                                  f"{len(errors)} game(s) failed ({first_error.splitlines()[0]}); run it again "
                                  f"with --resume to replay them")
        return tid, games

    state, results = SprtState(), []
    pair = 0
    while True:  # max_games >= 2, so a test plays (or reads) at least one pair
        tid, games = play_pair(pair, stored[pair].id if pair < len(stored) else None)
        test_id = tid if test_id is None else test_id
        state = state.add_pair(game_score(games[0], a), game_score(games[1], a))
        results.extend(games)
        verdict = decision(state, hypotheses, model)
        if on_pair is not None:
            on_pair(pair, state, games)
        pair += 1
        if verdict is not None or (max_games is not None and state.games >= max_games):
            return SprtOutcome(test_id=test_id, hypotheses=hypotheses, model=model, state=state, decision=verdict,
                               results=results)
