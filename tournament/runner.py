"""Play a tournament: schedule, (parallel) games, one database write per finished game, resume.

The schedule is the league's double round-robin (:func:`tournament.schedule.double_round_robin`) unless the caller
gives its own list of games (``schedule``; the SPRT's home/away pairs). A caller may also stop a tournament early:
``until`` sees each game as it is stored, and once it answers True no further game starts (the games being played
finish and are stored; the rest stay unplayed, for a later resume). ``limit`` plays only the schedule's first games.

The game itself is injected: ``game_fn(spec: GameSpec) -> GameResult`` must be a top-level (picklable) function. It
normally owns the agents (e.g. through :class:`tournament.isolation.AgentProcess`) and turns their faults into
forfeits, so a faulty agent never reaches the runner. If ``game_fn`` itself raises, or returns something that is not
this game's :class:`GameResult`, the runner stores an *error* row for that game and goes on; errors are not results,
so a later ``resume`` plays those games again. With several workers, a game whose worker process dies breaks the
whole pool; the runner then restarts the pool and replays each game that was in flight alone in a one-worker pool,
so only the game that kills its worker ends as an error.

With ``ray_address`` (the ``ray`` extra) the same games run as Ray tasks on a cluster instead: each task calls the
game function on one GameSpec and returns its GameResult; results are written here as each task ends, and a task
that fails (its worker died, the game function raised) is an error row, as with local workers.

Resume: the stored config (participants, seed, steps, options, game function, schedule) must equal the new one, so the
games and their seeds are the same; finished games are skipped and the rest are played. :func:`tournament_to_resume`
reads the stored config, so a caller (the CLI) can take the settings from the database instead of repeating them.
"""

from __future__ import annotations

import concurrent.futures as cf
import dataclasses
import multiprocessing as mp
import os
import pickle
import socket
import time
import traceback
from collections.abc import Callable, Iterable
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path
from typing import Any

from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

from tournament.results import GameResult
from tournament.schedule import (
    GameSpec,
    check_schedule,
    double_round_robin,
    schedule_from_json,
    schedule_to_json,
)
from tournament.storage import ResultsDB, TournamentInfo

GameFn = Callable[[GameSpec], GameResult]
#: called after each game of a run is stored, with its result (None: the game function failed); True stops the run
StopRule = Callable[[GameSpec, GameResult | None], bool]
#: the stored ``schedule`` of a tournament that plays the default double round-robin (a given one is stored as rows)
SCHEDULE_NAME = "double_round_robin/v1"
#: the CPUs a Ray task asks for per game: the game runs two agent processes
GAME_CPUS = 2
#: how long a cluster address may take to accept a TCP connection (Ray's client itself retries for 30 s)
RAY_CONNECT_TIMEOUT_S = 3.0


class TournamentError(RuntimeError):
    """The tournament cannot be started or resumed as asked (one line)."""


def _qualified_name(fn: Callable[..., Any]) -> str:
    return f"{getattr(fn, '__module__', '?')}:{getattr(fn, '__qualname__', repr(fn))}"


def tournament_config(participants: list[str], game_fn: GameFn, steps: int, seed: int,
                      options: dict[str, Any] | None, schedule: list[GameSpec] | None = None) -> dict[str, Any]:
    """What defines a tournament's games; stored with it and compared on resume. A given ``schedule`` is stored
    game by game (:func:`tournament.schedule.schedule_to_json`), the default one by its name."""
    return {"schedule": SCHEDULE_NAME if schedule is None else schedule_to_json(schedule),
            "participants": list(participants), "steps": int(steps), "seed": int(seed),
            "options": dict(options or {}), "game_fn": _qualified_name(game_fn)}


