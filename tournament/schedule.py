"""The league schedule: a home/away double round-robin in which every ordered pair (home, away) plays once.

Order (deterministic, so a resumed tournament replays exactly the games it has not finished): the first leg is the
circle method's n - 1 rounds (n rounded up to even with a bye), with the fixed player's side alternating by round so
nobody is at home all the time; the return leg repeats the first leg's rounds with sides swapped. Every game carries
a seed derived only from the tournament seed and its (home, away) pair, so the same pair gets the same seed whatever
the participants' order or the game's position.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field
from typing import Any


@dataclass(frozen=True)
class GameSpec:
    """Everything a game function needs to play one game: who, which seed, how long, and the options.

    ``options`` carries the tournament-wide settings a game function understands (realism profile, agent
    factories, ...); it must be JSON-serialisable, as it is part of the stored tournament config.
    """

    index: int
    home: str
    away: str
    seed: int
    steps: int
    options: dict[str, Any] = field(default_factory=dict, hash=False)
    round: int = 0


def game_seed(tournament_seed: int, home: str, away: str) -> int:
    """A 63-bit seed for the game (home, away) of a tournament; stable across Python versions and processes."""
    digest = hashlib.sha256(f"airhockey-game:{tournament_seed}:{home}:{away}".encode()).digest()
    return int.from_bytes(digest[:8], "big") >> 1


def circle_rounds(participants: list[str]) -> list[list[tuple[str, str]]]:
    """The circle method's single round-robin: n - 1 rounds (n even) of (home, away) pairs; byes are dropped."""
    players: list[str | None] = list(participants)
    if len(players) % 2:
        players.append(None)
    n = len(players)
    rounds: list[list[tuple[str, str]]] = []
    for r in range(n - 1):
        games = []
        for i in range(n // 2):
            a, b = players[i], players[n - 1 - i]
            # The first seat never moves; alternate its side so it is not at home in every round.
            if i == 0 and r % 2 == 1:
                a, b = b, a
            if a is not None and b is not None:
                games.append((a, b))
        rounds.append(games)
        # Rotate every seat but the first one step clockwise.
        players = [players[0], players[-1], *players[1:-1]]
    return rounds


def double_round_robin(participants: list[str], seed: int, steps: int = 45_000,
                       options: dict[str, Any] | None = None) -> list[GameSpec]:
    """n (n - 1) games: the circle-method first leg, then the return leg with sides swapped; indices 0, 1, ..."""
    if len(participants) < 2:
        raise ValueError(f"a tournament needs at least 2 participants, got {len(participants)}")
    if len(set(participants)) != len(participants):
        dupes = sorted({p for p in participants if participants.count(p) > 1})
        raise ValueError(f"participant names must be unique; repeated: {', '.join(dupes)}")
    if steps <= 0:
        raise ValueError(f"steps must be positive, got {steps}")
    first_leg = circle_rounds(list(participants))
    legs = [first_leg, [[(away, home) for home, away in games] for games in first_leg]]
    specs: list[GameSpec] = []
    round_no = 0
    for leg in legs:
        for games in leg:
            for home, away in games:
                specs.append(GameSpec(index=len(specs), home=home, away=away, seed=game_seed(seed, home, away),
                                      steps=steps, options=dict(options or {}), round=round_no))
            round_no += 1
    return specs
