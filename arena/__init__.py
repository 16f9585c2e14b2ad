"""The physical world and the game: models, physics, control pipeline, observations, constraints, tasks, referee."""

import os
import sys

# Offscreen rendering on a machine without a display: MuJoCo picks its GL backend when it is first imported.
if sys.platform.startswith("linux") and not os.environ.get("DISPLAY"):
    os.environ.setdefault("MUJOCO_GL", "egl")
