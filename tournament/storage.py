"""The tournament results database (standard-library SQLite), written one finished game at a time.

Tables: ``tournaments`` (id, created, config JSON, participants JSON) and ``games`` (one row per finished or
failed game, primary key (tournament_id, idx)). Each :meth:`ResultsDB.record` is its own transaction, so a killed
tournament loses at most the games that were still being played. The journal is in WAL mode; only the tournament's
parent process writes (workers send their results back to it), so there is one writer at a time.

Schema version 2 added ``games.stats``: the game's match statistics (``arena.match.MatchStatistics.summary``) as
JSON, NULL for a game played before it (or one that ended before it began). A version-1 file opened for writing is
migrated in one transaction (the column added, nothing else touched); opened read-only it is read as it is, its
games without statistics.

A game row with ``status = 'error'`` is a game whose game function itself failed (not an agent fault, which is a
forfeit and a normal result): it is kept for the record but is not a finished game, so a resume plays it again.
"""

from __future__ import annotations

import json
import sqlite3
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from tournament.results import GameResult

SCHEMA_VERSION = 2
#: the schema versions this module reads; older ones are migrated when opened for writing
READABLE_VERSIONS = (1, 2)
_SQLITE_MAGIC = b"SQLite format 3\x00"
_SCHEMA = """
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS tournaments (
    id INTEGER PRIMARY KEY AUTOINCREMENT,
    created TEXT NOT NULL,
    config TEXT NOT NULL,
    participants TEXT NOT NULL
);
CREATE TABLE IF NOT EXISTS games (
    tournament_id INTEGER NOT NULL REFERENCES tournaments(id),
    idx INTEGER NOT NULL,
    home TEXT NOT NULL,
    away TEXT NOT NULL,
    seed INTEGER,
    status TEXT NOT NULL CHECK (status IN ('done', 'error')),
    home_goals INTEGER,
    away_goals INTEGER,
    home_penalty REAL,
    away_penalty REAL,
    result TEXT,
    forfeit TEXT,
    forfeit_reason TEXT,
    events TEXT,
    wall_s REAL,
    error TEXT,
    finished TEXT NOT NULL,
    stats TEXT,
    PRIMARY KEY (tournament_id, idx)
);
"""
_TABLES = {"meta", "tournaments", "games"}
_GAME_COLUMNS = ("tournament_id, idx, home, away, seed, status, home_goals, away_goals, home_penalty, away_penalty, "
                 "result, forfeit, forfeit_reason, events, wall_s, error, finished, stats")


class ResultsDBError(RuntimeError):
    """The results database cannot be used (unreadable, corrupt, not a database, wrong schema); one line."""


@dataclass(frozen=True)
class TournamentInfo:
    """A stored tournament's identity and the configuration a resume must match."""

    id: int
    created: str
    config: dict[str, Any]
    participants: list[str]


def _now() -> str:
    return datetime.now(UTC).isoformat(timespec="seconds")


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split()) or type(exc).__name__


