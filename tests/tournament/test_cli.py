"""The airhockey command line end to end, through ``main(argv)`` and its real argument parsing: real games between
shipped agents, resume from the database, the help of every option, and one-line errors for bad input."""

import argparse
import json
import sqlite3

import pytest

from tournament.cli import TRAINING_COMMANDS, build_parser, main


def _without_timing(payload):
    """A JSON payload without the measured step times (``step_ms_*``), the one part of a game that is not seeded."""
    if isinstance(payload, dict):
        return {k: _without_timing(v) for k, v in payload.items() if not k.startswith("step_ms")}
    if isinstance(payload, list):
        return [_without_timing(v) for v in payload]
    return payload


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
    for row in payload["standings"]:  # each agent's statistics: its two sides of the two games, summed
        sides = [g["stats"]["sides"][0 if g["home"] == row["agent"] else 1] for g in payload["games"]]
        stats = row["statistics"]
        assert stats["games"] == 2 and stats["steps"] == 600
        for key in ("touches", "shots", "shots_on_target", "saves", "own_goals", "faults", "stuck_resets"):
            assert stats[key] == sum(side[key] for side in sides)
        for key in ("shots_per_game", "on_target_share", "save_share", "own_half_share", "opponent_half_share_moving",
                    "fastest_shot", "median_shot_speed", "step_ms_median", "step_ms_p99", "step_ms_max",
                    "penalty_points_by_kind"):
            assert key in stats
    capsys.readouterr()
    assert main(["leaderboard", "--db", str(db)]) == 0
    out = capsys.readouterr().out
    assert "guard" in out and "Statistics per game (2 of 2 games with statistics)" in out and "on target %" in out


def test_match_records_and_replays_to_video(tmp_path, capsys):
    rec, out = tmp_path / "game", tmp_path / "m.json"
    assert main(["match", "guard", "statue", "--steps", "60", "--record", str(rec), "--json", str(out)]) == 0
    assert (rec / "states.npy").exists() and json.loads((rec / "match.json").read_text())["steps"] == 60
    written = json.loads(out.read_text())
    assert (written["home"], written["away"], written["steps"]) == ("guard", "statue", 60)
    assert written["statistics"]["steps"] == 60 and len(written["statistics"]["sides"]) == 2
    printed = capsys.readouterr().out
    assert "Statistics" in printed and "fastest shot m/s" in printed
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


def _games_in(db) -> int:
    with sqlite3.connect(db) as con:
        return con.execute("SELECT COUNT(*) FROM games").fetchone()[0]


def test_resume_takes_the_settings_from_the_database(tmp_path, capsys):
    db, full, resumed = tmp_path / "league.sqlite", tmp_path / "full.json", tmp_path / "resumed.json"
    # none of these is the default, so a resume that fell back to defaults would be refused or play other games
    settings = ["guard", "statue", "--steps", "100", "--seed", "7", "--timeout", "1.5"]
    assert main(["tournament", *settings, "--workers", "1", "--db", str(db), "--json", str(full), "--quiet"]) == 0
    with sqlite3.connect(db) as con:
        con.execute("DELETE FROM games WHERE idx = 1")
    assert main(["tournament", "--resume", "--db", str(db), "--json", str(resumed), "--quiet"]) == 0
    assert _games_in(db) == 2
    assert _without_timing(json.loads(resumed.read_text())) == _without_timing(json.loads(full.read_text()))
    assert "Tournament 1 (2 games, 100 steps each)" in capsys.readouterr().out
    # the stored settings given again agree, so the resume goes ahead (nothing is left to play)
    assert main(["tournament", *settings, "--resume", "--db", str(db), "--quiet"]) == 0
    assert _games_in(db) == 2


