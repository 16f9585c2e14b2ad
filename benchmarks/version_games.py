"""Full games of one version against opponents, on both sides: the version's faults, penalty points, goals conceded
and scored, and its shots, per game and in total.

    python benchmarks/version_games.py [--version striker] [--opponents baseline guard aggressive] [--seeds 0]
                                       [--steps 45000] [--realism ideal] [--workers 1] [--json PATH]
    python benchmarks/version_games.py --version striker --summarize MATCH_JSON [MATCH_JSON ...] [--json PATH]

Each game is ``airhockey match`` (tournament.game.run_match: each agent in its own process under the 20 ms rule),
played once with the version at home (agent 1, at -x) and once away. ``--workers`` plays that many games at once;
the agents' step times (and so the 20 ms rule's overruns) then share the cores. The figures, per game: the score;
the version's faults, penalty points (by kind), overruns, goals conceded, goals from its shots and own goals; its
shots, on target, median and fastest shot speed, step time p99 and max; the opponent's shots and saves. A forfeit is
reported with its reason and counted apart. ``--summarize`` plays nothing and reads games saved by ``airhockey match
--json`` instead (the same figures).
"""

from __future__ import annotations

import argparse
import concurrent.futures as cf
import json
import multiprocessing as mp
import sys
import time
from pathlib import Path
from typing import Any

# benchmarks/arena.py would shadow the arena package: put the project root first on the path.
sys.path[0] = str(Path(__file__).resolve().parents[1])

from agent.versions import AgentVersionError, resolve_participant  # noqa: E402
from tournament.game import run_match  # noqa: E402

#: one game: (version side "home" | "away", opponent, seed)
Game = tuple[str, str, int]


def schedule(opponents: list[str], seeds: list[int]) -> list[Game]:
    """Every opponent at every seed, the version at home and then away."""
    return [(side, opponent, seed) for seed in seeds for opponent in opponents for side in ("home", "away")]


def game_summary(version: str, game: Game, steps: int, realism: str) -> dict[str, Any]:
    """Play one game and return its figures from the version's side (see the module docstring)."""
    side, opponent, seed = game
    home, away = (version, opponent) if side == "home" else (opponent, version)
    started = time.perf_counter()
    match, failed, reason = run_match(home, away, steps, seed, realism=realism)
    wall = time.perf_counter() - started
    if match is None:
        return {"version_side": side, "opponent": opponent, "seed": seed, "wall_s": round(wall, 1),
                "forfeit": "version" if failed == side else "opponent", "reason": reason}
    return summarize_match(game, match.summary(), wall)


def summarize_match(game: Game, summary: dict[str, Any], wall_s: float) -> dict[str, Any]:
    """A played game's figures from the version's side: ``summary`` is ``MatchResult.summary()`` (what
    ``airhockey match --json`` writes), ``game`` says on which side the version played."""
    side, opponent, seed = game
    ours, theirs = (0, 1) if side == "home" else (1, 0)
    forfeit = summary.get("forfeit")
    stats = summary["statistics"]["sides"]
    mine, other = stats[ours], stats[theirs]

    def pair(key: str) -> list:
        return [summary[key][ours], summary[key][theirs]]

    return {
        "version_side": side, "opponent": opponent, "seed": seed, "wall_s": round(wall_s, 1),
        "score": pair("score"), "goals": pair("goals"), "faults": pair("faults"),
        "penalty_points": pair("penalty_points"), "overruns": pair("overruns"), "steps": summary["steps"],
        # the match names the failing agent 1 or 2 (0: both)
        "forfeit": None if forfeit is None else ("version" if forfeit in (0, ours + 1) else "opponent"),
        "reason": summary.get("forfeit_reason", ""),
        "version": {key: mine[key] for key in ("shots", "shots_on_target", "goals_from_shots", "own_goals",
                                               "median_shot_speed", "fastest_shot", "step_ms_p99", "step_ms_max",
                                               "penalty_points_by_kind")},
        "opponent_stats": {key: other[key] for key in ("shots", "shots_on_target", "saves", "goals_from_shots",
                                                        "own_goals")},
    }


def totals(games: list[dict[str, Any]]) -> dict[str, Any]:
    """The version's sums over the played games (forfeits counted apart)."""
    played = [g for g in games if "score" in g]
    return {
        "games": len(games),
        "forfeits": {"by_version": sum(g.get("forfeit") == "version" for g in games),
                     "by_opponent": sum(g.get("forfeit") == "opponent" for g in games)},
        "won": sum(g["score"][0] > g["score"][1] for g in played),
        "drawn": sum(g["score"][0] == g["score"][1] for g in played),
        "lost": sum(g["score"][0] < g["score"][1] for g in played),
        "faults": sum(g["faults"][0] for g in played),
        "penalty_points": round(sum(g["penalty_points"][0] for g in played), 3),
        "overruns": sum(g["overruns"][0] for g in played),
        "goals_conceded": sum(g["goals"][1] for g in played),
        "goals_scored": sum(g["goals"][0] for g in played),
        "goals_from_shots": sum(g["version"]["goals_from_shots"] for g in played),
        "shots": sum(g["version"]["shots"] for g in played),
        "shots_on_target": sum(g["version"]["shots_on_target"] for g in played),
    }


