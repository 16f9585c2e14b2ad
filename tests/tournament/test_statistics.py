"""Match statistics summed per participant (tournament.statistics) on hand-made game statistics."""

import pytest

from tournament.results import GameResult
from tournament.statistics import COUNTS, participant_statistics, statistics_table


def _side(shots: int, on_target: int, faced: int, saves: int, speeds: list[float], own_half: int, moving_opp: int,
          median_ms: float, p99_ms: float, max_ms: float, penalties: dict) -> dict:
    side = dict.fromkeys(COUNTS, 0)
    side.update(shots=shots, shots_on_target=on_target, shots_on_target_faced=faced, saves=saves, touches=shots + saves,
                own_half_steps=own_half, moving_steps_in_opponent_half=moving_opp, shot_speeds=speeds,
                step_ms_median=median_ms, step_ms_p99=p99_ms, step_ms_max=max_ms, penalty_points_by_kind=penalties)
    return side


def _game(index: int, home: str, away: str, sides: list[dict], steps: int, moving: int) -> GameResult:
    return GameResult(index=index, home=home, away=away, home_goals=0, away_goals=0, home_penalty=0.0,
                      away_penalty=0.0, result="draw", stats={"steps": steps, "moving_steps": moving, "sides": sides})


def test_sums_pooled_speeds_and_recomputed_shares():
    games = [
        _game(0, "red", "blue", [_side(4, 2, 1, 1, [1.0, 2.0, 3.0, 4.0], 600, 100, 1.0, 3.0, 9.0, {"ee": 3.0}),
                                 _side(2, 1, 2, 1, [0.5, 0.7], 400, 50, 2.0, 4.0, 5.0, {})], 1000, 300),
        _game(1, "blue", "red", [_side(0, 0, 0, 0, [], 1000, 0, 2.5, 2.6, 2.7, {}),
                                 _side(1, 0, 0, 0, [5.0], 2000, 500, 3.0, 8.0, 8.5, {"ee": 3.0, "jerk": 1.0})],
              3000, 700),
        GameResult(index=2, home="red", away="blue", home_goals=3, away_goals=0, home_penalty=0.0, away_penalty=0.0,
                   result="home", forfeit="blue", forfeit_reason="build: no module"),  # no statistics
    ]
    red = participant_statistics(games, "red")
    assert (red.games, red.steps, red.moving_steps) == (2, 4000, 1000)
    assert (red.shots, red.shots_on_target, red.shots_on_target_faced, red.saves) == (5, 2, 1, 1)
    assert red.on_target_share == pytest.approx(0.4) and red.save_share == 1.0
    assert red.own_half_share == pytest.approx(2600 / 4000)
    assert red.opponent_half_share_moving == pytest.approx(600 / 1000)
    assert red.fastest_shot == 5.0 and red.median_shot_speed == 3.0  # the median of all five shots
    assert (red.step_ms_median, red.step_ms_p99, red.step_ms_max) == (2.0, 8.0, 9.0)
    assert red.penalty_points_by_kind == {"ee": 6.0, "jerk": 1.0}
    assert red.to_dict()["shots_per_game"] == 2.5
    blue = participant_statistics(games, "blue")
    assert (blue.games, blue.shots, blue.save_share, blue.own_half_share) == (2, 2, 0.5, 1400 / 4000)
    assert participant_statistics(games[2:], "red").games == 0


def test_the_table_has_a_column_per_agent_and_dashes_without_statistics():
    from rich.console import Console

    games = [_game(0, "red", "blue", [_side(4, 2, 1, 1, [1.0, 2.0, 3.0, 4.0], 600, 100, 1.0, 3.0, 9.0, {}),
                                      _side(0, 0, 2, 1, [], 400, 50, 2.0, 4.0, 5.0, {})], 1000, 300)]
    console = Console(width=200, record=True)
    console.print(statistics_table([(a, participant_statistics(games, a)) for a in ("red", "blue", "green")]))
    text = console.export_text()
    assert "│ on target %" in text and "50 │" in text  # red: 2 of 4 on target
    shots = next(line for line in text.splitlines() if line.startswith("│ shots "))
    assert [cell.strip() for cell in shots.split("│")[2:5]] == ["4.0", "0.0", "-"]


def test_a_participant_sums_every_count_the_referee_keeps_per_side():
    from dataclasses import fields

    assert len(COUNTS) == 13 and "shots_on_target" in COUNTS
    assert set(COUNTS) <= {f.name for f in fields(participant_statistics([], "x"))}
