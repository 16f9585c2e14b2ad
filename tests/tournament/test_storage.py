"""The SQLite results database: round trip, resume bookkeeping, and clear errors for unusable files."""

from __future__ import annotations

import sqlite3
from pathlib import Path

import pytest

from tournament.results import GameResult, forfeit_result
from tournament.storage import ResultsDB, ResultsDBError


def sample(i: int = 0) -> GameResult:
    return GameResult(index=i, home="red", away="blue", home_goals=2, away_goals=1, home_penalty=4.5,
                      away_penalty=0.0, result="home", events=[{"type": "goal", "by": "red", "t": 12.3}],
                      wall_s=1.25, seed=12345678901234567)


def test_roundtrip(tmp_path: Path) -> None:
    path = tmp_path / "sub" / "results.db"
    with ResultsDB(path) as db:
        assert db.latest_tournament() is None and db.tournaments() == []
        tid = db.create_tournament({"seed": 1, "options": {"realism": "ideal"}}, ["red", "blue"])
        db.record(tid, sample(0))
        forfeit = forfeit_result(1, "blue", "red", "blue", "timeout: no answer", home_penalty=1.0)
        forfeit.seed = 7
        db.record(tid, forfeit)
        db.record_error(tid, 2, "red", "blue", 9, "ValueError: broken game")
    with ResultsDB(path) as db:
        assert db.latest_tournament() == tid
        info = db.tournament(tid)
        assert info.config == {"seed": 1, "options": {"realism": "ideal"}}
        assert info.participants == ["red", "blue"]
        assert db.results(tid) == [sample(0), forfeit]
        assert db.finished_indices(tid) == {0, 1}
        assert db.errors(tid) == {2: "ValueError: broken game"}
        # A later result replaces the error row.
        db.record(tid, sample(2))
        assert db.finished_indices(tid) == {0, 1, 2}
        assert db.errors(tid) == {}
        second = db.create_tournament({}, ["a", "b"])
        assert db.latest_tournament() == second > tid
        assert db.tournaments() == [db.tournament(tid), db.tournament(second)]
        assert [info.participants for info in db.tournaments()] == [["red", "blue"], ["a", "b"]]
        assert db.results(second) == []
        with pytest.raises(ResultsDBError, match="no tournament 99"):
            db.tournament(99)
    (mode,) = sqlite3.connect(path).execute("PRAGMA journal_mode").fetchone()
    assert mode == "wal"


def _assert_one_line_error(path: Path, match: str) -> None:
    before = path.read_bytes()
    with pytest.raises(ResultsDBError, match=match) as info:
        ResultsDB(path)
    assert "\n" not in str(info.value)
    assert path.read_bytes() == before, "an unusable file is left exactly as it was"


def test_not_a_database(tmp_path: Path) -> None:
    path = tmp_path / "notes.db"
    path.write_text("these are my notes, not a database\n" * 20)
    _assert_one_line_error(path, "not an SQLite database")


def test_corrupt_database(tmp_path: Path) -> None:
    path = tmp_path / "results.db"
    with ResultsDB(path) as db:
        tid = db.create_tournament({}, ["red", "blue"])
        for i in range(50):
            db.record(tid, sample(i))
    data = bytearray(path.read_bytes())
    # Keep the header (so it still looks like SQLite) but overwrite the schema page and the data after it.
    data[100:] = b"\xa5" * (len(data) - 100)
    path.write_bytes(bytes(data))
    _assert_one_line_error(path, "corrupt|malformed|not a database")


def test_foreign_sqlite_database(tmp_path: Path) -> None:
    path = tmp_path / "other.db"
    conn = sqlite3.connect(path)
    conn.execute("CREATE TABLE customers (id INTEGER)")
    conn.commit()
    conn.close()
    _assert_one_line_error(path, "not a tournament results database")


def test_directory_is_not_a_database(tmp_path: Path) -> None:
    with pytest.raises(ResultsDBError, match="not a file"):
        ResultsDB(tmp_path)


#: the games table as schema version 1 wrote it (before the statistics column)
_V1_SCHEMA = """
CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE tournaments (id INTEGER PRIMARY KEY AUTOINCREMENT, created TEXT NOT NULL, config TEXT NOT NULL,
    participants TEXT NOT NULL);
CREATE TABLE games (tournament_id INTEGER NOT NULL REFERENCES tournaments(id), idx INTEGER NOT NULL,
    home TEXT NOT NULL, away TEXT NOT NULL, seed INTEGER, status TEXT NOT NULL CHECK (status IN ('done', 'error')),
    home_goals INTEGER, away_goals INTEGER, home_penalty REAL, away_penalty REAL, result TEXT, forfeit TEXT,
    forfeit_reason TEXT, events TEXT, wall_s REAL, error TEXT, finished TEXT NOT NULL,
    PRIMARY KEY (tournament_id, idx));
INSERT INTO meta VALUES ('schema_version', '1');
INSERT INTO tournaments VALUES (1, '2026-12-01T00:00:00+00:00', '{"steps": 300}', '["red", "blue"]');
INSERT INTO games VALUES (1, 0, 'red', 'blue', 12345678901234567, 'done', 2, 1, 4.5, 0.0, 'home', NULL, NULL,
    '[{"type": "goal", "by": "red", "t": 12.3}]', 1.25, NULL, '2026-12-01T00:01:00+00:00');
"""


def _v1_database(path: Path) -> None:
    conn = sqlite3.connect(path)
    conn.executescript(_V1_SCHEMA)
    conn.close()


def test_statistics_round_trip(tmp_path: Path) -> None:
    stats = {"steps": 300, "sides": [{"shots": 2, "shot_speeds": [1.5, 2.25]}, {"shots": 0, "shot_speeds": []}]}
    with ResultsDB(tmp_path / "results.db") as db:
        tid = db.create_tournament({}, ["red", "blue"])
        with_stats = sample(0)
        with_stats.stats = stats
        db.record(tid, with_stats)
        db.record(tid, sample(1))
        assert [r.stats for r in db.results(tid)] == [stats, None]


def test_a_version_1_database_is_read_as_it_is_and_migrated_for_writing(tmp_path: Path) -> None:
    path = tmp_path / "old.db"
    _v1_database(path)
    with ResultsDB(path, create=False) as db:  # a reader (the leaderboard) does not change the file
        assert db.results(1) == [sample(0)] and db.results(1)[0].stats is None
    assert sqlite3.connect(path).execute("SELECT value FROM meta").fetchone() == ("1",)
    assert [r[1] for r in sqlite3.connect(path).execute("PRAGMA table_info(games)")][-1] == "finished"
    with ResultsDB(path) as db:  # a writer migrates it: the old game kept, new ones with statistics
        assert db.results(1) == [sample(0)]
        new = sample(1)
        new.stats = {"steps": 300, "sides": []}
        db.record(1, new)
        assert db.results(1) == [sample(0), new]
    assert sqlite3.connect(path).execute("SELECT value FROM meta").fetchone() == ("2",)
    with ResultsDB(path, create=False) as db:
        assert db.results(1) == [sample(0), new]
