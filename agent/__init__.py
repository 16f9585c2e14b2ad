"""What plays: the finite-state strategy, the hierarchical agent over the skills, the simple agents, agent versions."""

import arena  # noqa: F401  (arena's import chooses MuJoCo's offscreen GL backend before MuJoCo loads)