def test_resume_refuses_only_a_conflicting_option(tmp_path, capsys):
    from tournament.game import HARD_TIMEOUT_S, play_game
    from tournament.runner import tournament_config
    from tournament.storage import ResultsDB

    db = tmp_path / "league.sqlite"
    # a tournament stored before --timeout existed: its options hold the realism only
    with ResultsDB(db) as store:
        store.create_tournament(tournament_config(["guard", "statue"], play_game, 100, 7, {"realism": "ideal"}),
                                ["guard", "statue"])
    assert main(["tournament", "--resume", "--db", str(db), "--steps", "200", "--seed", "7", "--quiet"]) == 2
    assert _error_line(capsys) == ("error: cannot resume tournament 1: --steps 200 (stored: 100) differs from the "
                                   "stored tournament; leave it out to use the stored value")
    assert main(["tournament", "guard", "aggressive", "--resume", "--db", str(db), "--realism", "noisy"]) == 2
    assert _error_line(capsys) == ("error: cannot resume tournament 1: VERSIONS guard aggressive (stored: guard "
                                   "statue); --realism noisy (stored: ideal) differ from the stored tournament; "
                                   "leave them out to use the stored values")
    assert main(["tournament", "--resume", "--db", str(db), "--tournament", "5"]) == 2
    assert "has no tournament 5" in _error_line(capsys)
    assert main(["tournament", "guard", "statue", "--db", str(db), "--tournament", "1"]) == 2
    assert "add --resume" in _error_line(capsys)
    assert _games_in(db) == 0  # a refused resume plays nothing
    missing = tmp_path / "none.sqlite"
    assert main(["tournament", "--resume", "--db", str(missing)]) == 2
    assert _error_line(capsys) == f"error: nothing to resume: no results database at {missing}"
    assert not missing.exists()
    # the game's own default timeout agrees with the old tournament, which then plays its two games
    timeout = f"{HARD_TIMEOUT_S:g}"
    assert main(["tournament", "--resume", "--db", str(db), "--timeout", timeout, "--seed", "7", "--quiet"]) == 0
    assert _games_in(db) == 2


def test_unknown_realism_is_one_line_and_writes_nothing(tmp_path, capsys):
    db = tmp_path / "league.sqlite"
    assert main(["tournament", "guard", "statue", "--realism", "foggy", "--db", str(db), "--quiet"]) == 2
    assert "unknown realism profile 'foggy'" in _error_line(capsys)
    assert not db.exists()


def _subcommands() -> dict[str, argparse.ArgumentParser]:
    (commands,) = [a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction)]
    return commands.choices


def test_every_option_has_help_with_its_default_in_a_named_group():
    commands = _subcommands()
    assert set(commands) == {"agents", "match", "tournament", "sprt", "leaderboard", "report", "replay", "fsm",
                             "evaluate",
                             *TRAINING_COMMANDS}
    # the training commands are listed here only; their parsers are curricula.cli's (checked below)
    commands = {name: parser for name, parser in commands.items() if name not in TRAINING_COMMANDS}
    problems = []
    arguments = 0
    for command, parser in commands.items():
        for group in parser._action_groups:
            for action in group._group_actions:
                if isinstance(action, argparse._HelpAction):
                    continue
                arguments += 1
                label = f"{command} {'/'.join(action.option_strings) or action.dest}"
                if not action.help:
                    problems.append(f"{label}: no help")
                    continue
                if group.title in ("options", "positional arguments"):
                    problems.append(f"{label}: in no named group")
                if action.option_strings and not action.required and "(default: " not in action.help:
                    problems.append(f"{label}: help does not state the default")
                if action.default not in (None, False):
                    shown = f"{action.default:g}" if isinstance(action.default, float) else str(action.default)
                    if f"(default: {shown}" not in action.help:
                        problems.append(f"{label}: help states another default than {shown}")
    assert problems == []
    assert arguments == sum(len(parser._actions) - 1 for parser in commands.values())  # the groups hold them all


def test_training_options_have_help_with_their_defaults():
    from curricula.cli import build_export_parser, build_plot_parser, build_train_parser

    problems = []
    for parser in (build_train_parser(), build_plot_parser(), build_export_parser()):
        for action in parser._actions:
            if isinstance(action, argparse._HelpAction):
                continue
            label = f"{parser.prog} {'/'.join(action.option_strings) or action.dest}"
            text = parser._get_formatter()._expand_help(action) if action.help else ""  # as --help prints it
            if not text:
                problems.append(f"{label}: no help")
            elif action.option_strings and not action.required and "default" not in text:
                problems.append(f"{label}: help does not state the default")
            elif action.default not in (None, True, False) and str(action.default) not in text:
                problems.append(f"{label}: help states another default than {action.default}")
    assert problems == []


