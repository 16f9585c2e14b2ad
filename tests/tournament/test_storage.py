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
