"""Puck dynamics of the table: free sliding decay, rim restitution, goals (spec §1)."""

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


@pytest.mark.parametrize("start, velocity, axis", [
    ((0.3, 0.2), (0.0, 2.0, 0.0), 1),  # long rim at y = +0.519
    ((0.8, 0.3), (2.0, 0.0, 0.0), 0),  # short rim beside the goal mouth
])
def test_rim_restitution_at_two_metres_per_second(world, start, velocity, axis):
    world.reset(puck_position=start, puck_velocity=velocity)
    speeds = [s[1][axis] for s in _run(world, 40)]
    bounce = next(i for i, v in enumerate(speeds) if v < 0)
    # normal speed a full sample before and after the contact, which may straddle a 20 ms sample
    restitution = -speeds[bounce + 1] / speeds[bounce - 2]
    assert 0.7 <= restitution <= 0.95


def test_puck_through_goal_mouth_leaves_the_table(world):
    world.reset(puck_position=(0.7, 0.1), puck_velocity=(2.0, 0.0, 0.0))
    states = _run(world, 20)
    crossed = [s for s in states if s[0][0] > 0.974]
    assert crossed and all(abs(s[0][1]) < 0.125 for s in crossed)
    assert world.puck_state()[0][0] > 1.1  # nothing behind the goal stops it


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
