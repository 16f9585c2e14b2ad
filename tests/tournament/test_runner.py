"""The tournament runner: inline and parallel play, errors, worker death, resume checks, and SIGKILL + resume.

The game functions here are test doubles for the match (``arena.match`` is not used): ``fake_game`` derives a
deterministic score from the game's seed. Faulty agents in real, process-isolated games are tested once, through the
CLI (``test_cli.py``).
"""

from __future__ import annotations

import dataclasses
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from tournament.results import GameResult, decide_result
from tournament.runner import TournamentError, run_tournament, tournament_schedule
from tournament.schedule import GameSpec, game_seed
from tournament.storage import ResultsDB, ResultsDBError

ROOT = Path(__file__).resolve().parents[2]
NAMES = ["ann", "bob", "cy", "dee", "eve"]


def fake_game(spec: GameSpec) -> GameResult:
    """A deterministic stand-in for a match: the score and penalties follow from the seed alone."""
    log = spec.options.get("log")
    if log:
        with open(log, "a") as f:
            f.write(f"{spec.index}\n")
    time.sleep(spec.options.get("sleep_s", 0.0))
    marker = spec.options.get("fail_marker")
    if marker and spec.index == spec.options.get("fail_index") and os.path.exists(marker):
        raise RuntimeError(f"game {spec.index} broke")
    if spec.index == spec.options.get("exit_index"):
        os._exit(9)
    rng = np.random.default_rng(spec.seed)
    hg, ag = (int(x) for x in rng.integers(0, 4, size=2))
    hp, ap = (float(x) for x in np.round(rng.uniform(0.0, 150.0, size=2), 1))
    return GameResult(index=spec.index, home=spec.home, away=spec.away, home_goals=hg, away_goals=ag,
                      home_penalty=hp, away_penalty=ap, result=decide_result(hg, ag, hp, ap),
                      events=[{"type": "goal", "side": "home"}] * hg + [{"type": "goal", "side": "away"}] * ag)


def draw_game(spec: GameSpec) -> GameResult:
    """Another game function: every game a goalless draw (a resume must not switch game functions)."""
    return GameResult(index=spec.index, home=spec.home, away=spec.away, home_goals=0, away_goals=0,
                      home_penalty=0.0, away_penalty=0.0, result="draw")


def shifted_seed_game(spec: GameSpec) -> GameResult:
    """A game function that plays another seed than the schedule's (the schedule's + 1) and says so."""
    played = dataclasses.replace(spec, seed=spec.seed + 1)
    return dataclasses.replace(fake_game(played), seed=played.seed)


def comparable(results: list[GameResult]) -> list[GameResult]:
    """Results without their wall-clock time, which no two runs share."""
    return [dataclasses.replace(r, wall_s=0.0) for r in results]


def test_inline_and_parallel_give_the_same_results(tmp_path: Path) -> None:
    tid, inline = run_tournament(NAMES, fake_game, tmp_path / "a.db", steps=100, seed=5, progress=False)
    _, parallel = run_tournament(NAMES, fake_game, tmp_path / "b.db", steps=100, seed=5, workers=2, progress=False)
    assert len(inline) == 20 and [r.index for r in inline] == list(range(20))
    assert comparable(inline) == comparable(parallel)
    assert len({(r.home, r.away) for r in inline}) == 20
    with ResultsDB(tmp_path / "a.db") as db:
        assert db.results(tid) == inline
        assert db.tournament(tid).config["participants"] == NAMES
    _, other_seed = run_tournament(NAMES, fake_game, tmp_path / "a.db", steps=100, seed=6, progress=False)
    assert comparable(other_seed) != comparable(inline)


def test_game_error_is_recorded_and_resume_retries_it(tmp_path: Path) -> None:
    marker = tmp_path / "broken"
    marker.touch()
    options = {"fail_marker": str(marker), "fail_index": 3}
    db_path = tmp_path / "r.db"
    tid, results = run_tournament(NAMES[:3], fake_game, db_path, steps=10, seed=1, progress=False, options=options)
    assert [r.index for r in results] == [0, 1, 2, 4, 5]
    with ResultsDB(db_path) as db:
        assert db.errors(tid) == {3: "RuntimeError: game 3 broke"}
    marker.unlink()
    tid2, results = run_tournament(NAMES[:3], fake_game, db_path, steps=10, seed=1, resume=True, progress=False,
                                   options=options)
    assert tid2 == tid and [r.index for r in results] == list(range(6))


