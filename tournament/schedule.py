"""The league schedule: a home/away double round-robin in which every ordered pair (home, away) plays once.

Order (deterministic, so a resumed tournament replays exactly the games it has not finished): the first leg is the
circle method's n - 1 rounds (n rounded up to even with a bye), with the fixed player's side alternating by round so
nobody is at home all the time; the return leg repeats the first leg's rounds with sides swapped. Every game carries
a seed derived only from the tournament seed and its (home, away) pair, so the same pair gets the same seed whatever
the participants' order or the game's position.

A caller may also give its own schedule (the SPRT's home/away pairs, which may pit an agent against itself):
:func:`check_schedule` validates it, and :func:`schedule_to_json` / :func:`schedule_from_json` store it in a
tournament's config and read it back.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field
from typing import Any

#: one stored game of a given schedule: [home, away, seed, round] (its index is its position)
ScheduleRow = list[Any]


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


def check_schedule(schedule: list[GameSpec], participants: list[str], steps: int,
                   options: dict[str, Any] | None) -> None:
    """Raise ValueError (one line) unless ``schedule`` is a playable schedule of a tournament of ``participants``:
    at least one game, indices 0, 1, ... in order, every side one of the (distinct) participants (an agent may
    meet itself), integer seeds, and every game with the tournament's ``steps`` and ``options``, which the
    tournament stores once for all its games."""
    if not participants:
        raise ValueError("a tournament needs at least 1 participant")
    if len(set(participants)) != len(participants):
        dupes = sorted({p for p in participants if participants.count(p) > 1})
        raise ValueError(f"participant names must be unique; repeated: {', '.join(dupes)}")
    if steps <= 0:
        raise ValueError(f"steps must be positive, got {steps}")
    if not isinstance(schedule, list) or not schedule:
        raise ValueError("a given schedule must be a non-empty list of GameSpec")
    known = set(participants)
    for position, spec in enumerate(schedule):
        if not isinstance(spec, GameSpec):
            raise ValueError(f"schedule entry {position} is a {type(spec).__name__}, not a GameSpec")
        if spec.index != position:
            raise ValueError(f"schedule entry {position} has index {spec.index}; indices must be 0, 1, ... in order")
        strangers = sorted({spec.home, spec.away} - known)
        if strangers:
            raise ValueError(f"game {position} names {', '.join(strangers)}, not among the participants")
        if not isinstance(spec.seed, int) or isinstance(spec.seed, bool):
            raise ValueError(f"game {position} has seed {spec.seed!r}, not an integer")
        if spec.steps != steps:
            raise ValueError(f"game {position} has {spec.steps} steps, the tournament {steps}")
        if spec.options != dict(options or {}):
            raise ValueError(f"game {position}'s options differ from the tournament's")


def schedule_to_json(schedule: list[GameSpec]) -> list[ScheduleRow]:
    """A checked schedule as JSON rows [home, away, seed, round]; steps and options are the tournament's."""
    return [[spec.home, spec.away, int(spec.seed), int(spec.round)] for spec in schedule]


def schedule_from_json(rows: list[ScheduleRow], steps: int, options: dict[str, Any] | None) -> list[GameSpec]:
    """The schedule stored by :func:`schedule_to_json`, with the tournament's ``steps`` and ``options``."""
    specs = []
    for index, row in enumerate(rows):
        if not (isinstance(row, list) and len(row) == 4):
            raise ValueError(f"stored schedule row {index} is {row!r}, not [home, away, seed, round]")
        home, away, seed, round_no = row
        specs.append(GameSpec(index=index, home=str(home), away=str(away), seed=int(seed), steps=int(steps),
                              options=dict(options or {}), round=int(round_no)))
    return specs
