"""What plays: the agent interface, the shared ATACOM controller, strategies, puck estimation, agent versions."""

import arena  # noqa: F401  (arena's import chooses MuJoCo's offscreen GL backend before MuJoCo loads)
