"""benchmarks/strike_ceiling.py: the target speed sets the scripted hit's stroke and timing speeds, reaches the
skill that plays, and out-of-range or script-less agents are refused."""

from __future__ import annotations

import pytest

from benchmarks.strike_ceiling import strike_ceiling, strike_overrides, stroke_parameter, stroke_ratio, table
from policies.hit import HitParams


def test_stroke_ratio_is_the_versions_own() -> None:
    # the baseline's params are the defaults; aggressive strikes at 0.9 with the default timing speed
    assert stroke_ratio("baseline") == HitParams().hit_speed / HitParams().shot_speed
    assert stroke_ratio("aggressive") == 0.9 / HitParams().shot_speed


def test_overrides_of_a_target() -> None:
    assert strike_overrides(2.0, 0.5) == {"hit_speed": 1.0, "shot_speed": 2.0}
    assert strike_overrides(2.0, 0.5, "planned_speed") == {"planned_speed": 1.0, "shot_speed": 2.0}


def test_the_planned_strike_is_set_by_its_own_speed() -> None:
    # the striker's planned strike: planned_speed 2.5 for the timing's 2.6
    assert stroke_parameter("striker") == "planned_speed" and stroke_parameter("baseline") == "hit_speed"
    assert stroke_ratio("striker") == pytest.approx(2.5 / 2.6)


def test_a_version_without_a_script_is_refused() -> None:
    with pytest.raises(ValueError, match="no scripted hit"):
        stroke_ratio("guard")


def test_an_unreachable_setting_is_refused_with_its_name() -> None:
    # 5 m/s asks the stroke for 5 x 0.8 / 1.1 = 3.6 m/s, above hit_speed's bound of 3.0
    with pytest.raises(ValueError, match="hit_speed"):
        strike_ceiling("baseline", speeds=(5.0,), episodes=1)


def test_the_speed_reaches_the_skill() -> None:
    """Two targets on the same 3 episodes: each row carries its overrides, the extra --hit override survives, and
    the strokes differ (the same episodes with the same skill would give the same shots)."""
    rows = strike_ceiling("baseline", speeds=(1.0, 3.5), episodes=3, hit={"backoff": 0.3})
    ratio = stroke_ratio("baseline")
    assert [r["target"] for r in rows] == [1.0, 3.5]
    for row, target in zip(rows, (1.0, 3.5), strict=True):
        assert row["hit"] == {"backoff": 0.3, "hit_speed": ratio * target, "shot_speed": target}
        assert row["episodes"] == sum(row["outcomes"].values()) == 3
        assert 0.0 <= row["success_rate"] <= 1.0
        assert row["penalty_points"]["total"] >= 0.0
    assert rows[0]["shot_speed"] != rows[1]["shot_speed"]


def test_a_planned_strike_curve_sets_and_prints_its_own_stroke_speed() -> None:
    rows = strike_ceiling("striker", speeds=(1.5,), episodes=1)
    assert rows[0]["hit"] == {"planned_speed": pytest.approx(1.5 * 2.5 / 2.6), "shot_speed": 1.5}
    line = table(rows).splitlines()[1]
    assert line.split()[:2] == ["1.50", f"{1.5 * 2.5 / 2.6:.3f}"]
