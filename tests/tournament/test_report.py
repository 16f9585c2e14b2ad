"""The league report: a real tournament's database to one self-contained HTML page, opened in headless Chromium
(Debian's ``chromium``; ``.ci/run`` installs it and sets AIRHOCKEY_REQUIRE_CHROMIUM, so CI fails instead of
skipping without it)."""

import os
import re
import shutil
import subprocess
import tempfile
from pathlib import Path

import numpy as np
import pytest

from tournament.cli import main
from tournament.report import report_html
from tournament.results import GameResult
from tournament.storage import ResultsDB, TournamentInfo

CHROMIUM_FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                  "--disable-background-networking", "--disable-component-update", "--disable-sync")


def _chromium(*args: str) -> str:
    binary = shutil.which("chromium")
    if binary is None:
        if os.environ.get("AIRHOCKEY_REQUIRE_CHROMIUM"):
            pytest.fail("chromium is not installed (apt-get install -y chromium)")
        pytest.skip("chromium is not installed (apt-get install -y chromium)")
    with tempfile.TemporaryDirectory() as profile:
        done = subprocess.run([binary, *CHROMIUM_FLAGS, f"--user-data-dir={profile}", *args], capture_output=True,
                              text=True, timeout=120, check=True)
    return done.stdout


@pytest.fixture(scope="module")
def league(tmp_path_factory) -> tuple[Path, Path]:
    """A real two-agent tournament of 300-step games and its report."""
    folder = tmp_path_factory.mktemp("league")
    db, page = folder / "league.sqlite", folder / "report.html"
    assert main(["tournament", "baseline", "guard", "--steps", "300", "--workers", "1", "--db", str(db),
                 "--quiet"]) == 0
    assert main(["report", "--db", str(db), "--out", str(page)]) == 0
    return db, page


def test_the_page_is_self_contained(league):
    text = league[1].read_text()
    assert "<script" not in text and "src=" not in text and "href=" not in text and "@import" not in text
    assert re.findall(r"https?://[^\"' ]+", text) == ["http://www.w3.org/2000/svg"] * text.count("<svg ")


def test_chromium_shows_the_standings_the_ratings_chart_and_a_heat_map_per_game(league):
    db, page = league
    dom = _chromium("--dump-dom", page.as_uri())
    with ResultsDB(db, create=False) as stored:
        results = stored.results(1)
    rows = re.findall(r"<tr><td class=\"num\">(\d)</td><td>(\w+)</td>", dom)
    assert sorted(name for _, name in rows) == ["baseline", "guard"] and [k for k, _ in rows] == ["1", "2"]
    assert dom.count('<g class="rating"') == 2 and dom.count("<circle") == 2
    assert dom.count('class="heatmap"') == len(results) == 2
    for r in results:  # each game's cells hold its stored heat map: as many rects with a count as cells
        game = dom.split(f'id="game-{r.index}"')[1].split('class="game"')[0]
        shown = [int(c) for c in re.findall(r"<title>(\d+) steps</title>", game)]
        assert shown == r.stats["heatmap"]["counts"] and sum(shown) == 300
    assert "Statistics per game (2 of 2 games with statistics)" in dom


def test_the_screenshot_shows_the_ratings_dots(league, tmp_path):
    from PIL import Image

    shot = tmp_path / "shot.png"
    _chromium("--window-size=1100,900", f"--screenshot={shot}", league[1].as_uri())
    pixels = np.asarray(Image.open(shot).convert("RGB")).astype(int)
    dot = np.all(np.abs(pixels - np.array([0x1F, 0x4E, 0x99])) <= 2, axis=2)  # the rating dots' colour
    rows = np.flatnonzero(dot.any(axis=1))
    assert dot.sum() > 2 * 60  # two dots of radius 6 px
    assert rows.max() - rows.min() > 20  # on two lines of the chart, 30 px apart


def test_a_game_without_statistics_says_so():
    info = TournamentInfo(id=3, created="2026-12-01T00:00:00+00:00", config={"steps": 300, "seed": 0},
                          participants=["red", "blue"])
    old = GameResult(index=0, home="red", away="blue", home_goals=1, away_goals=0, home_penalty=0.0,
                     away_penalty=0.0, result="home")
    page = report_html(info, [old])
    assert "game 0: red 1–0 blue (red wins)" in page and "no statistics stored for this game" in page
    assert "Statistics per game (0 of 1 games with statistics)" in page


def test_report_errors_are_one_line(tmp_path, capsys):
    assert main(["report", "--db", str(tmp_path / "none.sqlite"), "--out", str(tmp_path / "r.html")]) == 2
    assert "no results database" in capsys.readouterr().err and not (tmp_path / "r.html").exists()
