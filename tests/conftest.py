"""Shared test setup: import arena first so that MuJoCo loads with the offscreen GL backend."""

import arena  # noqa: F401
