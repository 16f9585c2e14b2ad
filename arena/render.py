"""Offscreen rendering of world states and of recorded rollouts (MP4 or GIF).

Set ``MUJOCO_GL=egl`` (or ``osmesa``) on a machine without a display. A rollout is recorded as the MuJoCo state
(qpos, qvel) once per control step, which is small (a few hundred bytes per step) and replays exactly.
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path

import mujoco
import numpy as np

#: the scene's named cameras (arena.mjcf)
CAMERAS = ("side", "top")
#: default frame size (pixels)
WIDTH = 640
HEIGHT = 360


class Recorder:
    """Collects the physics state of a world once per control step."""

    def __init__(self) -> None:
        self.qpos: list[np.ndarray] = []

    def capture(self, data: mujoco.MjData) -> None:
        self.qpos.append(data.qpos.copy())

    def as_array(self) -> np.ndarray:
        return np.array(self.qpos)

    def save(self, path: str | Path) -> None:
        np.save(path, self.as_array())


def _camera(name: str) -> str:
    if name in CAMERAS:
        return name
    raise ValueError(f"unknown camera {name!r}; choose one of {CAMERAS}")


class FrameRenderer:
    """Renders RGB frames of one model's states with one offscreen context, for repeated frames (an env's
    ``render()``); :meth:`close` frees the context."""

    def __init__(self, model: mujoco.MjModel, camera: str = "side", width: int = WIDTH, height: int = HEIGHT) -> None:
        self.camera = _camera(camera)
        self._renderer: mujoco.Renderer | None = mujoco.Renderer(model, height=height, width=width)

    def render(self, data: mujoco.MjData) -> np.ndarray:
        """A (height, width, 3) uint8 frame of ``data``'s current state."""
        if self._renderer is None:
            raise RuntimeError("the renderer is closed")
        self._renderer.update_scene(data, camera=self.camera)
        return self._renderer.render().copy()

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None


def render_frame(model: mujoco.MjModel, data: mujoco.MjData, camera: str = "side", width: int = WIDTH,
                 height: int = HEIGHT) -> np.ndarray:
    """One RGB frame (height, width, 3) of the current state."""
    renderer = FrameRenderer(model, camera, width, height)
    try:
        return renderer.render(data)
    finally:
        renderer.close()


def render_states(model: mujoco.MjModel, states: Iterable[np.ndarray], camera: str = "side", width: int = WIDTH,
                  height: int = HEIGHT) -> list[np.ndarray]:
    """Frames of a sequence of qpos vectors."""
    data = mujoco.MjData(model)
    frames = []
    with mujoco.Renderer(model, height=height, width=width) as renderer:
        for qpos in states:
            data.qpos[:] = qpos
            mujoco.mj_forward(model, data)
            renderer.update_scene(data, camera=_camera(camera))
            frames.append(renderer.render().copy())
    return frames


def write_video(model: mujoco.MjModel, states: Iterable[np.ndarray], path: str | Path, fps: int = 50,
                camera: str = "side", width: int = WIDTH, height: int = HEIGHT, every: int = 1) -> Path:
    """Render recorded states to ``path``: MP4 (by extension .mp4) or GIF (.gif). ``every`` skips frames."""
    import imageio.v2 as imageio

    path = Path(path)
    if path.suffix not in (".mp4", ".gif"):
        raise ValueError(f"video path must end in .mp4 or .gif, got {path.name}")
    states = list(states)[::every]
    if not states:
        raise ValueError("no recorded states to render")
    frames = render_states(model, states, camera, width, height)
    path.parent.mkdir(parents=True, exist_ok=True)
    if path.suffix == ".gif":
        imageio.mimsave(path, frames, duration=1000 * every / fps, loop=0)
    else:
        imageio.mimsave(path, frames, fps=max(1, fps // every), macro_block_size=8)
    return path
