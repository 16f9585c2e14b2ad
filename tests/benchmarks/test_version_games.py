"""benchmarks/version_games.py: its schedule, its totals on exact games, and a short real game read from the
version's side."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from benchmarks.version_games import main, schedule, totals
from tournament.game import run_match


def test_every_opponent_and_seed_is_played_on_both_sides() -> None:
    assert schedule(["guard", "baseline"], [0, 3]) == [
        ("home", "guard", 0), ("away", "guard", 0), ("home", "baseline", 0), ("away", "baseline", 0),
        ("home", "guard", 3), ("away", "guard", 3), ("home", "baseline", 3), ("away", "baseline", 3)]


def _game(score: list[int], faults: list[int], points: float, goals_from_shots: int) -> dict:
    return {"score": score, "goals": score, "faults": faults, "penalty_points": [points, 0.0], "overruns": [1, 0],
            "forfeit": None, "version": {"goals_from_shots": goals_from_shots, "shots": 10, "shots_on_target": 7}}


def test_totals_count_the_versions_side_and_forfeits_apart() -> None:
    games = [_game([1, 0], [0, 2], 0.0, 1), _game([0, 0], [1, 0], 0.5, 0), _game([0, 2], [0, 0], 0.0, 0),
             {"version_side": "home", "opponent": "x", "seed": 0, "forfeit": "opponent", "reason": "build"}]
    t = totals(games)
    assert (t["games"], t["won"], t["drawn"], t["lost"]) == (4, 1, 1, 1)
    assert (t["faults"], t["penalty_points"], t["overruns"]) == (1, 0.5, 3)
    assert (t["goals_conceded"], t["goals_scored"], t["goals_from_shots"]) == (2, 1, 1)
    assert (t["shots"], t["shots_on_target"]) == (30, 21)
    assert t["forfeits"] == {"by_version": 0, "by_opponent": 1}


def test_a_short_game_is_read_from_the_versions_side(tmp_path: Path) -> None:
    out = tmp_path / "games.json"
    report = main(["--version", "guard", "--opponents", "baseline", "--seeds", "2", "--steps", "300",
                   "--json", str(out)])
    assert json.loads(out.read_text())["totals"] == report["totals"]
    home, away = report["games"]
    assert (home["version_side"], away["version_side"]) == ("home", "away")
    assert home["steps"] == away["steps"] == 300 and home["forfeit"] is None
    # the away game played directly: the version (agent 2) is read from side 2, its opponent from side 1
    match, failed, _ = run_match("baseline", "guard", 300, 2)
    assert failed is None
    sides = match.summary()["statistics"]["sides"]
    assert away["score"] == match.score[::-1] and away["faults"] == match.faults[::-1]
    assert away["version"]["shots"] == sides[1]["shots"]
    assert away["opponent_stats"]["shots"] == sides[0]["shots"]
    assert report["totals"]["games"] == 2


def test_saved_games_are_read_like_played_ones(tmp_path: Path) -> None:
    match, _, _ = run_match("baseline", "guard", 200, 5)
    saved = tmp_path / "game.json"
    saved.write_text(json.dumps({"home": "baseline", "away": "guard", "seed": 5, "realism": "ideal",
                                 **match.summary()}, default=float))
    report = main(["--version", "guard", "--summarize", str(saved)])
    (game,) = report["games"]
    assert (game["version_side"], game["opponent"], game["seed"], game["steps"]) == ("away", "baseline", 5, 200)
    assert game["version"]["shots"] == match.summary()["statistics"]["sides"][1]["shots"]
    with pytest.raises(SystemExit):
        main(["--version", "striker", "--summarize", str(saved)])  # striker did not play in it
    saved.write_text("{not json")
    with pytest.raises(SystemExit):
        main(["--version", "guard", "--summarize", str(saved)])


def test_games_played_at_once_equal_those_played_one_by_one() -> None:
    """--workers > 1: each game's agents run in processes of their own, started from the workers (a daemonic
    multiprocessing.Pool worker may not start them, and the command failed at once)."""
    argv = ["--version", "guard", "--opponents", "statue", "--seeds", "2", "--steps", "200"]
    one_by_one, at_once = main(argv), main([*argv, "--workers", "2"])
    assert [g["version_side"] for g in at_once["games"]] == ["home", "away"]
    for a, b in zip(one_by_one["games"], at_once["games"], strict=True):
        assert a["score"] == b["score"] and a["faults"] == b["faults"] and a["forfeit"] is b["forfeit"] is None
        assert a["steps"] == b["steps"] == 200 and a["version"]["shots"] == b["version"]["shots"]
