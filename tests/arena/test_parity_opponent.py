"""Parity of the hit task's scripted opponent with the reference: its curve, its phase and its smooth start."""

import math

import numpy as np
import pytest

from arena.kinematics import RobotModel
from arena.tasks.opponent import ScriptedHitOpponent, opponent_ee_target
from arena.tasks.tasks import HitEnv

STEPS = 150  # 3 s, more than one period (2 pi / 3 rad/s = 2.09 s)
HEIGHT = 0.1645


def reference_curve(k: np.ndarray) -> np.ndarray:
    """The reference's EE path in the robot-2 frame at step k = 1, 2, ...: phase pi/2 + 0.06 k."""
    phase = math.pi / 2 + 0.06 * k
    return np.stack([0.65 + 0.05 * np.sin(2 * phase), 0.16 * np.cos(phase), np.full_like(phase, HEIGHT)], axis=1)


@pytest.fixture(scope="module")
def reached() -> np.ndarray:
    """The opponent's EE (robot-2 frame, forward kinematics of the simulated q) after each of STEPS steps, with
    robot 1 holding q0 and the puck far from both mallets."""
    env = HitEnv(observation="challenge")
    env.reset(seed=0, options={"initial_state": {"position": (-0.5, 0.0)}})
    hold = np.concatenate([env.robot_spec.q0, np.zeros(env.robot_spec.n_joints)])
    out = []
    for _ in range(STEPS):
        env.step(hold)
        out.append(env.world.ee_position(2, "robot"))
    return np.array(out)


def test_commanded_targets_are_the_reference_curve():
    opponent = ScriptedHitOpponent()
    fk = RobotModel("iiwa14", gravity=False)
    targets = np.array([fk.ee_position(opponent.command()[0]) for _ in range(STEPS)])
    np.testing.assert_allclose(targets, reference_curve(np.arange(1, STEPS + 1)), atol=2e-6)


def test_command_is_the_finite_difference_from_q0():
    opponent = ScriptedHitOpponent()
    first, second = opponent.command(), opponent.command()
    np.testing.assert_allclose(first[1], (first[0] - opponent.spec.q0) / 0.02)
    np.testing.assert_allclose(second[1], (second[0] - first[0]) / 0.02)
    opponent.reset()
    np.testing.assert_array_equal(opponent.command(), first)


def test_curve_starts_at_the_home_position():
    np.testing.assert_allclose(opponent_ee_target(math.pi / 2, HEIGHT), [0.65, 0.0, HEIGHT], atol=1e-12)


def test_reached_trajectory_follows_the_curve_in_phase(reached):
    error = np.linalg.norm(reached - reference_curve(np.arange(1, STEPS + 1)), axis=1)
    # measured: at most 5.8 mm (step 1, the arm starting from rest), 3.8 mm once it moves
    assert error.max() < 0.007
    assert error[5:].max() < 0.0045
    # a quarter period ahead (the old start at t = 0) would be up to 0.16 m away
    ahead = np.linalg.norm(reached - reference_curve(np.arange(1, STEPS + 1) + 26), axis=1)
    assert ahead.max() > 0.15


def test_start_is_smooth(reached):
    path = np.vstack([[0.65, 0.0, HEIGHT], reached])
    speed = np.linalg.norm(np.diff(path, axis=0), axis=1) / 0.02
    # the reference's opponent stays below 0.71 m/s from the first step on; measured here: 0.29 m/s on the first
    # step, 0.69 m/s at most
    assert speed[0] < 0.35
    assert speed.max() < 0.71
