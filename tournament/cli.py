"""The ``airhockey`` command line (``airhockey COMMAND --help`` lists every option with its default).

    airhockey agents                               list the shipped agent versions
    airhockey match A B [--steps] [--seed] [--realism] [--timeout] [--record DIR] [--json PATH]
    airhockey tournament [VERSIONS...] [--steps] [--seed] [--realism] [--timeout] [--workers] [--ray ADDRESS]
                         [--db PATH] [--resume] [--tournament ID] [--json PATH] [--quiet]
    airhockey sprt A B [--elo0] [--elo1] [--alpha] [--beta] [--model] [--steps] [--seed] [--realism] [--timeout]
                   [--workers] [--max-games N] [--db PATH] [--resume]
    airhockey leaderboard [--db PATH] [--tournament ID] [--json PATH]
    airhockey report --out report.html [--db PATH] [--tournament ID]   one self-contained HTML page of a tournament
    airhockey replay GAME --video out.mp4 [--db PATH] [--tournament ID]
    airhockey fsm VERSION [--mermaid]              the strategy's states, transitions and guards
    airhockey evaluate AGENT --task defend [--episodes] [--robot] [--realism] [--workers] [--seed] [--json]

``sprt`` plays home/away pairs of A against B until a sequential probability ratio test decides
(``tournament/sprt.py``); ``sprt ... --resume`` is the same command again and continues the stored test.

``tournament --resume`` continues a stored tournament with the participants, steps, seed, realism and timeout read
from its database, as chess-engine tournament managers recover from their own state: an option given with
``--resume`` must agree with the stored one, an option left out takes the stored value.

Errors in what the user gave (an unknown version, a malformed YAML, a checkpoint whose sha256 differs, an
unreadable database, a resume that conflicts with the stored tournament) print one line and exit with status 2;
nothing is half-written.
"""

from __future__ import annotations

import argparse
import dataclasses
import inspect
import json
import os
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from rich.console import Console
from rich.table import Table

from agent.versions import AgentVersionError, registered_versions, resolve_participant
from arena.match import DEFAULT_MATCH_STEPS
from arena.realism import PROFILES, load_realism
from arena.render import write_video
from arena.specs import ROBOTS
from arena.tasks import TASK_NAMES
from arena.tasks.evaluation import evaluate
from tournament.game import HARD_TIMEOUT_S, play_game, run_match
from tournament.results import BOTH
from tournament.runner import TournamentError, run_tournament, tournament_to_resume
from tournament.sprt import MODELS, SprtHypotheses, SprtState, run_sprt, status_line

DEFAULT_DB = "results/tournament.sqlite"
#: the SPRT's own database, so that its tests (one tournament each) stay out of the league's leaderboard
DEFAULT_SPRT_DB = "results/sprt.sqlite"
#: the README's quick tournament: one minute of game time per game
QUICK_STEPS = 3000
#: the seed of a match or tournament when none is given
DEFAULT_SEED = 0
#: local game workers: two by default (a game runs two agent processes), fewer on a one-core machine
DEFAULT_WORKERS = max(1, min(2, os.cpu_count() or 1))

# Piped output (CI logs, files) would otherwise be cut to 80 columns and truncate the standings.
console = Console() if sys.stdout.isatty() else Console(width=150)


class UsageError(Exception):
    """A problem with what the user asked for: reported as one line, exit status 2."""


def _keyword_defaults(fn: Callable[..., Any]) -> dict[str, Any]:
    """The keyword defaults of ``fn``: the CLI shows and uses the library's own defaults instead of copies."""
    return {name: p.default for name, p in inspect.signature(fn).parameters.items()
            if p.default is not inspect.Parameter.empty}


MATCH_DEFAULTS = _keyword_defaults(run_match)
EVALUATE_DEFAULTS = _keyword_defaults(evaluate)
SPRT_DEFAULTS = _keyword_defaults(run_sprt)
VIDEO_DEFAULTS = _keyword_defaults(write_video)
#: replays show every second control step by default: half the frames, the same motion
REPLAY_EVERY = 2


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
    """Every participant resolved and built once before the first game (``tournament.game.check_participants``):
    one that cannot be is one line naming it, and nothing is played."""
    from tournament.game import ParticipantError, check_participants

    try:
        check_participants(names)
    except ParticipantError as exc:
        raise UsageError(str(exc)) from None
    return names


