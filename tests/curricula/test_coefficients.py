"""The hypersphere mapping of importance coefficients, the arm grid, coefficient spaces and the smoother."""

import math

import numpy as np
import pytest

from curricula.coefficients import (
    CoefficientSpace,
    angle_grid,
    angles_to_coefficients,
    coefficients_to_angles,
    mix_coefficients,
    rotate_toward,
)

HALF_PI = math.pi / 2
HIT_FEATURES = ("ee_progress", "puck_progress", "ee_speed", "goal")


@pytest.mark.parametrize("features", [2, 3, 4, 7])
def test_angles_give_non_negative_unit_vectors_that_map_back(features: int) -> None:
    rng = np.random.default_rng(features)
    for theta in rng.uniform(0.01, HALF_PI - 0.01, size=(50, features - 1)):
        c = angles_to_coefficients(theta)
        assert c.shape == (features,)
        assert np.linalg.norm(c) == pytest.approx(1.0, abs=1e-12)
        assert np.all(c > 0.0)
        np.testing.assert_allclose(coefficients_to_angles(c), theta, atol=1e-12)


def test_known_coefficients() -> None:
    np.testing.assert_allclose(angles_to_coefficients(np.zeros(3)), [1.0, 0.0, 0.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(angles_to_coefficients(np.full(3, HALF_PI)), [0.0, 0.0, 0.0, 1.0], atol=1e-15)
    np.testing.assert_allclose(angles_to_coefficients(np.array([0.3])), [math.cos(0.3), math.sin(0.3)])
    np.testing.assert_allclose(angles_to_coefficients(np.full(3, math.pi / 4)),
                               [1 / math.sqrt(2), 0.5, 1 / (2 * math.sqrt(2)), 1 / (2 * math.sqrt(2))])


def test_angles_of_coefficients_at_the_edges_and_any_scale() -> None:
    np.testing.assert_array_equal(coefficients_to_angles(np.array([0.0, 0.0, 0.0, 5.0])), [HALF_PI] * 3)
    np.testing.assert_array_equal(coefficients_to_angles(np.array([2.0, 0.0, 0.0, 0.0])), [0.0] * 3)
    np.testing.assert_allclose(coefficients_to_angles(np.array([0.0, 1.0, 0.0, 0.0])), [HALF_PI, 0.0, 0.0])
    np.testing.assert_allclose(coefficients_to_angles(np.array([1.0, 1.0])), [math.pi / 4])
    c = np.array([0.2, 0.5, 0.1, 0.7])
    np.testing.assert_allclose(coefficients_to_angles(30.0 * c), coefficients_to_angles(c), atol=1e-15)


@pytest.mark.parametrize("theta", [[], [[0.1, 0.2]], [0.1, float("nan")], [-0.01, 0.2], [0.1, HALF_PI + 1e-6]])
def test_bad_angles_are_refused(theta: list) -> None:
    with pytest.raises(ValueError):
        angles_to_coefficients(np.array(theta))


@pytest.mark.parametrize("c", [[1.0], [0.0, 0.0, 0.0], [0.5, -0.1, 0.5], [0.5, float("inf")], [[1.0, 0.0]]])
def test_bad_coefficients_are_refused(c: list) -> None:
    with pytest.raises(ValueError):
        coefficients_to_angles(np.array(c))


def test_the_teams_arm_grid() -> None:
    arms = angle_grid(3)
    assert arms.shape == (27, 3)
    assert set(np.unique(arms)) == {0.0, math.pi / 4, HALF_PI}
    assert len({tuple(row) for row in arms}) == 27
    np.testing.assert_array_equal(arms[0], [0.0, 0.0, 0.0])
    np.testing.assert_array_equal(arms[-1], [HALF_PI] * 3)  # the target corner: the last feature alone
    np.testing.assert_array_equal(arms[1], [0.0, 0.0, math.pi / 4])  # the last angle varies fastest
    np.testing.assert_allclose(angle_grid(1, 5)[:, 0], [0.0, math.pi / 8, math.pi / 4, 3 * math.pi / 8, HALF_PI])
    # theta_1 = 0 is the first feature alone whatever the other angles (9 arms), theta_2 = 0 makes theta_3 moot
    coefficients = np.round([angles_to_coefficients(theta) for theta in arms], 12)
    assert len({tuple(c) for c in coefficients}) == 15


@pytest.mark.parametrize("dims, values", [(0, 3), (2, 1), (2.0, 3), (True, 3)])
def test_bad_grids_are_refused(dims: object, values: int) -> None:
    with pytest.raises(ValueError):
        angle_grid(dims, values)  # type: ignore[arg-type]


def test_a_coefficient_space_names_the_coefficients() -> None:
    space = CoefficientSpace(HIT_FEATURES)
    assert space.dims == 3
    weights = space.coefficients(np.array([math.pi / 4, math.pi / 4, math.pi / 4]))
    assert list(weights) == list(HIT_FEATURES)
    assert weights["ee_progress"] == pytest.approx(1 / math.sqrt(2))
    assert weights["goal"] == pytest.approx(1 / (2 * math.sqrt(2)))
    np.testing.assert_array_equal(space.angles({"goal": 1.0}), [HALF_PI] * 3)
    np.testing.assert_allclose(space.angles(weights), [math.pi / 4] * 3, atol=1e-12)
    with pytest.raises(ValueError, match="unknown feature"):
        space.angles({"gaol": 1.0})
    with pytest.raises(ValueError, match="3 angles"):
        space.coefficients(np.zeros(2))


@pytest.mark.parametrize("features", [("goal",), ("goal", "goal"), ("goal", ""), ["a", "b"]])
def test_bad_spaces_are_refused(features: object) -> None:
    with pytest.raises(ValueError):
        CoefficientSpace(features)  # type: ignore[arg-type]



def test_mixing_keeps_a_share_of_the_target() -> None:
    mixed = mix_coefficients(np.array([1.0, 0.0, 0.0, 0.0]), np.array([0.0, 0.0, 0.0, 2.0]), 0.25)
    np.testing.assert_allclose(mixed, np.array([0.75, 0.0, 0.0, 0.25]) / math.hypot(0.75, 0.25))
    with pytest.raises(ValueError, match="share"):
        mix_coefficients(np.array([1.0, 0.0]), np.array([0.0, 1.0]), 1.5)
    with pytest.raises(ValueError, match="2 entries"):
        mix_coefficients(np.array([1.0, 0.0]), np.array([0.0, 1.0, 0.0]), 0.5)


@pytest.mark.parametrize("steps", [2, 5])
def test_rotating_reaches_the_farthest_proposal_in_exactly_k_steps(steps: int) -> None:
    current, proposal = np.array([0.0, 0.0, 0.0, 1.0]), np.array([1.0, 0.0, 0.0, 0.0])
    taken = 0
    while not np.allclose(current, proposal, atol=1e-12):
        moved = rotate_toward(current, proposal, HALF_PI / steps)
        assert np.linalg.norm(moved) == pytest.approx(1.0)
        assert np.all(moved >= 0.0)
        assert math.acos(min(1.0, float(moved @ current))) == pytest.approx(HALF_PI / steps)
        current, taken = moved, taken + 1
        assert taken <= steps
    assert taken == steps


def test_a_near_proposal_is_reached_at_once() -> None:
    proposal = angles_to_coefficients(np.array([HALF_PI, HALF_PI, HALF_PI - 0.1]))
    np.testing.assert_allclose(rotate_toward(np.array([0.0, 0.0, 0.0, 1.0]), proposal, 0.2), proposal, atol=1e-15)
    with pytest.raises(ValueError, match="max_angle"):
        rotate_toward(np.array([0.0, 1.0]), np.array([1.0, 0.0]), 0.0)
    with pytest.raises(ValueError, match="non-negative"):
        rotate_toward(np.array([0.0, -1.0]), np.array([1.0, 0.0]), 0.1)