def test_tournament_help_lists_the_groups_in_order(capsys):
    with pytest.raises(SystemExit) as exit_info:
        main(["tournament", "--help"])
    assert exit_info.value.code == 0
    out = capsys.readouterr().out
    positions = [out.index(f"\n{title}:\n") for title in
                 ("participants", "games", "concurrency", "persistence and resume", "output")]
    assert positions == sorted(positions)
    assert "with --resume: the stored value" in out


FA = "tests.tournament.faulty_agents"


def test_faulty_agents_forfeit_real_games_and_the_rest_complete(tmp_path, capsys):
    """Real matches with process-isolated agents: each faulty agent forfeits every game it plays."""
    faulty = [f"{FA}:raises", f"{FA}:sleeps", f"{FA}:returns_nan", f"{FA}:exits"]
    out = tmp_path / "standings.json"
    assert main(["tournament", "guard", *faulty, "--steps", "40", "--seed", "1", "--workers", "2", "--timeout", "0.5",
                 "--db", str(tmp_path / "f.sqlite"), "--json", str(out), "--quiet"]) == 0
    payload = json.loads(out.read_text())
    games = payload["games"]
    assert len(games) == 20  # every game has a result: none was lost to a crash
    for g in games:
        failed = {a for a in (g["home"], g["away"]) if a in faulty}
        if len(failed) == 2:
            assert g["forfeit"] == "both" and g["result"] == "draw" and g["score"] == [0, 0]
        else:
            assert g["forfeit"] == failed.pop()
            winner = g["home"] if g["result"] == "home" else g["away"]
            assert winner == "guard" and max(g["score"]) == 3
    kinds = {g["forfeit_reason"].split(":")[0].split()[-1] for g in games if g["forfeit"] not in (None, "both")}
    assert kinds == {"exception", "timeout", "invalid_action", "died"}
    assert sum(g["forfeit"] == "both" for g in games) == 12  # two faulty agents fail in the same first step
    rows = {r["agent"]: r for r in payload["standings"]}
    assert (rows["guard"]["won"], rows["guard"]["points"], rows["guard"]["forfeits"]) == (8, 24, 0)
    for name in faulty:
        assert rows[name]["forfeits"] == rows[name]["played"] == 8
    assert "guard" in capsys.readouterr().out


def test_training_commands_go_to_the_training_floor(tmp_path, capsys):
    """train/plot/export are listed by `airhockey -h` and run by curricula.cli with its own options and errors."""
    with pytest.raises(SystemExit) as exit_info:
        main(["-h"])
    assert exit_info.value.code == 0
    listing = capsys.readouterr().out
    assert all(name in listing for name in ("train", "plot", "export"))
    with pytest.raises(SystemExit) as exit_info:
        main(["train", "-h"])
    assert exit_info.value.code == 0 and "--resume" in capsys.readouterr().out
    assert main(["plot", str(tmp_path / "no-such-run"), "--out", str(tmp_path / "x.png")]) == 2
    assert "no-such-run" in capsys.readouterr().err
    assert not (tmp_path / "x.png").exists()


SPRT_BOUNDS = "(-2.94, 2.94) [0, 50]  Elo 0.0 [0.0, 0.0]"


