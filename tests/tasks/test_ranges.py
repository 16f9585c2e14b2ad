"""Initial-state distributions: the reference defaults, containment over many draws, the curriculum interface."""

from __future__ import annotations

import math

import numpy as np
import pytest

from arena.tasks.ranges import DEFEND, HIT_IIWA, HIT_PLANAR, PREPARE, TaskRanges, default_ranges

from .helpers import make


@pytest.mark.parametrize("ranges", [HIT_PLANAR, HIT_IIWA, DEFEND, PREPARE,
                                    DEFEND.with_changes(x=(0.1, 0.2), speed=(0.5, 0.6), angle=(0.0, 0.1))])
def test_draws_stay_in_ranges(ranges):
    rng = np.random.default_rng(0)
    states = [ranges.draw(rng) for _ in range(10_000)]
    assert all(ranges.contains(s) for s in states)
    xs = np.array([s.position[0] for s in states])
    x_regions = [ranges.x] + ([ranges.x_alt] if ranges.x_alt else [])
    assert min(r[0] for r in x_regions) <= xs.min() and xs.max() <= max(r[1] for r in x_regions)
    ys = np.array([s.position[1] for s in states])
    y_bound = max(ranges.y[1], (ranges.y_alt or ranges.y)[1])
    assert np.all(np.abs(ys) <= y_bound) and (ranges.y_abs or ys.min() >= ranges.y[0])
    speeds = np.array([math.hypot(*s.velocity[:2]) for s in states])
    assert ranges.speed[0] - 1e-9 <= speeds.min() and speeds.max() <= ranges.speed[1] + 1e-9
    spins = np.array([s.velocity[2] for s in states])
    assert ranges.spin[0] <= spins.min() and spins.max() <= ranges.spin[1]


def test_challenge_defaults():
    assert default_ranges("defend", "iiwa14") == DEFEND and default_ranges("counter_attack", "planar3") == DEFEND
    assert DEFEND.x == (0.29, 0.65) and DEFEND.speed == (1.0, 3.0) and DEFEND.spin == (-10.0, 10.0)
    assert HIT_PLANAR.speed == (0.0, 0.0) and HIT_IIWA.angle == pytest.approx((-math.pi / 2 - 0.1, math.pi / 2 + 0.1))
    rng = np.random.default_rng(1)
    draws = [PREPARE.draw(rng) for _ in range(10_000)]
    first = [abs(s.position[1]) >= 0.39105 and s.position[0] >= -0.8 for s in draws]
    assert np.mean(first) == pytest.approx(0.5287, abs=0.02)  # region probability p = 0.5287
    with pytest.raises(ValueError, match="unknown task"):
        default_ranges("juggle", "iiwa14")


@pytest.mark.parametrize("changes,match", [({"x": (0.5, 0.3)}, "inverted"), ({"speed": ()}, "pair"),
                                           ({"y": (-0.7, 0.2)}, "leaves"), ({"angle": (0.0, float("nan"))}, "finite"),
                                           ({"speed": (-1.0, 1.0)}, "leaves"), ({"p_first": 1.5}, "p_first"),
                                           ({"x_alt": (0.0, 0.1)}, "together"), ({"spped": (0.0, 1.0)}, "unknown")])
def test_invalid_ranges_raise(changes, match):
    with pytest.raises(ValueError, match=match):
        DEFEND.with_changes(**changes)


def test_point_range_is_allowed():
    r = TaskRanges(x=(0.3, 0.3), y=(0.0, 0.0), speed=(2.0, 2.0))
    s = r.draw(np.random.default_rng(0))
    assert s.position == (0.3, 0.0) and s.velocity[:2] == pytest.approx((-2.0, 0.0))


def test_set_task_ranges_between_episodes():
    env = make("AirHockey/Defend-v0", robot="planar3")
    env.set_task_ranges(x=(0.5, 0.5), y=(0.1, 0.1), speed=(1.5, 1.5), angle=(0.0, 0.0), spin=(0.0, 0.0))
    _, info = env.reset(seed=0)
    assert info["initial_state"]["position"] == [0.5, 0.1]
    puck, vel = env.world.puck_state()
    np.testing.assert_allclose(puck[:2], [0.5, 0.1])
    np.testing.assert_allclose(vel, [-1.5, 0.0, 0.0], atol=1e-12)
    before = env.ranges
    with pytest.raises(ValueError):
        env.set_task_ranges(speed=(3.0, 1.0))
    assert env.ranges is before  # a rejected change leaves the ranges as they were


def test_ranges_kwarg_and_initial_state_option():
    env = make("AirHockey/Defend-v0", robot="planar3", task_ranges={"speed": (1.0, 1.0)})
    assert env.ranges.speed == (1.0, 1.0)
    env.reset(seed=0, options={"initial_state": {"position": (0.2, -0.1), "velocity": (-1.0, 0.5, 2.0)}})
    puck, vel = env.world.puck_state()
    np.testing.assert_allclose(puck[:2], [0.2, -0.1])
    np.testing.assert_allclose(vel, [-1.0, 0.5, 2.0])