def cmd_match(args: argparse.Namespace) -> int:
    from tournament.game import save_recording
    from tournament.statistics import game_statistics, statistics_tables

    _validate_participants([args.home, args.away])
    load_realism(args.realism)  # a bad profile is one line here, not a failed game
    with console.status(f"{args.home} vs {args.away}, {args.steps} steps"):
        match, failed, reason = run_match(args.home, args.away, args.steps, args.seed, realism=args.realism,
                                          record=args.record is not None, timeout_s=args.timeout)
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
    home, away = game_statistics(match.statistics)
    for stats_table in statistics_tables([(args.home, home), (args.away, away)], "Statistics", console.width):
        console.print(stats_table)
    verdict = {"home": f"{args.home} wins", "away": f"{args.away} wins", "draw": "draw"}[match.result]
    if match.forfeit:
        verdict += f" (forfeit: {reason.splitlines()[0]})"
    console.print(f"{verdict}; {match.steps} steps in {match.wall_s:.1f} s")
    meta = {"home": args.home, "away": args.away, "seed": args.seed, "realism": args.realism}
    if args.record:
        path = save_recording(match, args.record, meta)
        console.print(f"recorded to {path}/ (replay: airhockey replay {path} --video out.mp4)")
    _write_json(args.json, {**meta, **match.summary()})
    return 0


def _standings_payload(results: list, participants: list[str], steps: int) -> tuple[Any, dict]:
    from tournament.standings import blocks_for_steps, compute_standings, standings_json

    rows = compute_standings(results, participants, blocks_per_game=blocks_for_steps(steps))
    payload = standings_json(rows)
    payload["games"] = [{"index": r.index, "home": r.home, "away": r.away, "score": [r.home_goals, r.away_goals],
                         "result": r.result, "penalties": [r.home_penalty, r.away_penalty], "forfeit": r.forfeit,
                         "forfeit_reason": r.forfeit_reason, "seed": r.seed, "stats": r.stats} for r in results]
    return rows, payload


def _print_standings(rows: Sequence[Any], results: Sequence[Any], title: str) -> None:
    """The 3/1/0 table, then the statistics per game of each agent in the same order."""
    from tournament.standings import standings_table
    from tournament.statistics import participant_statistics, statistics_tables

    console.print(standings_table(rows, title=title))
    counted = sum(1 for r in results if r.stats)
    named = [(row.agent, participant_statistics(results, row.agent)) for row in rows]
    for table in statistics_tables(named, f"Statistics per game ({counted} of {len(results)} games with statistics)",
                                   console.width):
        console.print(table)


def _stored_settings(config: dict[str, Any]) -> dict[str, Any]:
    """A stored tournament's settings by CLI option; an option an older database lacks has the game's default."""
    options = config.get("options", {})
    return {"versions": list(config["participants"]), "steps": int(config["steps"]), "seed": int(config["seed"]),
            "realism": options.get("realism", MATCH_DEFAULTS["realism"]),
            "timeout": float(options.get("timeout_s", HARD_TIMEOUT_S))}


def _resume_settings(args: argparse.Namespace) -> tuple[int, dict[str, Any], dict[str, Any]]:
    """The tournament to continue, its settings by CLI option and its stored game options, read from the database.

    An option given on the command line must agree with the stored one; an option left out takes the stored value.
    """
    info = tournament_to_resume(args.db, args.tournament)
    stored = _stored_settings(info.config)
    given = {"versions": args.versions or None, "steps": args.steps, "seed": args.seed, "realism": args.realism,
             "timeout": args.timeout}
    conflicts = [f"{'VERSIONS' if option == 'versions' else '--' + option} {_shown(value)} (stored: "
                 f"{_shown(stored[option])})" for option, value in given.items()
                 if value is not None and value != stored[option]]
    if conflicts:
        verb, them = ("differs", "it") if len(conflicts) == 1 else ("differ", "them")
        raise UsageError(f"cannot resume tournament {info.id}: {'; '.join(conflicts)} {verb} from the stored "
                         f"tournament; leave {them} out to use the stored {'value' if them == 'it' else 'values'}")
    return info.id, stored, dict(info.config.get("options", {}))