def _play(args: tuple[str, Game, int, str]) -> dict[str, Any]:
    return game_summary(*args)


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--version", default="striker", help="the version that plays every game (default: striker)")
    parser.add_argument("--opponents", nargs="+", default=["baseline", "guard", "aggressive"],
                        help="its opponents, versions or YAML files (default: baseline guard aggressive)")
    parser.add_argument("--seeds", nargs="+", type=int, default=[0], help="game seeds (default: 0)")
    parser.add_argument("--steps", type=int, default=45_000, help="control steps per game (default: 45000)")
    parser.add_argument("--realism", default="ideal", help="ideal, noisy or a profile YAML (default: ideal)")
    parser.add_argument("--workers", type=int, default=1, help="games played at once (default: 1)")
    parser.add_argument("--json", default=None, help="also write the games and the totals as JSON to this path")
    parser.add_argument("--summarize", nargs="+", default=None, metavar="MATCH_JSON",
                        help="play nothing: read games saved by 'airhockey match --json' in which --version played "
                             "(home or away) instead (default: play the games)")
    args = parser.parse_args(argv)
    if args.steps < 1 or args.workers < 1:
        parser.error("--steps and --workers must be positive")
    started = time.perf_counter()
    if args.summarize is not None:
        try:
            games = [saved_game(args.version, Path(path)) for path in args.summarize]
        except ValueError as exc:
            parser.error(str(exc))
        return report(args, argv, games, started)
    try:
        for name in [args.version, *args.opponents]:
            resolve_participant(name)
    except AgentVersionError as exc:
        parser.error(str(exc).splitlines()[0])
    jobs = [(args.version, game, args.steps, args.realism) for game in schedule(args.opponents, args.seeds)]
    games: list[dict[str, Any]] = []
    if args.workers == 1:
        for job in jobs:
            games.append(_play(job))
            print(game_line(games[-1]), flush=True)
    else:
        # an executor's workers, unlike a multiprocessing.Pool's (daemonic), may start the agents' own processes
        with cf.ProcessPoolExecutor(min(args.workers, len(jobs)), mp_context=mp.get_context("spawn")) as pool:
            for game in pool.map(_play, jobs):  # in schedule order, each printed once it and those before are in
                games.append(game)
                print(game_line(game), flush=True)
    return report(args, argv, games, started, printed=True)


def saved_game(version: str, path: Path) -> dict[str, Any]:
    """:func:`summarize_match` of a game saved by ``airhockey match --json`` in which ``version`` played."""
    try:
        summary = json.loads(path.read_text())
        home, away, seed = summary["home"], summary["away"], int(summary["seed"])
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise ValueError(f"{path}: not a game saved by 'airhockey match --json' ({exc})") from None
    if version not in (home, away):
        raise ValueError(f"{path}: {version!r} did not play in it ({home} vs {away})")
    side, opponent = ("home", away) if home == version else ("away", home)
    game = summarize_match((side, opponent, seed), summary, float(summary.get("wall_s", 0.0)))
    game["realism"] = summary.get("realism", "ideal")
    return game


def game_line(g: dict[str, Any]) -> str:
    """One game's line of the report, from the version's side."""
    if "score" not in g:
        return f"{g['version_side']} vs {g['opponent']} seed {g['seed']}: forfeit by {g['forfeit']} ({g['reason']})"
    v = g["version"]
    return (f"{g['version_side']:4s} vs {g['opponent']:12s} seed {g['seed']}: {g['score'][0]}-{g['score'][1]}, "
            f"faults {g['faults'][0]}/{g['faults'][1]}, penalty {g['penalty_points'][0]:g}, "
            f"overruns {g['overruns'][0]}, shots {v['shots']} ({v['shots_on_target']} on target, "
            f"{v['goals_from_shots']} goals), median {v['median_shot_speed']} m/s, step p99 {v['step_ms_p99']:.2f} ms")


def report(args: argparse.Namespace, argv: list[str] | None, games: list[dict[str, Any]],
           started: float, printed: bool = False) -> dict[str, Any]:
    """Print the games (unless ``printed`` already) and their totals, write the JSON if asked, and return the
    report."""
    if not printed:
        for g in games:
            print(game_line(g))
    total = totals(games)
    print(f"{args.version}: {total['games']} games, won {total['won']} drawn {total['drawn']} lost {total['lost']}; "
          f"faults {total['faults']}, penalty points {total['penalty_points']:g}, overruns {total['overruns']}, "
          f"goals conceded {total['goals_conceded']}, scored {total['goals_scored']} "
          f"({total['goals_from_shots']} from its shots); forfeits {total['forfeits']}; "
          f"{time.perf_counter() - started:.0f} s")
    out = {"command": "python benchmarks/version_games.py " + " ".join(argv if argv is not None else sys.argv[1:]),
           "version": args.version, "games": games, "totals": total}
    if args.summarize is None:
        out.update(steps=args.steps, realism=args.realism)
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=1, default=float))
    return out


if __name__ == "__main__":
    main()