def tournament_schedule(config: dict[str, Any]) -> list[GameSpec]:
    """The games of a stored tournament (its ``config``), as :func:`run_tournament` plays them."""
    stored = config.get("schedule")
    if stored == SCHEDULE_NAME:
        return double_round_robin(list(config["participants"]), int(config["seed"]), int(config["steps"]),
                                  config.get("options"))
    if isinstance(stored, list):
        return schedule_from_json(stored, int(config["steps"]), config.get("options"))
    raise TournamentError(f"unknown stored schedule {stored!r}")


def _config_difference(stored: dict[str, Any], new: dict[str, Any]) -> list[str]:
    return sorted(k for k in set(stored) | set(new) if stored.get(k) != new.get(k))


def tournament_to_resume(db_path: str | Path, tournament_id: int | None = None) -> TournamentInfo:
    """The stored tournament a resume continues: ``tournament_id``, or the latest one in ``db_path``.

    Raises :class:`TournamentError` when there is nothing to resume (no database file, or no tournament in it);
    a missing file is not created.
    """
    if not Path(db_path).exists():
        raise TournamentError(f"nothing to resume: no results database at {db_path}")
    with ResultsDB(db_path, create=False) as db:
        tid = tournament_id if tournament_id is not None else db.latest_tournament()
        if tid is None:
            raise TournamentError(f"nothing to resume: {db_path} holds no tournament")
        return db.tournament(tid)


def _play_checked(game_fn: GameFn, spec: GameSpec) -> GameResult:
    """Run one game and check that the result is this game's (runs in the worker)."""
    t0 = time.perf_counter()
    result = game_fn(spec)
    if not isinstance(result, GameResult):
        raise TypeError(f"game function returned {type(result).__name__}, not GameResult")
    if (result.index, result.home, result.away) != (spec.index, spec.home, spec.away):
        raise ValueError(f"game function returned game {result.index} {result.home}-{result.away} for game "
                         f"{spec.index} {spec.home}-{spec.away}")
    wall = result.wall_s or (time.perf_counter() - t0)
    # A game function that plays another seed than the schedule's says so in its result; that one is stored.
    seed = spec.seed if result.seed is None else result.seed
    return dataclasses.replace(result, seed=seed, wall_s=wall)


def _error_text(exc: BaseException) -> str:
    return "".join(traceback.format_exception_only(type(exc), exc)).strip()


class _Recorder:
    """Writes outcomes to the database, advances the progress bar and asks the stop rule whether to go on."""

    def __init__(self, db: ResultsDB, tournament_id: int, progress: Progress, task: Any,
                 until: StopRule | None = None) -> None:
        self.db, self.tid, self.progress, self.task, self.until = db, tournament_id, progress, task, until
        self.errors = 0
        #: once True, no further game starts
        self.stopped = False

    def done(self, spec: GameSpec, result: GameResult) -> None:
        self.db.record(self.tid, result)
        self.progress.advance(self.task)
        self._ask(spec, result)

    def failed(self, spec: GameSpec, message: str) -> None:
        self.errors += 1
        self.db.record_error(self.tid, spec.index, spec.home, spec.away, spec.seed, message)
        self.progress.advance(self.task)
        self.progress.update(self.task, description=f"games ({self.errors} errors)")
        self._ask(spec, None)

    def _ask(self, spec: GameSpec, result: GameResult | None) -> None:
        if self.until is not None and not self.stopped:
            self.stopped = bool(self.until(spec, result))


def _play_inline(game_fn: GameFn, specs: Iterable[GameSpec], rec: _Recorder) -> None:
    for spec in specs:
        if rec.stopped:
            break
        try:
            result = _play_checked(game_fn, spec)
        except Exception as exc:  # one broken game must not stop the tournament
            rec.failed(spec, _error_text(exc))
        else:
            rec.done(spec, result)


