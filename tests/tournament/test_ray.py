"""The optional Ray backend plays the same games as local workers (skipped without the 'ray' extra)."""

import pytest

from tournament.game import play_game
from tournament.runner import TournamentError, run_tournament

ray = pytest.importorskip("ray")


def _outcomes(results):
    return [(r.index, r.home, r.away, r.home_goals, r.away_goals, r.result, r.seed) for r in results]


def test_ray_local_cluster_matches_inline_games(tmp_path):
    kwargs = dict(steps=150, seed=4, progress=False)
    _, inline = run_tournament(["guard", "statue"], play_game, tmp_path / "a.sqlite", **kwargs)
    _, on_ray = run_tournament(["guard", "statue"], play_game, tmp_path / "b.sqlite", ray_address="local", **kwargs)
    assert _outcomes(on_ray) == _outcomes(inline)


def test_unreachable_ray_cluster_is_a_clear_error(tmp_path):
    with pytest.raises(TournamentError, match="cannot connect to Ray"):
        run_tournament(["guard", "statue"], play_game, tmp_path / "c.sqlite", steps=10, seed=0, progress=False,
                       ray_address="ray://127.0.0.1:1")
