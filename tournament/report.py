"""A league report: one self-contained HTML page of a stored tournament (``airhockey report``).

The page needs nothing at view time (no script, no font, no image file, no network): inline CSS and inline SVG.
It shows the standings (the CLI's columns, ``tournament.standings.STANDINGS_COLUMNS``), the ratings with their 95 %
intervals as a chart, the statistics per game of each participant (``tournament.statistics.FIGURES``), and for each
game with statistics a heat map of where the puck was: the steps its centre spent in each cell of the table
(``MatchStatistics``' grid, 20 x 10 cells of about 10 cm), darker for more, with the centre line and the two goal
mouths; home plays on the left (-x).
"""

from __future__ import annotations

import html
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from arena.specs import TABLE
from tournament.results import GameResult
from tournament.standings import STANDINGS_COLUMNS, StandingRow, blocks_for_steps, compute_standings
from tournament.statistics import FIGURES, figure_cells, participant_statistics
from tournament.storage import ResultsDB, ResultsDBError, TournamentInfo

#: heat-map colours from few steps to many (a light-to-dark sequential ramp)
HEAT_RAMP = ((255, 255, 229), (254, 217, 118), (253, 141, 60), (227, 26, 28), (128, 0, 38))
#: pixels per metre of the heat maps
HEAT_SCALE = 180.0

_CSS = """
body { font-family: system-ui, -apple-system, 'Segoe UI', sans-serif; margin: 24px; color: #222; background: #fff; }
h1 { font-size: 22px; margin: 0 0 4px; }
h2 { font-size: 18px; margin: 28px 0 8px; }
h3 { font-size: 13px; margin: 0 0 4px; }
p.meta { color: #555; margin: 0; font-size: 13px; }
table { border-collapse: collapse; font-size: 13px; }
th, td { padding: 3px 8px; border-bottom: 1px solid #ddd; white-space: nowrap; }
th { background: #f3f3f3; text-align: left; } td.num { text-align: right; font-variant-numeric: tabular-nums; }
.games { display: flex; flex-wrap: wrap; gap: 14px; }
.game { border: 1px solid #ddd; padding: 8px; border-radius: 4px; width: 368px; }
.game p { font-size: 12px; margin: 4px 0 0; color: #444; }
"""


def _cell(text: str, numeric: bool) -> str:
    return f'<td class="num">{html.escape(text)}</td>' if numeric else f"<td>{html.escape(text)}</td>"


def standings_html(rows: Sequence[StandingRow]) -> str:
    head = "".join(f"<th>{html.escape(name)}</th>" for name, _, _ in STANDINGS_COLUMNS)
    body = "".join("<tr>" + "".join(_cell(cell(row), justify == "right") for _, justify, cell in STANDINGS_COLUMNS)
                   + "</tr>" for row in rows)
    return f'<table id="standings-table"><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>'


def _ticks(low: float, high: float, count: int = 6) -> list[float]:
    """Round tick values covering [low, high]."""
    raw = (high - low) / max(1, count)
    magnitude = 10 ** math.floor(math.log10(raw)) if raw > 0 else 1.0
    step = next(m * magnitude for m in (1, 2, 5, 10) if m * magnitude >= raw)
    first = math.ceil(low / step) * step
    return [first + k * step for k in range(int((high - first) / step) + 1)]


