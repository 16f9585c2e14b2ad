"""The double round-robin: n (n - 1) games, every ordered pair once, deterministic order and seeds."""

from __future__ import annotations

import itertools
from collections import Counter

import pytest

from tournament.schedule import GameSpec, double_round_robin, game_seed


@pytest.mark.parametrize("n", [2, 3, 4, 5, 6, 7, 8])
def test_every_ordered_pair_once(n: int) -> None:
    names = [f"agent{i}" for i in range(n)]
    games = double_round_robin(names, seed=7)
    assert len(games) == n * (n - 1)
    assert Counter((g.home, g.away) for g in games) == Counter(itertools.permutations(names, 2))
    assert [g.index for g in games] == list(range(n * (n - 1)))


@pytest.mark.parametrize("n", [4, 5])
def test_rounds_are_valid_and_return_leg_swaps_sides(n: int) -> None:
    names = [f"a{i}" for i in range(n)]
    games = double_round_robin(names, seed=0)
    by_round: dict[int, list[GameSpec]] = {}
    for g in games:
        by_round.setdefault(g.round, []).append(g)
    assert len(by_round) == 2 * (n - 1 + n % 2)
    for round_games in by_round.values():
        players = [p for g in round_games for p in (g.home, g.away)]
        assert len(players) == len(set(players)), "nobody plays twice in a round"
    half = len(games) // 2
    assert [(g.away, g.home) for g in games[:half]] == [(g.home, g.away) for g in games[half:]]
    # Each agent is at home n - 1 times over the two legs.
    assert Counter(g.home for g in games) == dict.fromkeys(names, n - 1)


def test_deterministic_order_and_seeds() -> None:
    names = ["red", "blue", "green"]
    a = double_round_robin(names, seed=3, steps=500, options={"realism": "noisy"})
    b = double_round_robin(names, seed=3, steps=500, options={"realism": "noisy"})
    assert a == b
    assert all(g.steps == 500 and g.options == {"realism": "noisy"} for g in a)
    # The seed depends on the tournament seed and the ordered pair only.
    assert {(g.home, g.away): g.seed for g in a} == {(h, w): game_seed(3, h, w) for h, w in
                                                    itertools.permutations(names, 2)}
    assert game_seed(3, "red", "blue") != game_seed(3, "blue", "red")
    assert game_seed(3, "red", "blue") != game_seed(4, "red", "blue")
    assert len({g.seed for g in a}) == len(a)
    # sha256 of the tournament seed and the pair: the same value in every Python version and process
    assert game_seed(3, "red", "blue") == 7226099702710872945
    reordered = double_round_robin(["green", "red", "blue"], seed=3, steps=500)
    assert {(g.home, g.away): g.seed for g in reordered} == {(g.home, g.away): g.seed for g in a}


def test_bad_participants() -> None:
    with pytest.raises(ValueError, match="at least 2"):
        double_round_robin(["solo"], seed=0)
    with pytest.raises(ValueError, match="repeated: x"):
        double_round_robin(["x", "y", "x"], seed=0)
