"""The base-skill interface of the hierarchical agent.

A skill is what the strategy switches between. Each control step it gets a :class:`SkillContext` (the raw
observation, the filtered puck, the shared ATACOM controller and the EE state derived from the controller's own
command) and returns an ATACOM action in [-1, 1]^m; the agent turns that into the joint command with
``ctrl.step``. ``done`` says the skill has finished its job (the strategy may leave it), ``stroke_active`` that it is
in the middle of a stroke that must not be interrupted ("finish the stroke").

Scripted skills (``policies.home``, ``defend``, ``counter_attack``, ``hit``, ``prepare``) and learned ones
(``policies.learned.LearnedSkill``) implement the same interface, so a version file can swap one for the other
without touching the strategy.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from arena.specs import CONTROL_DT
from control.puck_filter import PuckFilter


@dataclass
class SkillContext:
    """What a skill sees in one control step (robot frame)."""

    obs: np.ndarray
    puck: PuckFilter
    ctrl: Any  # control.atacom.AtacomController
    #: the controller's command state (where the next step integrates from)
    q: np.ndarray
    dq: np.ndarray
    #: EE position (x, y, z) and planar velocity of the command state
    ee: np.ndarray
    ee_velocity: np.ndarray
    #: seconds since the agent's last reset, and since the puck last changed sides (the 15 s fault timer)
    time: float = 0.0
    side_timer: float = 0.0
    #: opponent EE (x, y) in our frame, when observed
    opponent_ee: np.ndarray | None = None
    extra: dict = field(default_factory=dict)


class Skill:
    """Base class of every skill: ``start`` on activation, ``act`` each step, ``done`` / ``stroke_active``."""

    name: str = "skill"

    def __init__(self) -> None:
        self.steps = 0
        self._done = False

    def bind(self, ctrl: Any) -> None:
        """Called once by the agent with its controller (``control.atacom.AtacomController``) before any episode: a
        skill that precomputes from the controller's bounds does it here, not in a timed step. Default: nothing."""

    def start(self, ctx: SkillContext) -> None:
        """Called when the strategy switches to this skill."""
        self.steps = 0
        self._done = False

    def act(self, ctx: SkillContext) -> np.ndarray:
        """The ATACOM action for this step."""
        raise NotImplementedError

    @property
    def done(self) -> bool:
        """The skill has finished (or given up); the strategy may switch."""
        return self._done

    @property
    def stroke_active(self) -> bool:
        """In the middle of a stroke: the strategy must not take over (except for the fault timer)."""
        return False

    @property
    def elapsed(self) -> float:
        """Seconds since the skill started."""
        return self.steps * CONTROL_DT