def _play_pool(game_fn: GameFn, specs: list[GameSpec], workers: int, rec: _Recorder) -> None:
    ctx = mp.get_context("spawn")
    queue = list(reversed(specs))
    suspects: list[GameSpec] = []
    while queue and not rec.stopped:
        # In flight at most ``workers`` games, so a pool breakage catches as few innocent games as possible.
        with cf.ProcessPoolExecutor(max_workers=workers, mp_context=ctx) as pool:
            running: dict[cf.Future[GameResult], GameSpec] = {}
            try:
                broken = False
                while ((queue and not rec.stopped) or running) and not broken:
                    while queue and len(running) < workers and not broken and not rec.stopped:
                        spec = queue.pop()
                        try:
                            running[pool.submit(_play_checked, game_fn, spec)] = spec
                        except BrokenProcessPool:
                            # The pool broke between two submissions: this game never started.
                            queue.append(spec)
                            broken = True
                    finished, _ = cf.wait(running, return_when=cf.ALL_COMPLETED if broken else cf.FIRST_COMPLETED)
                    for fut in finished:
                        spec = running.pop(fut)
                        try:
                            rec.done(spec, fut.result())
                        except BrokenProcessPool:
                            suspects.append(spec)
                            broken = True
                        except Exception as exc:
                            rec.failed(spec, _error_text(exc))
                if broken:
                    # A broken pool fails every game still in it; which one killed its worker is unknown.
                    for fut in cf.as_completed(running):
                        try:
                            rec.done(running[fut], fut.result())
                        except BrokenProcessPool:
                            suspects.append(running[fut])
                        except Exception as exc:
                            rec.failed(running[fut], _error_text(exc))
                    running.clear()
            except BaseException:
                pool.shutdown(wait=False, cancel_futures=True)
                raise
        for spec in sorted(suspects, key=lambda s: s.index):
            _play_alone(game_fn, spec, ctx, rec)
        suspects.clear()


def _play_alone(game_fn: GameFn, spec: GameSpec, ctx: Any, rec: _Recorder) -> None:
    """Replay one game that was in flight when its pool broke, in a pool of its own."""
    with cf.ProcessPoolExecutor(max_workers=1, mp_context=ctx) as pool:
        try:
            rec.done(spec, pool.submit(_play_checked, game_fn, spec).result())
        except BrokenProcessPool:
            rec.failed(spec, "the game's worker process died")
        except Exception as exc:
            rec.failed(spec, _error_text(exc))


def _check_listening(address: str) -> None:
    """Fail at once, in one line, when nothing listens at a ``host:port`` or ``ray://host:port`` address."""
    host, sep, port = address.removeprefix("ray://").rpartition(":")
    if not sep or not host or not port.isdigit():
        return  # 'auto', 'local' or a form Ray parses itself
    try:
        socket.create_connection((host, int(port)), timeout=RAY_CONNECT_TIMEOUT_S).close()
    except OSError as exc:
        raise TournamentError(f"cannot connect to Ray at {address!r}: {exc.strerror or exc}") from None


def _play_ray(game_fn: GameFn, specs: list[GameSpec], address: str, rec: _Recorder) -> None:
    """Each game as a Ray task on the cluster at ``address`` ('auto', 'local' or 'ray://host:port')."""
    try:
        import ray
    except ImportError:
        raise TournamentError("the Ray backend needs the 'ray' extra: pip install 'airhockey[ray]'") from None
    started_here = not ray.is_initialized()
    if started_here:
        _check_listening(address)
        try:
            # A local cluster gets at least one game's CPUs, so that a one-core machine does not wait forever for
            # a task it can never schedule (Ray's CPUs are a logical count).
            local = {"num_cpus": max(GAME_CPUS, os.cpu_count() or 1)} if address == "local" else {}
            ray.init(address=address, include_dashboard=False, log_to_driver=False, **local)
        except Exception as exc:  # a wrong address or an unreachable cluster: one clear line
            raise TournamentError(f"cannot connect to Ray at {address!r}: {_error_text(exc)}") from None
    try:
        remote = ray.remote(num_cpus=GAME_CPUS)(_play_checked)
        pending = {remote.remote(game_fn, spec): spec for spec in specs}
        while pending:
            done, _ = ray.wait(list(pending), num_returns=1)
            for ref in done:
                spec = pending.pop(ref)
                try:
                    rec.done(spec, ray.get(ref))
                except Exception as exc:  # RayTaskError, WorkerCrashedError, ...: this game is an error row
                    rec.failed(spec, _error_text(exc).splitlines()[0])
    finally:
        if started_here:
            ray.shutdown()