def _shown(value: Any) -> str:
    return " ".join(value) if isinstance(value, list) else str(value)


def _new_settings(args: argparse.Namespace) -> dict[str, Any]:
    """A new tournament's settings: the options given, the defaults for the rest."""
    return {"versions": args.versions or sorted(registered_versions()),
            "steps": QUICK_STEPS if args.steps is None else args.steps,
            "seed": DEFAULT_SEED if args.seed is None else args.seed,
            "realism": MATCH_DEFAULTS["realism"] if args.realism is None else args.realism,
            "timeout": HARD_TIMEOUT_S if args.timeout is None else args.timeout}


def cmd_tournament(args: argparse.Namespace) -> int:
    if args.resume:
        tournament_id, settings, options = _resume_settings(args)
    else:
        if args.tournament is not None:
            raise UsageError("--tournament selects a stored tournament to continue; add --resume")
        tournament_id, settings = None, _new_settings(args)
        options = {"realism": settings["realism"], "timeout_s": settings["timeout"]}
    participants = settings["versions"]
    if len(set(participants)) != len(participants) or len(participants) < 2:
        raise UsageError("a tournament needs at least two distinct participants")
    _validate_participants(participants)
    load_realism(settings["realism"])  # a bad profile is one line here, not an error row for every game
    tid, results = run_tournament(participants, play_game, args.db, steps=settings["steps"], seed=settings["seed"],
                                  workers=args.workers, resume=args.resume, tournament_id=tournament_id,
                                  options=options, progress=not args.quiet, ray_address=args.ray)
    rows, payload = _standings_payload(results, participants, settings["steps"])
    _print_standings(rows, results, f"Tournament {tid} ({len(results)} games, {settings['steps']} steps each)")
    _write_json(args.json, payload)
    return 0


def cmd_sprt(args: argparse.Namespace) -> int:
    from tournament.standings import blocks_for_steps, compute_standings

    hypotheses = SprtHypotheses(args.elo0, args.elo1, args.alpha, args.beta)  # bad bounds: one line, nothing played
    _validate_participants([args.a, args.b])
    load_realism(args.realism)  # a bad profile is one line here, not a failed game
    console.print(f"SPRT {args.a} vs {args.b}: H0 elo0 = {args.elo0:g}, H1 elo1 = {args.elo1:g}, alpha = "
                  f"{args.alpha:g}, beta = {args.beta:g}, {args.model} model, {args.steps} steps per game",
                  highlight=False, markup=False)

    def report(pair: int, state: SprtState, games: Sequence[Any]) -> None:
        line = status_line(state, hypotheses, args.model)
        console.print(f"pair {pair + 1} (games {state.games - 1}-{state.games}): {line}", highlight=False,
                      markup=False)  # the line's brackets are not rich markup

    outcome = run_sprt(args.a, args.b, args.db, elo0=args.elo0, elo1=args.elo1, alpha=args.alpha, beta=args.beta,
                       steps=args.steps, workers=args.workers, max_games=args.max_games, seed=args.seed,
                       realism=args.realism, timeout_s=args.timeout, model=args.model, resume=args.resume,
                       on_pair=report)
    state = outcome.state
    if outcome.decision is None:
        verdict = f"no decision after {state.games} games (--max-games {args.max_games})"
    else:
        accepted = args.elo1 if outcome.decision == "H1" else args.elo0
        verdict = f"{outcome.decision} accepted (Elo {accepted:g}) after {state.games} games"
    console.print(f"SPRT test {outcome.test_id}: {verdict}: {status_line(state, hypotheses, args.model)}",
                  highlight=False, markup=False)
    results, names = _by_role(outcome.results, args.a, args.b)
    rows = compute_standings(results, names, blocks_per_game=blocks_for_steps(args.steps))
    _print_standings(rows, results, f"SPRT test {outcome.test_id}: {state.games} games")
    return 0