def test_sprt_plays_pairs_prints_the_test_and_resumes(tmp_path, capsys):
    db = tmp_path / "sprt.sqlite"
    tiny = ["sprt", "guard", "statue", "--steps", "300", "--workers", "1", "--db", str(db)]
    assert main([*tiny, "--max-games", "2"]) == 0
    out = capsys.readouterr().out
    # guard and statue draw 0-0 in 300 steps: one drawn pair, no spread: LLR ln(2 (1 - s(50))) = -0.154
    assert f"pair 1 (games 1-2): LLR -0.15 {SPRT_BOUNDS}  W/D/L 0/2/0  pairs(0-2) [0, 0, 1, 0, 0]" in out
    assert "SPRT test 1: no decision after 2 games (--max-games 2)" in out
    assert "goals/game" in out and "faults/game" in out
    # the same command with --resume and a higher limit reads pair 1 and plays pair 2 only
    assert main([*tiny, "--max-games", "4", "--resume"]) == 0
    out = capsys.readouterr().out
    assert "pair 1 (games 1-2)" in out
    pair_2 = f"pair 2 (games 3-4): LLR -0.31 {SPRT_BOUNDS}  W/D/L 0/4/0  pairs(0-2) [0, 0, 2, 0, 0]"
    assert pair_2 in out
    assert _games_in(db) == 4
    with sqlite3.connect(db) as con:
        assert con.execute("SELECT COUNT(*) FROM tournaments").fetchone()[0] == 1  # the test is one tournament
        # a test killed in the middle of pair 2: its second game never finished
        con.execute("DELETE FROM games WHERE tournament_id = 1 AND idx = 3")
    assert main([*tiny, "--max-games", "4", "--resume"]) == 0
    assert pair_2 in capsys.readouterr().out and _games_in(db) == 4
    # a resume with other settings is refused in one line and plays nothing
    assert main(["sprt", "guard", "statue", "--steps", "200", "--elo1", "30", "--db", str(db), "--resume"]) == 2
    assert _error_line(capsys) == "error: cannot resume SPRT test 1: its elo1, steps differ from this run's"
    assert _games_in(db) == 4


def test_sprt_replays_a_game_with_its_pair_seed(tmp_path, capsys):
    db = tmp_path / "sprt.sqlite"
    assert main(["sprt", "guard", "statue", "--steps", "40", "--workers", "1", "--max-games", "2", "--db",
                 str(db)]) == 0
    capsys.readouterr()
    from tournament.storage import ResultsDB

    with ResultsDB(db, create=False) as store:
        stored = store.results(1)[1]
    # re-simulated from the stored tournament, the away game serves as it was played
    video = tmp_path / "game.gif"
    assert main(["replay", "1", "--db", str(db), "--video", str(video), "--every", "20", "--width", "64",
                 "--height", "48"]) == 0
    assert video.stat().st_size > 0
    from tournament.game import run_match
    from tournament.sprt import pair_seed

    match, _, _ = run_match("statue", "guard", 40, pair_seed(0, 0))
    assert [e for e in match.events if e["kind"] == "serve"] == [e for e in stored.events if e["kind"] == "serve"]


@pytest.mark.parametrize("options, message", [
    (["--alpha", "0.6"], "error: alpha must be a probability in (0, 0.5), got 0.6"),
    (["--elo0", "20", "--elo1", "10"], "error: elo0 must be less than elo1, got elo0 = 20, elo1 = 10"),
    (["--max-games", "3"], "error: max_games must be a positive even number (games come in pairs), got 3"),
    (["--max-games", "2002"], "error: max_games must be at most 2000 (a test's schedule holds 1000 pairs), got 2002"),
    (["--realism", "foggy"], None),
])
def test_sprt_bad_settings_are_one_line_and_write_nothing(tmp_path, capsys, options, message):
    db = tmp_path / "sprt.sqlite"
    assert main(["sprt", "guard", "statue", "--db", str(db), *options]) == 2
    line = _error_line(capsys)
    assert line == message if message else "unknown realism profile 'foggy'" in line
    assert not db.exists()
    assert main(["sprt", "guard", "statue", "--db", str(db), "--resume"]) == 2
    assert _error_line(capsys) == f"error: nothing to resume: no results database at {db}"
    assert not db.exists()


def test_sprt_accepts_h1_for_a_sweep_and_stops(tmp_path, capsys):
    """guard wins every game against an agent that always raises: at [0, 400] each won pair adds ln(s(400) / s(0))
    = ln(1.818182) = 0.597837, and 2.944439 / 0.597837 = 4.93: H1 after the fifth pair, 10 games."""
    db = tmp_path / "sprt.sqlite"
    assert main(["sprt", "guard", f"{FA}:raises", "--elo1", "400", "--steps", "100", "--workers", "2", "--db",
                 str(db)]) == 0
    out = capsys.readouterr().out
    assert "pair 4 (games 7-8): LLR 2.39 (-2.94, 2.94) [0, 400]" in out
    assert ("SPRT test 1: H1 accepted (Elo 400) after 10 games: LLR 2.99 (-2.94, 2.94) [0, 400]  Elo inf [inf, inf]  "
            "W/D/L 10/0/0  pairs(0-2) [0, 0, 0, 0, 5]") in out
    # no game starts once the test decides; the one in play then (pair 6's first, with 2 workers) is stored
    assert "pair 6" not in out and _games_in(db) in (10, 11)


