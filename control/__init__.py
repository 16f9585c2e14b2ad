"""Low-level control, the floor the skills stand on: the shared ATACOM controller, the puck filter and the online
estimators of the observation delay and the puck's damping, and the ATACOM action wrapper of the task envs.

It imports from ``arena`` (the world) only; skills, strategies and agents build on it.
"""

import arena  # noqa: F401  (arena's import chooses MuJoCo's offscreen GL backend before MuJoCo loads)