def _by_role(results: Sequence[Any], a: str, b: str) -> tuple[list[Any], list[str]]:
    """The SPRT's games (in pair order: A at home in the even games) and the standings' names. A version tested
    against itself appears as two rows, 'NAME (A)' and 'NAME (B)', instead of one row that mixes both sides."""
    if a != b:
        return list(results), [a, b]
    label_a, label_b = f"{a} (A)", f"{b} (B)"
    relabelled = []
    for r in results:
        home, away = (label_a, label_b) if r.index % 2 == 0 else (label_b, label_a)
        # a forfeit names the agent, the same on both sides here: the side that forfeited is the one that lost
        forfeit = r.forfeit if r.forfeit in (None, BOTH) else (home if r.result == "away" else away)
        relabelled.append(dataclasses.replace(r, home=home, away=away, forfeit=forfeit))
    return relabelled, [label_a, label_b]


def _open_db(path: str) -> Any:
    from tournament.storage import ResultsDB

    if not Path(path).exists():
        raise UsageError(f"no results database at {path}")
    return ResultsDB(path, create=False)


def cmd_leaderboard(args: argparse.Namespace) -> int:
    with _open_db(args.db) as db:
        tid = args.tournament if args.tournament is not None else db.latest_tournament()
        if tid is None:
            raise UsageError(f"{args.db} holds no tournament")
        info = db.tournament(tid)
        results = db.results(tid)
    rows, payload = _standings_payload(results, list(info.participants), int(info.config["steps"]))
    _print_standings(rows, results, f"Tournament {tid}: {len(results)} games")
    _write_json(args.json, payload)
    return 0


def cmd_report(args: argparse.Namespace) -> int:
    from tournament.report import write_report

    if not Path(args.db).exists():
        raise UsageError(f"no results database at {args.db}")
    console.print(f"wrote {write_report(args.db, args.out, args.tournament)}")
    return 0


def cmd_replay(args: argparse.Namespace) -> int:
    """Replay a recorded match directory, or re-simulate a stored tournament game from its seed."""
    import numpy as np

    from arena.world import AirHockeyWorld

    source = Path(args.game)
    if source.is_dir():
        states_file = source / "states.npy"
        if not states_file.exists():
            raise UsageError(f"{source} has no states.npy (record a match with --record DIR)")
        states = np.load(states_file)
    else:
        try:
            index = int(args.game)
        except ValueError:
            raise UsageError(f"GAME must be a recording directory or a game index, got {args.game!r}") from None
        with _open_db(args.db) as db:
            tid = args.tournament if args.tournament is not None else db.latest_tournament()
            if tid is None:
                raise UsageError(f"{args.db} holds no tournament")
            games = {r.index: r for r in db.results(tid)}
            settings = _stored_settings(db.tournament(tid).config)
        if index not in games:
            raise UsageError(f"game {index} is not among the finished games of tournament {tid}")
        game = games[index]
        with console.status(f"re-simulating game {index}: {game.home} vs {game.away}"):
            # the game's own seed (the one it was played with), realism and timeout, so that it replays as it was played
            match, _, _ = run_match(game.home, game.away, settings["steps"], int(game.seed),
                                    realism=settings["realism"], record=True, timeout_s=settings["timeout"])
        if match is None:
            raise UsageError("an agent failed to start; cannot replay")
        states = match.recording
    world = AirHockeyWorld("iiwa14", 2)
    with console.status(f"rendering {len(states[::args.every])} frames"):
        path = write_video(world.model, states, args.video, every=args.every, width=args.width, height=args.height)
    console.print(f"wrote {path}")
    return 0


def cmd_fsm(args: argparse.Namespace) -> int:
    """The strategy of a hierarchical agent version: states, transitions and guards, or a Mermaid diagram."""
    from agent import strategy

    version = resolve_participant(args.version)
    if version.factory != "agent.hierarchical:build_agent":
        raise UsageError(f"agent {version.name} has no finite-state strategy (factory {version.factory})")
    params = version.params.get("strategy") or {}
    print(strategy.mermaid(params) if args.mermaid else strategy.describe(params))
    return 0