def ratings_svg(rows: Sequence[StandingRow]) -> str:
    """One line per agent (in rank order): its rating as a dot, its 95 % interval as a bar, on an Elo axis."""
    left, right, top, row_h = 170, 150, 20, 30
    width = 760
    low = min(min(r.rating_ci95[0] for r in rows), 1500.0)
    high = max(max(r.rating_ci95[1] for r in rows), 1500.0)
    pad = max(10.0, 0.05 * (high - low))
    low, high = low - pad, high + pad
    height = top + row_h * len(rows) + 34

    def x(elo: float) -> float:
        return left + (elo - low) / (high - low) * (width - left - right)

    parts = [f'<svg id="ratings-chart" xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" '
             f'viewBox="0 0 {width} {height}" role="img" aria-label="ratings with 95 % intervals">']
    axis_y = top + row_h * len(rows) + 4
    for tick in _ticks(low, high):
        parts.append(f'<line x1="{x(tick):.1f}" y1="{top - 6}" x2="{x(tick):.1f}" y2="{axis_y}" stroke="#e4e4e4"/>'
                     f'<text x="{x(tick):.1f}" y="{axis_y + 16}" font-size="11" text-anchor="middle" '
                     f'fill="#555">{tick:.0f}</text>')
    parts.append(f'<line x1="{x(1500.0):.1f}" y1="{top - 6}" x2="{x(1500.0):.1f}" y2="{axis_y}" stroke="#999" '
                 f'stroke-dasharray="4 3"/>')
    for k, row in enumerate(rows):
        y = top + row_h * k + row_h / 2
        lo, hi = row.rating_ci95
        parts.append(
            f'<g class="rating" data-agent="{html.escape(row.agent)}">'
            f'<text x="{left - 10}" y="{y + 4:.1f}" font-size="13" text-anchor="end">{html.escape(row.agent)}</text>'
            f'<line x1="{x(lo):.1f}" y1="{y:.1f}" x2="{x(hi):.1f}" y2="{y:.1f}" stroke="#3b6fb6" stroke-width="6" '
            f'stroke-linecap="round" opacity="0.45"/>'
            f'<circle cx="{x(row.rating):.1f}" cy="{y:.1f}" r="6" fill="#1f4e99"/>'
            f'<text x="{x(hi) + 8:.1f}" y="{y + 4:.1f}" font-size="11" fill="#333">{row.rating:.0f} '
            f'[{lo:.0f}, {hi:.0f}]</text></g>')
    parts.append(f'<text x="{(left + width - right) / 2:.1f}" y="{height - 2}" font-size="11" text-anchor="middle" '
                 f'fill="#555">rating (Elo scale, mean 1500)</text></svg>')
    return "".join(parts)


def statistics_html(rows: Sequence[StandingRow], results: Sequence[GameResult]) -> str:
    columns = [figure_cells(participant_statistics(results, row.agent)) for row in rows]
    head = "<th>per game</th>" + "".join(f"<th>{html.escape(row.agent)}</th>" for row in rows)
    body = "".join(f"<tr><td>{html.escape(label)}</td>" + "".join(_cell(cells[k], True) for cells in columns)
                   + "</tr>" for k, (label, _) in enumerate(FIGURES))
    return f'<table id="statistics-table"><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>'


def _heat_colour(share: float) -> str:
    """The ramp's colour at ``share`` in [0, 1] (linear between its stops)."""
    position = min(1.0, max(0.0, share)) * (len(HEAT_RAMP) - 1)
    k = min(int(position), len(HEAT_RAMP) - 2)
    t = position - k
    rgb = [round(a + (b - a) * t) for a, b in zip(HEAT_RAMP[k], HEAT_RAMP[k + 1], strict=True)]
    return f"rgb({rgb[0]},{rgb[1]},{rgb[2]})"


def heatmap_svg(heatmap: dict[str, Any], label: str) -> str:
    """The table seen from above (home at the left), each cell coloured by the steps the puck spent there."""
    nx, ny = heatmap["bins"]
    counts = heatmap["counts"]
    most = max(counts) if counts and max(counts) > 0 else 1
    mouth = 8.0
    width, height = TABLE.length * HEAT_SCALE, TABLE.width * HEAT_SCALE
    cw, ch = width / nx, height / ny
    parts = [f'<svg class="heatmap" xmlns="http://www.w3.org/2000/svg" width="{width + 2 * mouth:.0f}" '
             f'height="{height:.0f}" viewBox="{-mouth} 0 {width + 2 * mouth:.0f} {height:.0f}" role="img" '
             f'aria-label="{html.escape(label)}">']
    for row in range(ny):
        for col in range(nx):
            count = counts[row * nx + col]
            # y grows upwards on the table and downwards in SVG
            parts.append(f'<rect x="{col * cw:.1f}" y="{height - (row + 1) * ch:.1f}" width="{cw + 0.3:.1f}" '
                         f'height="{ch + 0.3:.1f}" fill="{_heat_colour(math.sqrt(count / most))}">'
                         f'<title>{count} steps</title></rect>')
    goal_top = height / 2 - TABLE.goal_half_width * HEAT_SCALE
    goal_h = 2 * TABLE.goal_half_width * HEAT_SCALE
    parts.append(f'<rect x="0" y="0" width="{width:.1f}" height="{height:.1f}" fill="none" stroke="#333" '
                 f'stroke-width="2"/><line x1="{width / 2:.1f}" y1="0" x2="{width / 2:.1f}" y2="{height:.1f}" '
                 f'stroke="#333" stroke-dasharray="5 4"/>'
                 f'<rect x="{-mouth}" y="{goal_top:.1f}" width="{mouth}" height="{goal_h:.1f}" fill="#333"/>'
                 f'<rect x="{width:.1f}" y="{goal_top:.1f}" width="{mouth}" height="{goal_h:.1f}" fill="#333"/></svg>')
    return "".join(parts)