def test_dead_worker_costs_only_its_game(tmp_path: Path) -> None:
    db_path = tmp_path / "w.db"
    tid, results = run_tournament(NAMES[:3], fake_game, db_path, steps=10, seed=1, workers=2, progress=False,
                                  options={"exit_index": 2})
    assert [r.index for r in results] == [0, 1, 3, 4, 5]
    with ResultsDB(db_path) as db:
        assert db.errors(tid) == {2: "the game's worker process died"}


def test_resume_checks(tmp_path: Path) -> None:
    db_path = tmp_path / "c.db"
    with pytest.raises(TournamentError, match="nothing to resume"):
        run_tournament(NAMES[:2], fake_game, db_path, steps=10, seed=1, resume=True, progress=False)
    assert not db_path.exists()  # a failed resume creates no database
    run_tournament(NAMES[:2], fake_game, db_path, steps=10, seed=1, progress=False)
    with pytest.raises(TournamentError, match="participants differ"):
        run_tournament(NAMES[:3], fake_game, db_path, steps=10, seed=1, resume=True, progress=False)
    with pytest.raises(TournamentError, match="seed, steps differ"):
        run_tournament(NAMES[:2], fake_game, db_path, steps=11, seed=2, resume=True, progress=False)
    with pytest.raises(TournamentError, match="game_fn differ"):
        run_tournament(NAMES[:2], draw_game, db_path, steps=10, seed=1, resume=True, progress=False)
    # Resuming a complete tournament plays nothing and returns its results.
    _, results = run_tournament(NAMES[:2], fake_game, db_path, steps=10, seed=1, resume=True, progress=False)
    assert len(results) == 2
    with pytest.raises(TournamentError, match="top-level function"):
        run_tournament(NAMES[:2], lambda spec: fake_game(spec), db_path, steps=10, seed=1, workers=2, progress=False)
    bad = tmp_path / "bad.db"
    bad.write_text("not a database")
    with pytest.raises(ResultsDBError, match="not an SQLite database"):
        run_tournament(NAMES[:2], fake_game, bad, steps=10, seed=1, progress=False)
    assert bad.read_text() == "not a database"


_CHILD = """
import sys
sys.path.insert(0, {root!r})
from tests.tournament.test_runner import NAMES, fake_game
from tournament.runner import run_tournament
run_tournament(NAMES, fake_game, {db!r}, steps=100, seed=11, workers=2, progress=False,
               options={{"sleep_s": 0.15, "log": {log!r}}})
"""


def test_sigkill_then_resume_equals_an_uninterrupted_run(tmp_path: Path) -> None:
    db_path, log = tmp_path / "killed.db", tmp_path / "played.log"
    options = {"sleep_s": 0.15, "log": str(log)}
    code = _CHILD.format(root=str(ROOT), db=str(db_path), log=str(log))
    proc = subprocess.Popen([sys.executable, "-c", code], start_new_session=True)
    try:
        deadline = time.monotonic() + 30.0
        finished = 0
        while finished < 6 and time.monotonic() < deadline:
            time.sleep(0.05)
            if db_path.exists():
                try:
                    with ResultsDB(db_path) as db:
                        tid = db.latest_tournament()
                        finished = 0 if tid is None else len(db.finished_indices(tid))
                except ResultsDBError:
                    finished = 0
        assert finished >= 6, "the tournament did not get going"
        os.killpg(proc.pid, signal.SIGKILL)  # the runner and its workers, mid-game
    finally:
        proc.wait(10)
    assert proc.returncode == -signal.SIGKILL
    with ResultsDB(db_path) as db:
        tid = db.latest_tournament()
        done_before = db.finished_indices(tid)
    assert 6 <= len(done_before) < 20, "killed in the middle"
    log.write_text("")
    tid2, resumed = run_tournament(NAMES, fake_game, db_path, steps=100, seed=11, workers=2, resume=True,
                                   progress=False, options=options)
    assert tid2 == tid
    replayed = sorted(int(x) for x in log.read_text().split())
    assert replayed == sorted(set(range(20)) - done_before), "finished games are not played again"
    _, uninterrupted = run_tournament(NAMES, fake_game, tmp_path / "whole.db", steps=100, seed=11, workers=1,
                                      progress=False, options=options)
    assert comparable(resumed) == comparable(uninterrupted)
    assert len(resumed) == 20