def test_sprt_of_a_version_against_itself(tmp_path, capsys):
    """statue against statue with two workers: every pair drawn, no decision at --max-games 4, one row per side in
    the standings, and a resume that plays the third pair only."""
    db = tmp_path / "sprt.sqlite"
    tiny = ["sprt", "statue", "statue", "--steps", "300", "--workers", "2", "--db", str(db)]
    assert main([*tiny, "--max-games", "4"]) == 0
    out = capsys.readouterr().out
    assert f"pair 2 (games 3-4): LLR -0.31 {SPRT_BOUNDS}  W/D/L 0/4/0  pairs(0-2) [0, 0, 2, 0, 0]" in out
    assert "SPRT test 1: no decision after 4 games (--max-games 4)" in out
    assert "statue (A)" in out and "statue (B)" in out
    assert _games_in(db) == 4, "no game beyond --max-games is started, with 2 workers either"
    with sqlite3.connect(db) as con:
        assert con.execute("SELECT participants FROM tournaments").fetchall() == [('["statue"]',)]
    assert main([*tiny, "--max-games", "6", "--resume"]) == 0
    out = capsys.readouterr().out
    assert "pair 1 (games 1-2)" in out and "pair 3 (games 5-6): LLR -0.46" in out and "pair 4" not in out
    assert "SPRT test 1: no decision after 6 games (--max-games 6)" in out and _games_in(db) == 6


def test_evaluate_against_an_opponent(tmp_path, capsys):
    out = tmp_path / "report.json"
    assert main(["evaluate", "statue", "--task", "hit", "--episodes", "1", "--opponent", "guard", "--quiet",
                 "--json", str(out)]) == 0
    assert json.loads(out.read_text())["opponents"] == ["guard"]
    assert main(["evaluate", "statue", "--task", "hit", "--episodes", "1", "--opponent", "nosuch"]) == 2
    assert "--opponent: opponent 'nosuch': unknown agent version" in _error_line(capsys)


def test_evaluate_reports_how_every_episode_ended(tmp_path, capsys):
    out = tmp_path / "defend.json"
    assert main(["evaluate", "baseline", "--task", "defend", "--episodes", "4", "--quiet", "--json", str(out)]) == 0
    report = json.loads(out.read_text())
    assert list(report["outcomes"]) == ["stopped", "conceded", "returned", "stopped_outside_zone", "still_moving",
                                        "other"]
    assert sum(report["outcomes"].values()) == 4
    printed = capsys.readouterr().out
    for outcome, count in report["outcomes"].items():
        assert f"ended: {outcome.replace('_', ' ')}" in printed and f"{count}  ({count / 4:.3f})" in printed


@pytest.mark.parametrize("command", [
    ["tournament", "baseline", "nosuchmodule:make_agent", "--steps", "300", "--quiet"],
    ["match", "baseline", "nosuchmodule:make_agent", "--steps", "300"],
    ["sprt", "nosuchmodule:make_agent", "baseline", "--steps", "300"],
])
def test_a_participant_that_cannot_be_imported_is_refused_before_any_game(tmp_path, capsys, command):
    db = tmp_path / "league.sqlite"
    assert main([*command, *(["--db", str(db)] if command[0] != "match" else [])]) == 2
    line = _error_line(capsys)
    assert "participant 'nosuchmodule:make_agent' cannot be built" in line and "No module named 'nosuchmodule'" in line
    assert not db.exists()


def test_a_participant_whose_factory_raises_is_refused_naming_it(tmp_path, capsys):
    db = tmp_path / "league.sqlite"
    broken = "tests.tournament.faulty_agents:fails_to_build"
    assert main(["tournament", "guard", broken, "--steps", "300", "--quiet", "--db", str(db)]) == 2
    assert f"participant {broken!r} cannot be built" in _error_line(capsys) and not db.exists()