def cmd_evaluate(args: argparse.Namespace) -> int:
    factory = args.agent
    kwargs: dict[str, Any] = {}
    if ":" not in factory:
        version = resolve_participant(factory)
        version.verify_checkpoints()
        factory = version.factory
        kwargs = dict(version.params)
    opponents = None
    if args.opponent:
        from curricula.opponents import version_opponents  # the training floor's picklable version factories

        try:
            opponents = version_opponents(args.opponent)
        except ValueError as exc:
            raise UsageError(f"--opponent: {exc}") from None
    report = evaluate(factory, args.task, episodes=args.episodes, robot=args.robot, realism=args.realism,
                      workers=args.workers, seed=args.seed, progress=not args.quiet, agent_kwargs=kwargs,
                      opponents=opponents)
    against = f", against {' / '.join(args.opponent)}" if args.opponent else ""
    table = Table(title=f"{args.agent} on {args.task} ({report['episodes']} episodes, {args.robot}, "
                        f"{args.realism}{against})")
    table.add_column("figure")
    table.add_column("value")
    lo, hi = report["success_ci95"]
    table.add_row("success rate", f"{report['success_rate']:.3f}  [{lo:.3f}, {hi:.3f}]")
    for outcome, count in report["outcomes"].items():
        table.add_row(f"ended: {outcome.replace('_', ' ')}", f"{count}  ({count / report['episodes']:.3f})")
    for kind, points in report["penalty_points"].items():
        table.add_row(f"penalty: {kind}", f"{points:g}")
    table.add_row("deployability", report["deployability"])
    table.add_row("step ms median / p99 / max",
                  f"{report['step_ms_median']:.2f} / {report['step_ms_p99']:.2f} / {report['step_ms_max']:.2f}")
    console.print(table)
    _write_json(args.json, report)
    return 0


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {value}")
    return value


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}") from None
    if not value > 0.0 or value == float("inf"):
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text}")
    return value


_REALISM_HELP = f"the world's realism profile: {', '.join(PROFILES)}, or a profile YAML file"
_TIMEOUT_HELP = ("hard limit in seconds for one agent answer (reset or draw_action); beyond it the agent's process "
                 "is killed and it forfeits the game (the 20 ms rule is the match's)")


def _add_game_options(group: argparse._ArgumentGroup, resumable: bool, steps: int = QUICK_STEPS,
                      seed_help: str | None = None) -> None:
    """--steps (default ``steps``), --seed (``seed_help`` says what it seeds), --realism, --timeout. For a
    resumable tournament they default to None, so that a resume tells an option the user gave from one left out;
    the help states the default a new tournament uses."""
    def default(value: Any) -> Any:
        return None if resumable else value

    stored = "; with --resume: the stored value" if resumable else ""
    length = {QUICK_STEPS: f"one minute; a challenge game is {DEFAULT_MATCH_STEPS}",
              DEFAULT_MATCH_STEPS: "a challenge game"}[steps]
    group.add_argument("--steps", type=_positive_int, default=default(steps), metavar="N",
                       help=f"control steps (20 ms) per game (default: {steps}, {length}{stored})")
    seeded = seed_help or ("the tournament's seed: each game's seed follows from it and the pair" if resumable else
                           "the game's seed: serves and realism noise")
    group.add_argument("--seed", type=int, default=default(DEFAULT_SEED),
                       help=f"{seeded} (default: {DEFAULT_SEED}{stored})")
    group.add_argument("--realism", default=default(MATCH_DEFAULTS["realism"]), metavar="PROFILE",
                       help=f"{_REALISM_HELP} (default: {MATCH_DEFAULTS['realism']}{stored})")
    group.add_argument("--timeout", type=_positive_float, default=default(HARD_TIMEOUT_S), metavar="SECONDS",
                       help=f"{_TIMEOUT_HELP} (default: {HARD_TIMEOUT_S:g} s{stored})")


def _add_stored_tournament_options(p: argparse.ArgumentParser) -> None:
    """--db and --tournament of the commands that read a stored tournament (leaderboard, report)."""
    keep = p.add_argument_group("persistence")
    keep.add_argument("--db", default=DEFAULT_DB, metavar="PATH",
                      help=f"SQLite results database (default: {DEFAULT_DB})")
    keep.add_argument("--tournament", type=int, default=None, metavar="ID",
                      help="the stored tournament (default: the latest in --db)")


