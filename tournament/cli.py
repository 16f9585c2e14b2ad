"""The ``airhockey`` command line.

    airhockey agents                               list the shipped agent versions
    airhockey match A B [--steps] [--seed] [--realism] [--record DIR]
    airhockey tournament [VERSIONS...] [--steps] [--workers] [--db PATH] [--resume] [--json PATH] [--ray ADDRESS]
    airhockey leaderboard [--db PATH] [--json PATH]
    airhockey replay GAME --video out.mp4 [--db PATH]
    airhockey fsm VERSION [--mermaid]              the strategy's states, transitions and guards
    airhockey evaluate AGENT --task defend [--episodes] [--robot] [--realism] [--workers] [--seed] [--json]

Errors in what the user gave (an unknown version, a malformed YAML, a checkpoint whose sha256 differs, an
unreadable database) print one line and exit with status 2; nothing is half-written.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path
from typing import Any

from rich.console import Console
from rich.table import Table

from agent.versions import AgentVersionError, registered_versions, resolve_participant

DEFAULT_DB = "results/tournament.sqlite"
#: the README's quick tournament: one minute of game time per game
QUICK_STEPS = 3000

# Piped output (CI logs, files) would otherwise be cut to 80 columns and truncate the standings.
console = Console() if sys.stdout.isatty() else Console(width=150)


class UsageError(Exception):
    """A problem with what the user asked for: reported as one line, exit status 2."""


def _write_json(path: str | None, payload: Any) -> None:
    if not path:
        return
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = target.with_suffix(target.suffix + ".tmp")
    tmp.write_text(json.dumps(payload, indent=2, default=float))
    tmp.replace(target)  # atomic: a reader never sees half a file


def cmd_agents(args: argparse.Namespace) -> int:
    table = Table(title="Agent versions")
    for col in ("name", "version", "factory", "order", "checkpoints", "description"):
        table.add_column(col)
    for v in registered_versions().values():
        table.add_row(v.name, str(v.version), v.factory, str(v.interpolation_order), str(len(v.checkpoints)),
                      v.description)
    console.print(table)
    return 0


def _validate_participants(names: list[str]) -> list[str]:
    for name in names:
        resolve_participant(name).verify_checkpoints()
    return names


def cmd_match(args: argparse.Namespace) -> int:
    from tournament.game import run_match, save_recording

    _validate_participants([args.home, args.away])
    with console.status(f"{args.home} vs {args.away}, {args.steps} steps"):
        match, failed, reason = run_match(args.home, args.away, args.steps, args.seed, realism=args.realism,
                                          record=args.record is not None)
    if match is None:
        console.print(f"[red]{failed} agent failed to start: {reason.splitlines()[0]}")
        return 1
    table = Table(title=f"{args.home} (home) vs {args.away} (away)")
    for col in ("", "score", "goals", "faults", "penalty", "20 ms overruns"):
        table.add_column(col)
    for i, name in enumerate((args.home, args.away)):
        table.add_row(name, str(match.score[i]), str(match.goals[i]), str(match.faults[i]),
                      f"{match.penalty_points[i]:g}", str(match.overruns[i]))
    console.print(table)
    verdict = {"home": f"{args.home} wins", "away": f"{args.away} wins", "draw": "draw"}[match.result]
    if match.forfeit:
        verdict += f" (forfeit: {reason.splitlines()[0]})"
    console.print(f"{verdict}; {match.steps} steps in {match.wall_s:.1f} s")
    if args.record:
        path = save_recording(match, args.record, {"home": args.home, "away": args.away, "seed": args.seed,
                                                   "realism": args.realism})
        console.print(f"recorded to {path}/ (replay: airhockey replay {path} --video out.mp4)")
    return 0


def _standings_payload(results: list, participants: list[str], steps: int) -> tuple[Any, dict]:
    from tournament.standings import blocks_for_steps, compute_standings, standings_json

    rows = compute_standings(results, participants, blocks_per_game=blocks_for_steps(steps))
    payload = standings_json(rows)
    payload["games"] = [{"index": r.index, "home": r.home, "away": r.away, "score": [r.home_goals, r.away_goals],
                         "result": r.result, "penalties": [r.home_penalty, r.away_penalty], "forfeit": r.forfeit,
                         "seed": r.seed} for r in results]
    return rows, payload


def cmd_tournament(args: argparse.Namespace) -> int:
    from tournament.game import play_game
    from tournament.runner import run_tournament
    from tournament.standings import standings_table

    participants = args.versions or sorted(registered_versions())
    if len(set(participants)) != len(participants) or len(participants) < 2:
        raise UsageError("a tournament needs at least two distinct participants")
    _validate_participants(participants)
    options = {"realism": args.realism}
    tid, results = run_tournament(participants, play_game, args.db, steps=args.steps, seed=args.seed,
                                  workers=args.workers, resume=args.resume, options=options,
                                  progress=not args.quiet, ray_address=args.ray)
    rows, payload = _standings_payload(results, participants, args.steps)
    console.print(standings_table(rows, title=f"Tournament {tid} ({len(results)} games, {args.steps} steps each)"))
    _write_json(args.json, payload)
    return 0


def _open_db(path: str) -> Any:
    from tournament.storage import ResultsDB

    if not Path(path).exists():
        raise UsageError(f"no results database at {path}")
    return ResultsDB(path, create=False)


def cmd_leaderboard(args: argparse.Namespace) -> int:
    from tournament.standings import standings_table

    with _open_db(args.db) as db:
        tid = args.tournament if args.tournament is not None else db.latest_tournament()
        if tid is None:
            raise UsageError(f"{args.db} holds no tournament")
        info = db.tournament(tid)
        results = db.results(tid)
    rows, payload = _standings_payload(results, list(info.participants), int(info.config.get("steps", 45_000)))
    console.print(standings_table(rows, title=f"Tournament {tid}: {len(results)} games"))
    _write_json(args.json, payload)
    return 0


def cmd_replay(args: argparse.Namespace) -> int:
    """Replay a recorded match directory, or re-simulate a stored tournament game from its seed."""
    import numpy as np

    from arena.render import write_video
    from arena.world import AirHockeyWorld

    source = Path(args.game)
    if source.is_dir():
        states_file = source / "states.npy"
        if not states_file.exists():
            raise UsageError(f"{source} has no states.npy (record a match with --record DIR)")
        states = np.load(states_file)
    else:
        from tournament.game import run_match

        try:
            index = int(args.game)
        except ValueError:
            raise UsageError(f"GAME must be a recording directory or a game index, got {args.game!r}") from None
        with _open_db(args.db) as db:
            tid = db.latest_tournament()
            games = {r.index: r for r in db.results(tid)} if tid is not None else {}
            steps = db.tournament(tid).config.get("steps") if tid is not None else None
        if index not in games:
            raise UsageError(f"game {index} is not among the finished games of tournament {tid}")
        game = games[index]
        with console.status(f"re-simulating game {index}: {game.home} vs {game.away}"):
            match, _, _ = run_match(game.home, game.away, int(steps), int(game.seed), record=True)
        if match is None:
            raise UsageError("an agent failed to start; cannot replay")
        states = match.recording
    world = AirHockeyWorld("iiwa14", 2)
    every = max(1, args.every)
    with console.status(f"rendering {len(states[::every])} frames"):
        path = write_video(world.model, states, args.video, every=every, width=args.width, height=args.height)
    console.print(f"wrote {path}")
    return 0


def cmd_fsm(args: argparse.Namespace) -> int:
    """The strategy of a hierarchical agent version: states, transitions and guards, or a Mermaid diagram."""
    from agent import strategy

    version = resolve_participant(args.version)
    if "strategy" not in version.params:
        raise UsageError(f"agent {version.name} has no finite-state strategy (factory {version.factory})")
    params = version.params["strategy"]
    print(strategy.mermaid(params) if args.mermaid else strategy.describe(params))
    return 0


def cmd_evaluate(args: argparse.Namespace) -> int:
    from arena.evaluation import evaluate

    factory = args.agent
    kwargs: dict[str, Any] = {}
    if ":" not in factory:
        version = resolve_participant(factory)
        version.verify_checkpoints()
        factory = version.factory
        kwargs = dict(version.params)
    report = evaluate(factory, args.task, episodes=args.episodes, robot=args.robot, realism=args.realism,
                      workers=args.workers, seed=args.seed, progress=not args.quiet, agent_kwargs=kwargs)
    table = Table(title=f"{args.agent} on {args.task} ({report['episodes']} episodes, {args.robot}, {args.realism})")
    table.add_column("figure")
    table.add_column("value")
    lo, hi = report["success_ci95"]
    table.add_row("success rate", f"{report['success_rate']:.3f}  [{lo:.3f}, {hi:.3f}]")
    for kind, points in report["penalty_points"].items():
        table.add_row(f"penalty: {kind}", f"{points:g}")
    table.add_row("deployability", report["deployability"])
    table.add_row("step ms median / p99 / max",
                  f"{report['step_ms_median']:.2f} / {report['step_ms_p99']:.2f} / {report['step_ms_max']:.2f}")
    console.print(table)
    _write_json(args.json, report)
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="airhockey", description="Robot air hockey lab")
    sub = parser.add_subparsers(dest="command", required=True)

    sub.add_parser("agents", help="list the shipped agent versions").set_defaults(fn=cmd_agents)

    p = sub.add_parser("match", help="play one game between two agents")
    p.add_argument("home")
    p.add_argument("away")
    p.add_argument("--steps", type=int, default=QUICK_STEPS)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--realism", default="ideal")
    p.add_argument("--record", metavar="DIR", default=None)
    p.set_defaults(fn=cmd_match)

    p = sub.add_parser("tournament", help="double round-robin of agent versions (default: all shipped)")
    p.add_argument("versions", nargs="*")
    p.add_argument("--steps", type=int, default=QUICK_STEPS)
    p.add_argument("--workers", type=int, default=max(1, min(2, os.cpu_count() or 1)))
    p.add_argument("--db", default=DEFAULT_DB)
    p.add_argument("--resume", action="store_true")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--realism", default="ideal")
    p.add_argument("--json", default=None)
    p.add_argument("--ray", metavar="ADDRESS", default=None,
                   help="play the games on a Ray cluster ('auto', 'local' or ray://host:port; needs the ray extra)")
    p.add_argument("--quiet", action="store_true")
    p.set_defaults(fn=cmd_tournament)

    p = sub.add_parser("leaderboard", help="standings of a stored tournament")
    p.add_argument("--db", default=DEFAULT_DB)
    p.add_argument("--tournament", type=int, default=None)
    p.add_argument("--json", default=None)
    p.set_defaults(fn=cmd_leaderboard)

    p = sub.add_parser("replay", help="render a recorded match or a stored tournament game to video")
    p.add_argument("game", help="a directory written by 'match --record', or a game index in --db")
    p.add_argument("--video", required=True)
    p.add_argument("--db", default=DEFAULT_DB)
    p.add_argument("--every", type=int, default=2, help="render every k-th control step")
    p.add_argument("--width", type=int, default=640)
    p.add_argument("--height", type=int, default=360)
    p.set_defaults(fn=cmd_replay)

    p = sub.add_parser("fsm", help="print an agent version's strategy (states, transitions, guards)")
    p.add_argument("version")
    p.add_argument("--mermaid", action="store_true", help="a Mermaid stateDiagram instead of text")
    p.set_defaults(fn=cmd_fsm)

    p = sub.add_parser("evaluate", help="success and deployability of an agent on a task")
    p.add_argument("agent", help="a registered version or module:function")
    p.add_argument("--task", required=True, choices=["hit", "defend", "prepare", "counter_attack"])
    p.add_argument("--episodes", type=int, default=1000)
    p.add_argument("--robot", default="iiwa14")
    p.add_argument("--realism", default="ideal")
    p.add_argument("--workers", type=int, default=1)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--json", default=None)
    p.add_argument("--quiet", action="store_true")
    p.set_defaults(fn=cmd_evaluate)
    return parser


def main(argv: list[str] | None = None) -> int:
    from tournament.runner import TournamentError
    from tournament.storage import ResultsDBError

    args = build_parser().parse_args(argv)
    try:
        return args.fn(args)
    except (UsageError, AgentVersionError, ResultsDBError, TournamentError, ValueError) as exc:
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        Console(stderr=True, soft_wrap=True).print(f"[red]error:[/red] {first}", highlight=False)
        return 2
    except BrokenPipeError:  # output piped into `head` and friends
        sys.stderr.close()
        return 0
    except KeyboardInterrupt:
        Console(stderr=True).print("interrupted; finished games are saved (use --resume)")
        return 130


if __name__ == "__main__":
    sys.exit(main())