def given_schedule(steps: int = 10, options: dict | None = None) -> list[GameSpec]:
    """Three games of a caller's own: a self-pair (ann against ann) and one pair of games sharing seed 42."""
    rows = [("ann", "ann", 7, 0), ("ann", "bob", 42, 1), ("bob", "ann", 42, 1)]
    return [GameSpec(index=i, home=h, away=a, seed=seed, steps=steps, options=dict(options or {}), round=r)
            for i, (h, a, seed, r) in enumerate(rows)]


def test_a_given_schedule_is_played_stored_and_read_back(tmp_path: Path) -> None:
    db_path = tmp_path / "given.db"
    schedule = given_schedule(options={"sleep_s": 0.0})
    tid, results = run_tournament(["ann", "bob"], fake_game, db_path, steps=10, seed=3, progress=False,
                                  options={"sleep_s": 0.0}, schedule=schedule)
    assert [(r.index, r.home, r.away, r.seed) for r in results] == [(0, "ann", "ann", 7), (1, "ann", "bob", 42),
                                                                     (2, "bob", "ann", 42)]
    # each game was played with the schedule's seed, not one derived from the tournament seed
    assert comparable(results) == comparable([dataclasses.replace(fake_game(spec), seed=spec.seed)
                                              for spec in schedule])
    with ResultsDB(db_path) as db:
        config = db.tournament(tid).config
    assert config["schedule"] == [["ann", "ann", 7, 0], ["ann", "bob", 42, 1], ["bob", "ann", 42, 1]]
    assert tournament_schedule(config) == schedule
    # the default schedule reads back as the double round-robin it played
    tid2, league = run_tournament(NAMES[:3], fake_game, db_path, steps=10, seed=3, progress=False)
    with ResultsDB(db_path) as db:
        stored = tournament_schedule(db.tournament(tid2).config)
    assert [(s.index, s.home, s.away, s.seed) for s in stored] == [(r.index, r.home, r.away, r.seed) for r in league]
    assert stored[0].seed == game_seed(3, stored[0].home, stored[0].away)


def test_a_resume_with_another_schedule_is_refused(tmp_path: Path) -> None:
    db_path = tmp_path / "given.db"
    schedule = given_schedule()
    run_tournament(["ann", "bob"], fake_game, db_path, steps=10, seed=3, progress=False, schedule=schedule, limit=1)
    other = [dataclasses.replace(spec, seed=spec.seed + 1) if spec.index == 2 else spec for spec in schedule]
    with pytest.raises(TournamentError) as info:
        run_tournament(["ann", "bob"], fake_game, db_path, steps=10, seed=3, resume=True, progress=False,
                       schedule=other)
    assert str(info.value) == "cannot resume tournament 1: its schedule differ from this run's"
    with pytest.raises(TournamentError, match="^cannot resume tournament 1: its schedule differ"):
        run_tournament(["ann", "bob"], fake_game, db_path, steps=10, seed=3, resume=True, progress=False)
    with ResultsDB(db_path) as db:
        assert db.finished_indices(1) == {0}, "a refused resume plays nothing"
    # the same schedule resumes and plays the two games that limit=1 left out
    _, results = run_tournament(["ann", "bob"], fake_game, db_path, steps=10, seed=3, resume=True, progress=False,
                                schedule=given_schedule())
    assert [r.index for r in results] == [0, 1, 2]