def build_parser() -> argparse.ArgumentParser:
    """The ``airhockey`` parser. Options are grouped like a chess-engine tournament manager's (cutechess-cli,
    fastchess): participants, games, concurrency, persistence and resume, output."""
    parser = argparse.ArgumentParser(prog="airhockey", description="Robot air hockey lab")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    # listed here for `airhockey -h`; main() hands them to curricula.cli before parsing (`airhockey train -h`)
    sub.add_parser("train", help="train a skill with SAC on ATACOM under a curriculum (airhockey train -h)",
                   add_help=False)
    sub.add_parser("plot", help="figures of training runs (airhockey plot -h)", add_help=False)
    sub.add_parser("export", help="a training run's policy as a weights-only skill checkpoint (airhockey export -h)",
                   add_help=False)
    sub.add_parser("experiment", help="arms (teachers, schedules, starts) x seeds of a training "
                   "experiment, with its statistics (airhockey experiment -h)", add_help=False)
    sub.add_parser("agents", help="list the shipped agent versions",
                   description="List the shipped agent versions.").set_defaults(fn=cmd_agents)

    p = sub.add_parser("match", help="play one game between two agents",
                       description="Play one game between two agents, each in its own process.")
    who = p.add_argument_group("participants")
    who.add_argument("home", help="agent 1 (at -x): a version name, a version YAML file or module:function")
    who.add_argument("away", help="agent 2 (at +x), in the same forms")
    _add_game_options(p.add_argument_group("games"), resumable=False)
    out = p.add_argument_group("output")
    out.add_argument("--record", metavar="DIR", default=None,
                     help="save the states and the match log to DIR, for 'airhockey replay DIR' (default: not saved)")
    out.add_argument("--json", default=None, metavar="PATH",
                     help="also write the result, its statistics and its event log as JSON to PATH (default: not "
                          "written)")
    p.set_defaults(fn=cmd_match)

    p = sub.add_parser("tournament", help="double round-robin of agent versions (default: all shipped)",
                       description="A home/away double round-robin; every finished game is saved at once, and "
                                   "--resume continues a stopped tournament from its database.")
    who = p.add_argument_group("participants")
    who.add_argument("versions", nargs="*", metavar="VERSIONS",
                     help="the participants: version names, version YAML files or module:function (default: every "
                          "shipped version; with --resume: the stored participants)")
    _add_game_options(p.add_argument_group("games"), resumable=True)
    run = p.add_argument_group("concurrency")
    run.add_argument("--workers", type=_positive_int, default=DEFAULT_WORKERS, metavar="N",
                     help=f"games played at the same time in local worker processes (default: {DEFAULT_WORKERS})")
    run.add_argument("--ray", metavar="ADDRESS", default=None,
                     help="play the games as tasks on a Ray cluster instead: 'auto', 'local' or ray://host:port; "
                          "needs the ray extra (default: local workers)")
    keep = p.add_argument_group("persistence and resume")
    keep.add_argument("--db", default=DEFAULT_DB, metavar="PATH",
                      help=f"SQLite results database, written after every game (default: {DEFAULT_DB})")
    keep.add_argument("--resume", action="store_true",
                      help="continue a stored tournament: its settings come from --db, finished games are kept and "
                           "the rest are played (default: start a new tournament)")
    keep.add_argument("--tournament", type=int, default=None, metavar="ID",
                      help="with --resume: the stored tournament to continue (default: the latest in --db)")
    out = p.add_argument_group("output")
    out.add_argument("--json", default=None, metavar="PATH",
                     help="also write the standings and the games as JSON to PATH (default: not written)")
    out.add_argument("--quiet", action="store_true", help="no progress bar (default: a progress bar)")
    p.set_defaults(fn=cmd_tournament)

    p = sub.add_parser("sprt", help="play home/away pairs of A vs B until an SPRT decides which is stronger",
                       description="A sequential probability ratio test of A against B, as chess-engine testers run "
                                   "one: home/away pairs (the same seed, sides swapped) until the log-likelihood "
                                   "ratio reaches a bound. After each pair it prints the LLR against its bounds, "
                                   "the Elo of A over B with its 95 % interval, W/D/L and the pair counts. Every "
                                   "game is saved as it ends; the same command with --resume continues a stopped "
                                   "test.")
    who = p.add_argument_group("participants")
    who.add_argument("a", metavar="A", help="the agent under test, at home in each pair's first game: a version name, "
                                            "a version YAML file or module:function")
    who.add_argument("b", metavar="B", help="its opponent, at home in each pair's second game, in the same forms; "
                                            "A itself checks that the test finds no difference where there is none")
    test = p.add_argument_group("test")
    test.add_argument("--elo0", type=float, default=SPRT_DEFAULTS["elo0"], metavar="ELO",
                      help=f"H0: A is ELO stronger than B (logistic Elo) (default: {SPRT_DEFAULTS['elo0']:g})")
    test.add_argument("--elo1", type=float, default=SPRT_DEFAULTS["elo1"], metavar="ELO",
                      help=f"H1: A is ELO stronger than B; more than --elo0 (default: {SPRT_DEFAULTS['elo1']:g})")
    test.add_argument("--alpha", type=float, default=SPRT_DEFAULTS["alpha"], metavar="P",
                      help=f"the chance of accepting H1 when H0 holds, in (0, 0.5) "
                           f"(default: {SPRT_DEFAULTS['alpha']:g})")
    test.add_argument("--beta", type=float, default=SPRT_DEFAULTS["beta"], metavar="P",
                      help=f"the chance of accepting H0 when H1 holds, in (0, 0.5) "
                           f"(default: {SPRT_DEFAULTS['beta']:g})")
    test.add_argument("--model", choices=MODELS, default=SPRT_DEFAULTS["model"],
                      help=f"pentanomial: one observation per complete pair; trinomial: one per game "
                           f"(docs/tournament.md) (default: {SPRT_DEFAULTS['model']})")
    test.add_argument("--max-games", type=_positive_int, default=SPRT_DEFAULTS["max_games"], metavar="N",
                      help="stop without a decision after N games, an even number (default: no limit)")
    _add_game_options(p.add_argument_group("games"), resumable=False, steps=SPRT_DEFAULTS["steps"],
                      seed_help="the test's seed: each pair's seed (serves and realism noise of both its games) "
                                "follows from it and the pair's number")
    run = p.add_argument_group("concurrency")
    run.add_argument("--workers", type=_positive_int, default=SPRT_DEFAULTS["workers"], metavar="N",
                     help=f"games played at the same time in worker processes; the test counts pairs in order and "
                          f"starts no game once it decides (default: {SPRT_DEFAULTS['workers']})")
    keep = p.add_argument_group("persistence and resume")
    keep.add_argument("--db", default=DEFAULT_SPRT_DB, metavar="PATH",
                      help=f"SQLite results database, written after every game; each test is one tournament in it "
                           f"(default: {DEFAULT_SPRT_DB})")
    keep.add_argument("--resume", action="store_true",
                      help="continue the latest test in --db: give the same A, B and options as when it started "
                           "(--workers and --max-games may change); an unfinished pair is finished first "
                           "(default: start a new test)")
    p.set_defaults(fn=cmd_sprt)

    p = sub.add_parser("leaderboard", help="standings of a stored tournament",
                       description="The standings of a stored tournament.")
    _add_stored_tournament_options(p)
    out = p.add_argument_group("output")
    out.add_argument("--json", default=None, metavar="PATH",
                     help="also write the standings and the games as JSON to PATH (default: not written)")
    p.set_defaults(fn=cmd_leaderboard)

    p = sub.add_parser("report", help="a stored tournament as one self-contained HTML page",
                       description="Write one self-contained HTML page of a stored tournament (no network needed to "
                                   "view it): the standings, the ratings with their 95 % intervals as a chart, the "
                                   "statistics per participant and a heat map of the puck per game.")
    _add_stored_tournament_options(p)
    out = p.add_argument_group("output")
    out.add_argument("--out", required=True, metavar="PATH", help="the HTML page to write; required")
    p.set_defaults(fn=cmd_report)

    p = sub.add_parser("replay", help="render a recorded match or a stored tournament game to video",
                       description="Render a recorded match, or re-simulate a stored tournament game from its seed, "
                                   "to a video.")
    what = p.add_argument_group("game")
    what.add_argument("game", metavar="GAME",
                      help="a directory written by 'match --record', or a game index of a tournament in --db")
    keep = p.add_argument_group("persistence")
    keep.add_argument("--db", default=DEFAULT_DB, metavar="PATH",
                      help=f"SQLite results database of a game index (default: {DEFAULT_DB})")
    keep.add_argument("--tournament", type=int, default=None, metavar="ID",
                      help="the stored tournament of a game index (default: the latest in --db)")
    out = p.add_argument_group("output")
    out.add_argument("--video", required=True, metavar="PATH",
                     help="the video to write (.mp4, or .gif); required")
    out.add_argument("--every", type=_positive_int, default=REPLAY_EVERY, metavar="K",
                     help=f"render every K-th control step (default: {REPLAY_EVERY})")
    out.add_argument("--width", type=_positive_int, default=VIDEO_DEFAULTS["width"],
                     help=f"frame width in pixels (default: {VIDEO_DEFAULTS['width']})")
    out.add_argument("--height", type=_positive_int, default=VIDEO_DEFAULTS["height"],
                     help=f"frame height in pixels (default: {VIDEO_DEFAULTS['height']})")
    p.set_defaults(fn=cmd_replay)

    p = sub.add_parser("fsm", help="print an agent version's strategy (states, transitions, guards)",
                       description="Print a hierarchical agent version's strategy: states, transitions, guards.")
    who = p.add_argument_group("participants")
    who.add_argument("version", help="a version name or version YAML file with a finite-state strategy")
    out = p.add_argument_group("output")
    out.add_argument("--mermaid", action="store_true",
                     help="a Mermaid stateDiagram instead of text (default: text)")
    p.set_defaults(fn=cmd_fsm)

    p = sub.add_parser("evaluate", help="success and deployability of an agent on a task",
                       description="Success rate (with a 95 % Wilson interval), how every episode ended, penalty "
                                   "points and step times of an agent on seeded episodes of a task.")
    who = p.add_argument_group("participants")
    who.add_argument("agent", help="a version name, a version YAML file or module:function")
    games = p.add_argument_group("episodes")
    games.add_argument("--task", required=True, choices=sorted(TASK_NAMES), help="the task; required")
    games.add_argument("--episodes", type=_positive_int, default=EVALUATE_DEFAULTS["episodes"], metavar="N",
                       help=f"episodes to play (default: {EVALUATE_DEFAULTS['episodes']})")
    games.add_argument("--robot", default=EVALUATE_DEFAULTS["robot"], choices=sorted(ROBOTS),
                       help=f"the robot of the task (default: {EVALUATE_DEFAULTS['robot']})")
    games.add_argument("--realism", default=EVALUATE_DEFAULTS["realism"], metavar="PROFILE",
                       help=f"{_REALISM_HELP} (default: {EVALUATE_DEFAULTS['realism']})")
    games.add_argument("--seed", type=int, default=EVALUATE_DEFAULTS["seed"],
                       help=f"seed of the episodes' initial states (default: {EVALUATE_DEFAULTS['seed']})")
    games.add_argument("--opponent", action="append", default=None, metavar="VERSION",
                       help="a version (name or file) that plays robot 2 in place of the task's own opponent; "
                            "repeat it for a pool, one drawn per episode (default: the task's own opponent)")
    run = p.add_argument_group("concurrency")
    run.add_argument("--workers", type=_positive_int, default=EVALUATE_DEFAULTS["workers"], metavar="N",
                     help=f"episodes played at the same time in worker processes "
                          f"(default: {EVALUATE_DEFAULTS['workers']})")
    out = p.add_argument_group("output")
    out.add_argument("--json", default=None, metavar="PATH",
                     help="also write the report as JSON to PATH (default: not written)")
    out.add_argument("--quiet", action="store_true", help="no progress bar (default: a progress bar)")
    p.set_defaults(fn=cmd_evaluate)
    return parser


#: the training floor's commands (curricula.cli); torch and SB3 are imported only when one of them runs
TRAINING_COMMANDS = {"train": "train_main", "plot": "plot_main", "export": "export_main",
                     "experiment": "experiment_main"}


def main(argv: list[str] | None = None) -> int:
    """Run the command line ``argv`` (default: ``sys.argv[1:]``); returns the exit status."""
    from tournament.storage import ResultsDBError

    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and argv[0] in TRAINING_COMMANDS:
        from curricula import cli as training_cli

        return getattr(training_cli, TRAINING_COMMANDS[argv[0]])(argv[1:])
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
