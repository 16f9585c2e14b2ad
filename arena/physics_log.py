"""MuJoCo's warnings, kept for the world that caused them instead of printed.

Left alone, MuJoCo prints each warning ("Nan, Inf or huge value in CTRL ... The simulation is unstable") to stdout
and appends it to ``MUJOCO_LOG.TXT`` in the current directory, over whatever the command line is showing.
:func:`install` routes every MuJoCo warning of the process into a pending list instead (``mujoco.set_mju_user_warning``;
once, and only if no other handler is installed); :class:`arena.world.AirHockeyWorld` takes the pending messages
after each reset and step into its own log (``world.physics_warnings``), and the match and the task envs report them
as events of the game.
"""

from __future__ import annotations

import mujoco

_pending: list[str] = []


def _on_warning(message: str) -> None:
    _pending.append(message)


def install() -> None:
    """Route MuJoCo's warnings into the pending list (idempotent; keeps a handler someone else installed)."""
    if mujoco.get_mju_user_warning() is None:
        mujoco.set_mju_user_warning(_on_warning)


def take_pending() -> list[str]:
    """The warnings MuJoCo raised since the last call (oldest first); empties the list."""
    if not _pending:
        return []
    messages = _pending.copy()
    _pending.clear()
    return messages
