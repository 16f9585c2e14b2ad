"""Plot helpers: the group mean and band on the shared span, and the ranges the curriculum sent."""

from __future__ import annotations

import numpy as np

from curricula.plot import applied_ranges, group_mean_band
from curricula.schedule import Schedule


def test_mean_and_band_on_the_span_all_runs_cover():
    a = (np.array([0.0, 10.0, 20.0]), np.array([0.0, 1.0, 2.0]))
    b = (np.array([5.0, 15.0, 30.0]), np.array([1.0, 3.0, 6.0]))
    grid, mean, low, high = group_mean_band([a, b])
    np.testing.assert_array_equal(grid, [5.0, 10.0, 15.0, 20.0])
    # a at 5, 10, 15, 20: 0.5, 1, 1.5, 2; b: 1, 2, 3, 4
    np.testing.assert_allclose(mean, [0.75, 1.5, 2.25, 3.0])
    np.testing.assert_allclose(low, [0.5, 1.0, 1.5, 2.0])
    np.testing.assert_allclose(high, [1.0, 2.0, 3.0, 4.0])


def test_applied_ranges_follow_the_update_grid_and_the_boundaries():
    schedule = Schedule.from_mapping("defend", "iiwa14", {
        "classes": {"easy": {"x": [0.7, 0.9]}, "hard": {}},
        "phases": [{"hold": "easy", "steps": 150}, {"move": ["easy", "hard"], "steps": 100}]})
    steps, ranges = applied_ranges(schedule, 100, 300)
    np.testing.assert_array_equal(steps, [0, 100, 150, 200, 250, 300])
    low, high = ranges["x"]
    np.testing.assert_allclose(low, [0.7, 0.7, 0.7, 0.495, 0.29, 0.29])
    np.testing.assert_allclose(high, [0.9, 0.9, 0.9, 0.775, 0.65, 0.65])