class ResultsDB:
    """One results database file; opening it checks it is ours, creating the schema if the file is new or empty.

    ``create=False`` (for readers such as the leaderboard) refuses a missing or empty file instead of writing one.
    """

    def __init__(self, path: str | Path, create: bool = True) -> None:
        self.path = Path(path)
        self._writable = create
        self._has_stats = True
        self._check_file()
        if not create and (not self.path.exists() or self.path.stat().st_size == 0):
            raise ResultsDBError(f"{self.path} holds no results")
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self.conn = sqlite3.connect(self.path, timeout=30.0)
        except (OSError, sqlite3.Error) as exc:
            raise ResultsDBError(f"cannot open results database {self.path}: {_one_line(exc)}") from None
        try:
            self._init_schema()
        except sqlite3.Error as exc:
            self.conn.close()
            raise ResultsDBError(f"results database {self.path} is unreadable or corrupt: {_one_line(exc)}") from None

    def _check_file(self) -> None:
        # Refuse a file that is not SQLite before sqlite3 touches it, so a wrong path is never modified.
        if not self.path.exists():
            return
        if not self.path.is_file():
            raise ResultsDBError(f"results database {self.path} is not a file")
        try:
            with self.path.open("rb") as f:
                head = f.read(len(_SQLITE_MAGIC))
        except OSError as exc:
            raise ResultsDBError(f"cannot read results database {self.path}: {_one_line(exc)}") from None
        if head and head != _SQLITE_MAGIC:
            raise ResultsDBError(f"{self.path} is not an SQLite database (refusing to touch it)")

    def _init_schema(self) -> None:
        c = self.conn
        tables = {r[0] for r in c.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}
        tables.discard("sqlite_sequence")
        if tables and not tables >= _TABLES:
            raise ResultsDBError(f"{self.path} is an SQLite database but not a tournament results database")
        # A full integrity check would read the whole file; quick_check catches the usual corruption cheaply.
        (ok,) = c.execute("PRAGMA quick_check").fetchone()
        if ok != "ok":
            raise ResultsDBError(f"results database {self.path} is corrupt: {ok}")
        c.execute("PRAGMA journal_mode = WAL")
        c.execute("PRAGMA foreign_keys = ON")
        if not tables:
            # One script, one transaction: a new file gets the whole schema and its version, or nothing.
            c.executescript(f"BEGIN; {_SCHEMA} INSERT INTO meta VALUES ('schema_version', '{SCHEMA_VERSION}'); COMMIT;")
        (version,) = c.execute("SELECT value FROM meta WHERE key = 'schema_version'").fetchone()
        if int(version) not in READABLE_VERSIONS:
            raise ResultsDBError(f"{self.path} has results schema version {version}, expected {SCHEMA_VERSION}")
        if int(version) == 1:
            if self._writable:
                # version 1 -> 2: the statistics column, added in one transaction with the new version number
                c.executescript("BEGIN; ALTER TABLE games ADD COLUMN stats TEXT; "
                                f"UPDATE meta SET value = '{SCHEMA_VERSION}' WHERE key = 'schema_version'; COMMIT;")
            else:
                self._has_stats = False

    # ------------------------------------------------------------------------------------------ lifecycle
    def close(self) -> None:
        self.conn.close()

    def __enter__(self) -> ResultsDB:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _run(self, what: str, fn: Any) -> Any:
        """Run ``fn()`` turning SQLite failures into one-line :class:`ResultsDBError`."""
        try:
            return fn()
        except sqlite3.Error as exc:
            raise ResultsDBError(f"results database {self.path}: {what} failed: {_one_line(exc)}") from None

    # ------------------------------------------------------------------------------------------ tournaments
    def create_tournament(self, config: dict[str, Any], participants: list[str]) -> int:
        """A new tournament; returns its id."""

        def go() -> int:
            with self.conn:
                cur = self.conn.execute(
                    "INSERT INTO tournaments (created, config, participants) VALUES (?, ?, ?)",
                    (_now(), json.dumps(config, sort_keys=True), json.dumps(list(participants))))
            return int(cur.lastrowid)

        return self._run("creating a tournament", go)

    def tournament(self, tournament_id: int) -> TournamentInfo:
        row = self._run("reading a tournament", lambda: self.conn.execute(
            "SELECT id, created, config, participants FROM tournaments WHERE id = ?", (tournament_id,)).fetchone())
        if row is None:
            raise ResultsDBError(f"results database {self.path} has no tournament {tournament_id}")
        return self._info(row)

    def tournaments(self) -> list[TournamentInfo]:
        """Every stored tournament, by id (one query)."""
        rows = self._run("reading tournaments", lambda: self.conn.execute(
            "SELECT id, created, config, participants FROM tournaments ORDER BY id").fetchall())
        return [self._info(row) for row in rows]

    def _info(self, row: tuple[Any, ...]) -> TournamentInfo:
        try:
            return TournamentInfo(id=int(row[0]), created=row[1], config=json.loads(row[2]),
                                  participants=json.loads(row[3]))
        except (ValueError, TypeError) as exc:
            raise ResultsDBError(f"results database {self.path} holds an invalid tournament row: "
                                 f"{_one_line(exc)}") from None

    def latest_tournament(self) -> int | None:
        """The id of the most recently created tournament, or None if there is none."""
        row = self._run("reading tournaments",
                        lambda: self.conn.execute("SELECT MAX(id) FROM tournaments").fetchone())
        return None if row[0] is None else int(row[0])

    # ------------------------------------------------------------------------------------------ games
    def record(self, tournament_id: int, result: GameResult) -> None:
        """Store a finished game (replacing an earlier error row for it) in one transaction."""
        values = (tournament_id, result.index, result.home, result.away, result.seed, "done", result.home_goals,
                  result.away_goals, result.home_penalty, result.away_penalty, result.result, result.forfeit,
                  result.forfeit_reason, json.dumps(result.events), result.wall_s, None, _now(),
                  None if result.stats is None else json.dumps(result.stats))

        def go() -> None:
            with self.conn:
                self.conn.execute(f"INSERT OR REPLACE INTO games ({_GAME_COLUMNS}) VALUES "
                                  f"({', '.join('?' * len(values))})", values)

        self._run(f"recording game {result.index}", go)

    def record_error(self, tournament_id: int, index: int, home: str, away: str, seed: int | None,
                     message: str) -> None:
        """Store that the game function failed for a game (it stays unfinished; see the module docstring)."""

        def go() -> None:
            with self.conn:
                self.conn.execute(
                    "INSERT OR REPLACE INTO games (tournament_id, idx, home, away, seed, status, error, finished) "
                    "VALUES (?, ?, ?, ?, ?, 'error', ?, ?)", (tournament_id, index, home, away, seed, message, _now()))

        self._run(f"recording the error of game {index}", go)

    def finished_indices(self, tournament_id: int) -> set[int]:
        """Indices of the games with a stored result (errors excluded)."""
        rows = self._run("reading games", lambda: self.conn.execute(
            "SELECT idx FROM games WHERE tournament_id = ? AND status = 'done'", (tournament_id,)).fetchall())
        return {int(r[0]) for r in rows}

    def errors(self, tournament_id: int) -> dict[int, str]:
        """Game index -> error message, for the games whose game function failed."""
        rows = self._run("reading games", lambda: self.conn.execute(
            "SELECT idx, error FROM games WHERE tournament_id = ? AND status = 'error' ORDER BY idx",
            (tournament_id,)).fetchall())
        return {int(i): e for i, e in rows}

    def results(self, tournament_id: int) -> list[GameResult]:
        """The stored results of a tournament, by game index."""
        stats = "stats" if self._has_stats else "NULL"
        rows = self._run("reading games", lambda: self.conn.execute(
            "SELECT idx, home, away, home_goals, away_goals, home_penalty, away_penalty, result, forfeit, "
            f"forfeit_reason, events, wall_s, seed, {stats} FROM games WHERE tournament_id = ? AND status = 'done' "
            "ORDER BY idx", (tournament_id,)).fetchall())
        try:
            return [GameResult(index=r[0], home=r[1], away=r[2], home_goals=r[3], away_goals=r[4],
                               home_penalty=r[5], away_penalty=r[6], result=r[7], forfeit=r[8],
                               forfeit_reason=r[9], events=json.loads(r[10]), wall_s=r[11], seed=r[12],
                               stats=None if r[13] is None else json.loads(r[13]))
                    for r in rows]
        except (ValueError, TypeError) as exc:
            raise ResultsDBError(f"results database {self.path} holds an invalid game row: {_one_line(exc)}") from None