def _game_html(result: GameResult) -> str:
    verdict = {"home": f"{result.home} wins", "away": f"{result.away} wins", "draw": "draw"}[result.result]
    title = f"game {result.index}: {result.home} {result.home_goals}–{result.away_goals} {result.away} ({verdict})"
    if result.forfeit:
        title += f", forfeit: {result.forfeit}"
    if not result.stats:
        body = "<p>no statistics stored for this game</p>"
    else:
        home, away = result.stats["sides"]
        body = heatmap_svg(result.stats["heatmap"], title) + (
            f"<p>{html.escape(result.home)}: {home['shots']} shots, {home['shots_on_target']} on target, "
            f"{home['saves']} saves · {html.escape(result.away)}: {away['shots']} shots, "
            f"{away['shots_on_target']} on target, {away['saves']} saves · "
            f"{result.stats['steps']} steps, puck on {html.escape(result.home)}'s half "
            f"{100.0 * home['own_half_share']:.0f} %</p>")
    return f'<div class="game" id="game-{result.index}"><h3>{html.escape(title)}</h3>{body}</div>'


def report_html(info: TournamentInfo, results: Sequence[GameResult]) -> str:
    """The page of one stored tournament and its finished games."""
    steps = int(info.config["steps"])
    rows = compute_standings(results, list(info.participants), blocks_per_game=blocks_for_steps(steps))
    options = info.config.get("options", {})
    meta = (f"{len(results)} games of {steps} steps · participants: {', '.join(info.participants)} · seed "
            f"{info.config.get('seed')} · realism {options.get('realism', 'ideal')} · created {info.created}")
    with_stats = [r for r in results if r.stats]
    games = "".join(_game_html(r) for r in results)
    return (f'<!doctype html><html lang="en"><head><meta charset="utf-8"><title>League report: tournament '
            f'{info.id}</title><style>{_CSS}</style></head><body>'
            f'<h1>Tournament {info.id}</h1><p class="meta">{html.escape(meta)}</p>'
            f'<section id="standings"><h2>Standings</h2>{standings_html(rows)}</section>'
            f'<section id="ratings"><h2>Ratings with 95 % intervals</h2>{ratings_svg(rows)}</section>'
            f'<section id="statistics"><h2>Statistics per game ({len(with_stats)} of {len(results)} games with '
            f'statistics)</h2>{statistics_html(rows, results)}</section>'
            f'<section id="games"><h2>Where the puck was, game by game</h2><div class="games">{games}</div>'
            f'</section></body></html>')


def write_report(db_path: str | Path, out: str | Path, tournament_id: int | None = None) -> Path:
    """Write the report of tournament ``tournament_id`` (default: the latest) in ``db_path`` to ``out``; returns
    the path. An unusable database or a missing tournament is a one-line :class:`ResultsDBError`."""
    with ResultsDB(db_path, create=False) as db:
        tid = tournament_id if tournament_id is not None else db.latest_tournament()
        if tid is None:
            raise ResultsDBError(f"{db_path} holds no tournament")
        info = db.tournament(tid)
        results = db.results(tid)
    target = Path(out)
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = target.with_suffix(target.suffix + ".tmp")
    tmp.write_text(report_html(info, results), encoding="utf-8")
    tmp.replace(target)  # a reader never sees half a page
    return target