def run_tournament(participants: list[str], game_fn: GameFn, db_path: str | Path, steps: int, seed: int,
                   workers: int = 1, resume: bool = False, tournament_id: int | None = None, progress: bool = True,
                   options: dict[str, Any] | None = None, ray_address: str | None = None,
                   schedule: list[GameSpec] | None = None, until: StopRule | None = None, limit: int | None = None
                   ) -> tuple[int, list[GameResult]]:
    """Create (or, with ``resume``, continue) a tournament in ``db_path`` and play its missing games.

    ``schedule`` gives the games (checked by :func:`tournament.schedule.check_schedule`: each with these ``steps``
    and ``options``, its sides among the distinct ``participants``; ``seed`` then seeds nothing); by default the
    participants' double round-robin with game seeds from ``seed``. Either way it is stored with the tournament, and
    a resume must give the same one. ``until`` (local workers only) is asked after each game of this run is stored;
    once it answers True no further game starts. ``limit`` plays only the schedule's first ``limit`` games in this
    run. ``tournament_id`` picks the tournament to resume (default: the latest in the database). Returns the
    tournament id and all its stored results by game index; games whose game function failed are not among them
    (see :meth:`tournament.storage.ResultsDB.errors`). Raises :class:`TournamentError` for bad settings or an
    impossible resume and :class:`tournament.storage.ResultsDBError` for an unusable database.
    """
    if workers < 1:
        raise TournamentError(f"workers must be at least 1, got {workers}")
    if limit is not None and limit < 1:
        raise TournamentError(f"limit must be at least 1 game, got {limit}")
    if until is not None and ray_address is not None:
        raise TournamentError("a stop rule (until) needs local workers: Ray tasks are all submitted at once")
    if workers > 1:
        try:
            pickle.dumps(game_fn)
        except (pickle.PicklingError, AttributeError, TypeError) as exc:
            raise TournamentError(f"game function {_qualified_name(game_fn)} cannot go to worker processes (it "
                                  f"must be a top-level function): {exc}") from None
    try:
        if schedule is None:
            games = double_round_robin(list(participants), seed, steps, options)
        else:
            check_schedule(schedule, list(participants), steps, options)
            games = list(schedule)
    except ValueError as exc:
        raise TournamentError(str(exc)) from None
    config = tournament_config(list(participants), game_fn, steps, seed, options, schedule)
    stored = tournament_to_resume(db_path, tournament_id) if resume else None
    with ResultsDB(db_path) as db:
        if stored is not None:
            tid = stored.id
            diff = _config_difference(stored.config, config)
            if diff:
                raise TournamentError(f"cannot resume tournament {tid}: its {', '.join(diff)} differ from this run's")
        else:
            if tournament_id is not None:
                raise TournamentError("tournament_id selects a tournament to resume; pass resume=True")
            tid = db.create_tournament(config, list(participants))
        games = games[:limit]
        done = db.finished_indices(tid)
        todo = [s for s in games if s.index not in done]
        columns = (TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                   TextColumn("ETA"), TimeRemainingColumn())
        with Progress(*columns, disable=not progress) as bar:
            task = bar.add_task("games", total=len(games), completed=len(games) - len(todo))
            rec = _Recorder(db, tid, bar, task, until)
            if ray_address is not None and todo:
                _play_ray(game_fn, todo, ray_address, rec)
            elif workers == 1 or len(todo) <= 1:
                _play_inline(game_fn, todo, rec)
            else:
                _play_pool(game_fn, todo, min(workers, len(todo)), rec)
        return tid, db.results(tid)
