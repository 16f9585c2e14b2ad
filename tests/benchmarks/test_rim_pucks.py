"""benchmarks/rim_pucks.py: its four kinds of start lie where its docstring says, repeat with the seed, and an
unknown kind is refused."""

from __future__ import annotations

import pytest

from benchmarks.rim_pucks import (
    ABS_Y_RANGE,
    CORNER,
    END_ABS_Y_RANGE,
    END_X_RANGE,
    SLIDE_ABS_Y_RANGE,
    SLIDE_SPEED_RANGE,
    SLIDE_X_RANGE,
    X_RANGE,
    starts,
)


@pytest.mark.parametrize("kind", ["side", "corner", "slide", "end"])
def test_starts_repeat_with_their_seed_and_differ_across_seeds(kind: str) -> None:
    assert starts(kind, 20, seed=3) == starts(kind, 20, seed=3)
    assert starts(kind, 20, seed=3) != starts(kind, 20, seed=4)
    assert len(starts(kind, 20, seed=3)) == 20


def test_side_pucks_rest_against_a_side_rim_of_our_half() -> None:
    for (x, y), velocity in starts("side", 200, seed=0):
        assert X_RANGE[0] <= x <= X_RANGE[1] and ABS_Y_RANGE[0] <= abs(y) <= ABS_Y_RANGE[1]
        assert velocity == (0.0, 0.0)


def test_slide_pucks_run_along_a_side_rim_toward_our_end() -> None:
    signs = set()
    for (x, y), (vx, vy) in starts("slide", 200, seed=0):
        assert SLIDE_X_RANGE[0] <= x <= SLIDE_X_RANGE[1]
        assert SLIDE_ABS_Y_RANGE[0] <= abs(y) <= SLIDE_ABS_Y_RANGE[1]
        assert SLIDE_SPEED_RANGE[0] <= -vx <= SLIDE_SPEED_RANGE[1] and vy == 0.0
        signs.add(y > 0)
    assert signs == {True, False}


def test_corner_pucks_head_for_our_corners() -> None:
    for (x, y), (vx, vy) in starts("corner", 200, seed=0):
        corner_y = CORNER[1] if y > 0 else -CORNER[1]
        to_corner = (CORNER[0] - x, corner_y - y)
        # within the +-15 degree spread: the velocity points at the corner's side of our end
        assert vx * to_corner[0] + vy * to_corner[1] > 0


def test_end_pucks_rest_at_our_end_rim_beside_the_goal_mouth_on_both_sides() -> None:
    signs = set()
    for (x, y), velocity in starts("end", 200, seed=0):
        assert END_X_RANGE[0] <= x <= END_X_RANGE[1] and END_ABS_Y_RANGE[0] <= abs(y) <= END_ABS_Y_RANGE[1]
        assert velocity == (0.0, 0.0)
        signs.add(y > 0)
    assert signs == {True, False}


def test_an_unknown_start_is_refused() -> None:
    with pytest.raises(ValueError, match="side, corner, slide or end"):
        starts("centre", 5, seed=0)
