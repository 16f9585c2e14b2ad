"""Realism profiles: seeded noise, observation delay, model gap, validation of profile files."""

import numpy as np
import pytest

from arena.realism import PROFILES, load_realism
from arena.world import AirHockeyWorld


def _rollout(world: AirHockeyWorld, steps: int = 10) -> np.ndarray:
    out = []
    for _ in range(steps):
        world.hold()
        out.append(world.observe(1))
    return np.array(out)


def test_ideal_observation_is_exact():
    world = AirHockeyWorld("iiwa14", 1)
    world.reset(puck_position=(0.1, 0.1), puck_velocity=(0.3, 0.0, 0.0))
    world.hold()
    np.testing.assert_array_equal(world.observe(1), world.true_observation(1))


def test_noisy_profile_is_reproducible_with_a_seed():
    a = AirHockeyWorld("iiwa14", 1, realism="noisy", seed=3)
    b = AirHockeyWorld("iiwa14", 1, realism="noisy", seed=3)
    c = AirHockeyWorld("iiwa14", 1, realism="noisy", seed=4)
    for w in (a, b, c):
        w.reset(puck_position=(0.1, 0.1), puck_velocity=(0.3, 0.0, 0.0))
    ra, rb, rc = _rollout(a), _rollout(b), _rollout(c)
    np.testing.assert_array_equal(ra, rb)
    assert not np.allclose(ra, rc)


def test_noisy_profile_delays_and_perturbs_the_puck():
    world = AirHockeyWorld("iiwa14", 1, realism="noisy", seed=0)
    world.reset(puck_position=(-0.3, 0.0), puck_velocity=(1.0, 0.0, 0.0))
    seen, true = [], []
    for _ in range(30):
        world.hold()
        seen.append(world.observe(1))
        true.append(world.true_observation(1))
    seen, true = np.array(seen), np.array(true)
    # one control step of delay: the observation at k matches the state at k - 1 up to the noise
    err_delayed = np.abs(seen[1:, 0] - true[:-1, 0])
    assert err_delayed.max() < 6 * PROFILES["noisy"].puck_position_noise[0]
    assert np.abs(seen[1:, 0] - true[1:, 0]).mean() > err_delayed.mean()
    assert np.std(seen[5:, 0] - np.roll(true, 1, axis=0)[5:, 0]) > 0


def test_noisy_profile_draws_a_model_gap_per_episode():
    world = AirHockeyWorld("iiwa14", 1, realism="noisy", seed=1)
    damping = []
    for _ in range(3):
        world.reset()
        damping.append(world.model.dof_damping[world.puck_dof[0]])
    assert len(set(damping)) == 3 and all(0.003 <= d <= 0.007 for d in damping)


def test_profile_from_yaml_and_its_errors(tmp_path):
    good = tmp_path / "lab.yaml"
    good.write_text("puck_position_noise: [0.001, 0.001, 0.0]\nobservation_delay_steps: 2\n")
    profile = load_realism(str(good))
    assert profile.name == "lab" and profile.observation_delay_steps == 2
    unknown = tmp_path / "bad.yaml"
    unknown.write_text("puck_noise: 1\n")
    with pytest.raises(ValueError, match="unknown fields"):
        load_realism(str(unknown))
    broken = tmp_path / "broken.yaml"
    broken.write_text("puck_position_noise: [0.1, \n")
    with pytest.raises(ValueError, match="malformed"):
        load_realism(str(broken))
    inverted = tmp_path / "inv.yaml"
    inverted.write_text("link_mass_scale: [1.1, 0.9]\n")
    with pytest.raises(ValueError, match="link_mass_scale"):
        load_realism(str(inverted))
    with pytest.raises(ValueError, match="unknown realism profile"):
        load_realism("perfect")
