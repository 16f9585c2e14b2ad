"""The Ray backend plays the same games as local workers, on a local cluster the runner starts itself.

``ray`` is in the ``test`` extra, so this runs wherever the tests do (CI included): a missing ray is a broken test
setup and fails here instead of skipping.
"""

import pytest
import ray

from tournament.game import play_game
from tournament.runner import TournamentError, run_tournament


def _outcomes(results):
    return [(r.index, r.home, r.away, r.home_goals, r.away_goals, r.result, r.seed) for r in results]


def test_ray_local_cluster_matches_inline_games(tmp_path):
    kwargs = dict(steps=150, seed=4, progress=False)
    _, inline = run_tournament(["guard", "statue"], play_game, tmp_path / "a.sqlite", **kwargs)
    _, on_ray = run_tournament(["guard", "statue"], play_game, tmp_path / "b.sqlite", ray_address="local", **kwargs)
    assert _outcomes(on_ray) == _outcomes(inline)
    assert not ray.is_initialized()  # the runner shut down the cluster it started


def test_unreachable_ray_cluster_is_a_clear_error(tmp_path):
    # refused at once (Ray's own client would retry for 30 s), in one line
    with pytest.raises(TournamentError, match=r"^cannot connect to Ray at 'ray://127.0.0.1:1': Connection refused$"):
        run_tournament(["guard", "statue"], play_game, tmp_path / "c.sqlite", steps=10, seed=0, progress=False,
                       ray_address="ray://127.0.0.1:1")