@pytest.mark.parametrize("change, message", [
    (lambda s: s[1:], "schedule entry 0 has index 1; indices must be 0, 1, ... in order"),
    (lambda s: [*s[:2], dataclasses.replace(s[2], home="cy")], "game 2 names cy, not among the participants"),
    (lambda s: [dataclasses.replace(s[0], steps=11), *s[1:]], "game 0 has 11 steps, the tournament 10"),
    (lambda s: [dataclasses.replace(s[0], options={"realism": "noisy"}), *s[1:]],
     "game 0's options differ from the tournament's"),
    (lambda s: [dataclasses.replace(s[0], seed=1.5), *s[1:]], "game 0 has seed 1.5, not an integer"),
    (lambda s: [], "a given schedule must be a non-empty list of GameSpec"),
])
def test_a_bad_schedule_is_refused_in_one_line(tmp_path: Path, change, message) -> None:
    db_path = tmp_path / "bad.db"
    with pytest.raises(TournamentError) as info:
        run_tournament(["ann", "bob"], fake_game, db_path, steps=10, seed=3, progress=False,
                       schedule=change(given_schedule()))
    assert str(info.value) == message
    with pytest.raises(TournamentError, match="participant names must be unique; repeated: ann"):
        run_tournament(["ann", "ann"], fake_game, db_path, steps=10, seed=3, progress=False,
                       schedule=given_schedule())
    assert not db_path.exists()


def test_the_stored_seed_is_the_one_the_game_was_played_with(tmp_path: Path) -> None:
    tid, results = run_tournament(NAMES[:2], shifted_seed_game, tmp_path / "s.db", steps=10, seed=4, progress=False)
    assert [r.seed for r in results] == [game_seed(4, r.home, r.away) + 1 for r in results]
    # and the result is the one of that seed, as a replay from the stored seed finds it
    for r in results:
        replayed = fake_game(GameSpec(index=r.index, home=r.home, away=r.away, seed=r.seed, steps=10))
        assert (replayed.home_goals, replayed.away_goals) == (r.home_goals, r.away_goals)


class StopAfter:
    """A stop rule that records what it saw and stops once game ``index`` or a later one is stored."""

    def __init__(self, index: int) -> None:
        self.index, self.seen = index, []

    def __call__(self, spec: GameSpec, result: GameResult | None) -> bool:
        self.seen.append((spec.index, None if result is None else result.index))
        return spec.index >= self.index


def test_until_stops_the_run_and_a_resume_plays_the_rest(tmp_path: Path) -> None:
    db_path = tmp_path / "u.db"
    rule = StopAfter(2)
    tid, results = run_tournament(NAMES[:3], fake_game, db_path, steps=10, seed=1, progress=False, until=rule)
    assert [r.index for r in results] == [0, 1, 2] and rule.seen == [(0, 0), (1, 1), (2, 2)]
    _, results = run_tournament(NAMES[:3], fake_game, db_path, steps=10, seed=1, resume=True, progress=False)
    assert [r.index for r in results] == list(range(6))
    # with two workers the game in play when the rule stops the run finishes and is stored; no other starts, so
    # the stored games are 0-3 or 0-4 (games start in index order, two at a time)
    rule = StopAfter(3)
    tid, results = run_tournament(NAMES, fake_game, tmp_path / "u2.db", steps=10, seed=1, workers=2,
                                  progress=False, options={"sleep_s": 0.05}, until=rule)
    assert {0, 1, 2, 3} <= {r.index for r in results} <= {0, 1, 2, 3, 4}
    # a failed game reaches the rule as None
    marker = tmp_path / "broken"
    marker.touch()
    rule = StopAfter(1)
    run_tournament(NAMES[:3], fake_game, tmp_path / "u3.db", steps=10, seed=1, progress=False, until=rule,
                   options={"fail_marker": str(marker), "fail_index": 1})
    assert rule.seen == [(0, 0), (1, None)]
    with pytest.raises(TournamentError, match="a stop rule .until. needs local workers"):
        run_tournament(NAMES[:2], fake_game, tmp_path / "u4.db", steps=10, seed=1, progress=False, until=rule,
                       ray_address="local")
    with pytest.raises(TournamentError, match="limit must be at least 1 game, got 0"):
        run_tournament(NAMES[:2], fake_game, tmp_path / "u4.db", steps=10, seed=1, progress=False, limit=0)
    assert not (tmp_path / "u4.db").exists()
