"""Offscreen frames and rollout videos."""

import numpy as np
import pytest

from arena.render import Recorder, render_frame, write_video
from arena.world import AirHockeyWorld


@pytest.fixture(scope="module")
def recorded() -> tuple[AirHockeyWorld, np.ndarray]:
    world = AirHockeyWorld("iiwa14", 1)
    world.reset(puck_position=(-0.3, 0.1), puck_velocity=(1.0, 0.5, 0.0))
    rec = Recorder()
    for _ in range(10):
        world.hold()
        rec.capture(world.data)
    return world, rec.as_array()


def test_frame_of_a_state_shows_the_scene(recorded):
    world, _ = recorded
    frame = render_frame(world.model, world.data, "top", 160, 90)
    assert frame.shape == (90, 160, 3) and frame.dtype == np.uint8
    assert frame.std() > 10  # not a blank image


@pytest.mark.parametrize("suffix", [".gif", ".mp4"])
def test_rollout_to_video(recorded, tmp_path, suffix):
    world, states = recorded
    path = write_video(world.model, states, tmp_path / f"roll{suffix}", width=160, height=96)
    assert path.exists() and path.stat().st_size > 1000


def test_video_errors(recorded, tmp_path):
    world, states = recorded
    with pytest.raises(ValueError, match=".mp4 or .gif"):
        write_video(world.model, states, tmp_path / "roll.avi")
    with pytest.raises(ValueError, match="camera"):
        render_frame(world.model, world.data, "front")
