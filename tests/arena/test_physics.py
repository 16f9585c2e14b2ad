"""Puck dynamics of the table: free sliding decay, rim restitution, goal posts, goals (docs/arena.md)."""

import numpy as np
import pytest

from arena.world import AirHockeyWorld


@pytest.fixture(scope="module")
def world() -> AirHockeyWorld:
    return AirHockeyWorld("iiwa14", 1)


def _run(world: AirHockeyWorld, steps: int) -> list[tuple[np.ndarray, np.ndarray]]:
    states = []
    for _ in range(steps):
        world.hold()
        states.append(world.puck_state())
    return states


def test_free_puck_speed_decays_at_half_per_second(world):
    world.reset(puck_position=(-0.2, 0.0), puck_velocity=(0.8, 0.3, 0.0))
    v0 = np.linalg.norm(world.puck_state()[1][:2])
    _run(world, 25)
    v = np.linalg.norm(world.puck_state()[1][:2])
    rate = -np.log(v / v0) / 0.5
    assert rate == pytest.approx(0.5, rel=0.05)


@pytest.mark.parametrize("start, velocity, axis, expected", [
    ((0.3, 0.2), (0.0, 2.0, 0.0), 1, 0.783),  # long rim at y = +0.519
    ((0.8, 0.3), (2.0, 0.0, 0.0), 0, 0.703),  # short rim beside the goal mouth
])
def test_rim_restitution_at_two_metres_per_second(world, start, velocity, axis, expected):
    world.reset(puck_position=start, puck_velocity=velocity)
    speeds = [s[1][axis] for s in _run(world, 40)]
    bounce = next(i for i, v in enumerate(speeds) if v < 0)
    # normal speed a full sample before and after the contact, which may straddle a 20 ms sample (three samples
    # of the 0.5 1/s decay: the reference's 0.76 long / 0.72 short measure 0.78 / 0.70 this way)
    restitution = -speeds[bounce + 1] / speeds[bounce - 2]
    assert restitution == pytest.approx(expected, abs=0.005)


def _shot_at_the_post(world: AirHockeyWorld, start: np.ndarray, velocity: np.ndarray) -> tuple[float, float] | None:
    """(outgoing / incoming speed, outgoing / incoming kinetic energy with spin) of one shot, or None if it scored
    or touched nothing. Incoming: the last sample before the contact; outgoing: 0.2 s later."""
    world.reset(puck_position=tuple(start), puck_velocity=tuple(velocity))
    before = world.puck_state()[1]
    for _ in range(40):
        world.hold()
        v = world.puck_state()[1]
        if np.abs(v - before).max() > 0.05 * np.linalg.norm(velocity[:2]):
            break
        before = v
    else:
        return None
    _run(world, 10)
    position, after = world.puck_state()
    if position[0] > 0.974 and abs(position[1]) < 0.125:
        return None

    def energy(v: np.ndarray) -> float:
        return 0.5 * 0.01 * (v[0] ** 2 + v[1] ** 2) + 0.5 * 5e-6 * v[2] ** 2

    return float(np.linalg.norm(after[:2]) / np.linalg.norm(before[:2])), energy(after) / energy(before)


def test_shots_at_the_goal_post_never_gain_speed(world):
    # Straight shots past the post at (0.979, 0.13) at 2 and 5 m/s, and angled shots at the corner at 4 m/s, both
    # corners of the far goal. Before the posts were frictionless, shots at y0 = 0.134-0.141 left up to 3.5 times
    # faster (and 26 times the energy, spinning at up to 960 rad/s); measured now: at most 0.91 (energy 0.83).
    shots = [((0.8, y0), (speed, 0.0, 0.0)) for speed in (2.0, 5.0) for y0 in np.arange(0.100, 0.165, 0.004)]
    for side in (1.0, -1.0):
        corner = np.array([0.974, side * 0.13])
        for angle in np.deg2rad([-40.0, -20.0, 0.0, 20.0, 40.0]):
            heading = np.array([np.cos(angle), side * np.sin(angle)])
            across = np.array([-heading[1], heading[0]])
            for offset in np.arange(-0.04, 0.041, 0.008):
                shots.append((corner + offset * across - 0.25 * heading, (*(4.0 * heading), 0.0)))
    ratios = [r for start, v in shots if (r := _shot_at_the_post(world, np.array(start), np.array(v))) is not None]
    assert len(ratios) > 100  # most shots bounce (the rest score)
    speed_ratio, energy_ratio = np.array(ratios).max(axis=0)
    assert speed_ratio < 0.95 and energy_ratio < 0.9


def test_puck_through_goal_mouth_leaves_the_table(world):
    world.reset(puck_position=(0.7, 0.05), puck_velocity=(2.0, 0.0, 0.0))
    states = _run(world, 20)
    crossed = [s for s in states if s[0][0] > 0.974]
    assert crossed and all(abs(s[0][1]) < 0.125 for s in crossed)
    assert world.puck_state()[0][0] > 1.1  # nothing behind the goal stops it


def test_puck_grazing_the_post_is_deflected_into_the_goal(world):
    # at y = 0.1 the puck's edge (0.132) overlaps the post at y = 0.13: the frictionless post turns it inward
    world.reset(puck_position=(0.7, 0.1), puck_velocity=(2.0, 0.0, 0.0))
    states = _run(world, 20)
    first_in = next(s for s in states if s[0][0] > 0.974)
    assert abs(first_in[0][1]) < 0.125 and first_in[1][1] < -1.0


def test_puck_outside_goal_mouth_bounces(world):
    world.reset(puck_position=(0.7, 0.15), puck_velocity=(2.0, 0.0, 0.0))
    states = _run(world, 30)
    assert max(s[0][0] for s in states) < 0.974
    assert world.puck_state()[1][0] < 0


def test_planar_scene_has_the_same_table(world):
    planar = AirHockeyWorld("planar3", 1)
    planar.reset(puck_position=(-0.2, 0.0), puck_velocity=(0.8, 0.0, 0.0))
    world.reset(puck_position=(-0.2, 0.0), puck_velocity=(0.8, 0.0, 0.0))
    for _ in range(10):
        planar.hold()
        world.hold()
    np.testing.assert_allclose(planar.puck_state()[0], world.puck_state()[0], atol=1e-9)


@pytest.mark.parametrize("mode", ["fast", "exact"])
def test_puck_mallet_contact_is_seen_at_any_millisecond(mode):
    world = AirHockeyWorld("iiwa14", 1, controller_mode=mode)
    world.reset(puck_position=(-0.6, 0.0), puck_velocity=(-3.0, 0.0, 0.0))  # straight at the resting mallet
    touched = []
    for _ in range(15):
        world.hold()
        touched.append(world.puck_mallet_contact(1))
    assert 1 <= sum(touched) <= 3  # a brief touch, seen even where it ends between two control steps
    assert world.puck_state()[1][0] > 0.5  # and the puck went back
    world.reset()
    world.hold()
    assert not world.puck_mallet_contact(1)
