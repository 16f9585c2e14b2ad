"""The airhockey command line end to end: real games between shipped agents, and one-line errors for bad input."""

import json
import sqlite3

import pytest

from tournament.cli import main


def _error_line(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    return err[0]


def test_agents_lists_the_shipped_versions(capsys):
    assert main(["agents"]) == 0
    out = capsys.readouterr().out
    assert "guard" in out and "statue" in out


def test_fsm_prints_the_strategy(capsys):
    assert main(["fsm", "baseline"]) == 0
    out = capsys.readouterr().out
    assert "states: home, defend, counter_attack, hit, prepare" in out and "guards:" in out
    assert main(["fsm", "baseline", "--mermaid"]) == 0
    assert capsys.readouterr().out.startswith("stateDiagram-v2")
    assert main(["fsm", "guard"]) == 2
    assert "no finite-state strategy" in _error_line(capsys)


def test_quick_tournament_writes_standings_and_games(tmp_path, capsys):
    db, out = tmp_path / "league.sqlite", tmp_path / "standings.json"
    assert main(["tournament", "guard", "statue", "--steps", "300", "--workers", "1", "--db", str(db),
                 "--json", str(out), "--quiet"]) == 0
    payload = json.loads(out.read_text())
    assert {r["agent"] for r in payload["standings"]} == {"guard", "statue"}
    row = payload["standings"][0]
    for key in ("agent", "played", "won", "drawn", "lost", "goals_for", "goals_against", "points", "penalty_points",
                "forfeits", "rating", "rating_ci95"):
        assert key in row
    assert len(payload["games"]) == 2
    assert {(g["home"], g["away"]) for g in payload["games"]} == {("guard", "statue"), ("statue", "guard")}
    assert main(["leaderboard", "--db", str(db)]) == 0
    assert "guard" in capsys.readouterr().out


def test_match_records_and_replays_to_video(tmp_path, capsys):
    rec = tmp_path / "game"
    assert main(["match", "guard", "statue", "--steps", "60", "--record", str(rec)]) == 0
    assert (rec / "states.npy").exists() and json.loads((rec / "match.json").read_text())["steps"] == 60
    video = tmp_path / "game.gif"
    assert main(["replay", str(rec), "--video", str(video), "--every", "6", "--width", "96", "--height", "64"]) == 0
    assert video.stat().st_size > 0


def test_unknown_version_is_one_line_and_writes_nothing(tmp_path, capsys):
    db = tmp_path / "league.sqlite"
    assert main(["tournament", "guard", "nosuch", "--db", str(db), "--quiet"]) == 2
    assert "unknown agent version 'nosuch'" in _error_line(capsys)
    assert not db.exists()


def test_malformed_version_file_is_one_line(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: bad\nfactory: [unclosed\n")
    assert main(["match", "guard", str(bad), "--steps", "10"]) == 2
    assert "malformed YAML" in _error_line(capsys)


def test_checkpoint_with_wrong_sha256_is_refused(tmp_path, capsys):
    ckpt = tmp_path / "w.zip"
    ckpt.write_bytes(b"weights")
    version = tmp_path / "learned.yaml"
    version.write_text(f"name: learned\nfactory: agent.simple:build_hold_agent\n"
                       f"checkpoints: [{{path: {ckpt}, sha256: {'0' * 64}}}]\n")
    db = tmp_path / "league.sqlite"
    assert main(["tournament", "guard", str(version), "--db", str(db), "--quiet"]) == 2
    assert "sha256" in _error_line(capsys)
    assert not db.exists()


@pytest.mark.parametrize("content", [b"this is not a database at all" * 20, b""])
def test_unreadable_database_is_one_line(tmp_path, capsys, content):
    db = tmp_path / "league.sqlite"
    db.write_bytes(content)
    code = main(["leaderboard", "--db", str(db)])
    assert code == 2
    _error_line(capsys)
    assert db.read_bytes() == content  # untouched


def test_leaderboard_without_database(tmp_path, capsys):
    assert main(["leaderboard", "--db", str(tmp_path / "none.sqlite")]) == 2
    assert "no results database" in _error_line(capsys)


def test_resume_continues_a_stored_tournament(tmp_path, capsys):
    db = tmp_path / "league.sqlite"
    args = ["tournament", "guard", "statue", "--steps", "100", "--workers", "1", "--db", str(db), "--quiet"]
    assert main(args) == 0
    with sqlite3.connect(db) as con:
        con.execute("DELETE FROM games WHERE idx = (SELECT MAX(idx) FROM games)")
    assert main([*args, "--resume"]) == 0
    with sqlite3.connect(db) as con:
        assert con.execute("SELECT COUNT(*) FROM games").fetchone()[0] == 2


FA = "tests.tournament.faulty_agents"


def test_faulty_agents_forfeit_real_games_and_the_rest_complete(tmp_path):
    """Real matches with process-isolated agents: each faulty agent forfeits every game it plays."""
    from tournament.game import play_game
    from tournament.runner import run_tournament

    faulty = [f"{FA}:raises", f"{FA}:sleeps", f"{FA}:returns_nan", f"{FA}:exits"]
    participants = ["guard", *faulty]
    _, results = run_tournament(participants, play_game, tmp_path / "f.sqlite", steps=40, seed=1, workers=2,
                                progress=False, options={"timeout_s": 0.5})
    assert len(results) == 20  # every game has a result: none was lost to a crash
    for r in results:
        failed = {a for a in (r.home, r.away) if a in faulty}
        if len(failed) == 2:
            assert r.forfeit == "both" and r.result == "draw"
        else:
            assert r.forfeit == failed.pop()
            winner = r.home if r.result == "home" else r.away
            assert winner == "guard" and r.forfeit_reason
    kinds = {r.forfeit_reason.split(":")[0].split()[-1] for r in results if r.forfeit not in (None, "both")}
    assert kinds == {"exception", "timeout", "invalid_action", "died"}
    assert sum(r.forfeit == "both" for r in results) == 12  # two faulty agents fail in the same first step
