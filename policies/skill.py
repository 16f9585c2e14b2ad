"""The base-skill interface of the hierarchical agent, and a skill backed by a learned SB3 SAC policy.

A skill is what the strategy switches between. Each control step it gets a :class:`SkillContext` (the raw
observation, the filtered puck, the shared ATACOM controller and the EE state derived from the controller's own
command) and returns an ATACOM action in [-1, 1]^m; the agent turns that into the joint command with
``ctrl.step``. ``done`` says the skill has finished its job (the strategy may leave it), ``stroke_active`` that it is
in the middle of a stroke that must not be interrupted ("finish the stroke").

Scripted skills (``policies.home``, ``defend``, ``counter_attack``, ``hit``, ``prepare``) and learned ones implement
the same interface, so a version file can swap one for the other without touching the strategy.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from arena.specs import CONTROL_DT
from control.params import REQUIRED, check_fields, number, param, text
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


@dataclass(frozen=True)
class LearnedSkillParams:
    """A state played by an SB3 SAC policy instead of its scripted skill (``learned.<state>`` of a version file)."""

    section: ClassVar[str] = "learned.<state>"

    checkpoint: str = param(REQUIRED, text(), "path of the SB3 SAC checkpoint")
    done_after: float = param(2.0, number(0.02, 60.0), "[s] the skill reports done after this long")

    def __post_init__(self) -> None:
        check_fields(self)


class LearnedSkill(Skill):
    """A skill whose action comes from an SB3 SAC checkpoint trained on the task envs' learning observation.

    The observation is mapped to the task envs' ``learning`` layout (``arena.tasks.observations.LearningLayout``:
    puck xy and velocity, q, dq, EE xyz and velocity, scaled to [-1, 1], collision flag 0) with the filtered puck
    state in place of the raw one. ``params.done_after`` bounds how long the skill plays (seconds).
    """

    def __init__(self, name: str, params: LearnedSkillParams, device: str = "cpu") -> None:
        super().__init__()
        from stable_baselines3 import SAC

        from arena.specs import robot_spec
        from arena.tasks.observations import LearningLayout

        self.name = name
        self.model = SAC.load(params.checkpoint, device=device)
        self.layout = LearningLayout(robot_spec("iiwa14"))
        expected = self.model.observation_space.shape
        if expected != (self.layout.size,):
            raise ValueError(f"checkpoint {params.checkpoint}: observation shape {expected}, the learning layout "
                             f"has ({self.layout.size},)")
        self.done_after = params.done_after

    def observation(self, ctx: SkillContext) -> np.ndarray:
        """The learning-layout observation for the policy."""
        obs = np.asarray(ctx.obs, dtype=float).copy()
        pos, vel = ctx.puck.state()
        obs[0:2], obs[3:5] = pos, vel
        ee_vel = np.array([ctx.ee_velocity[0], ctx.ee_velocity[1], 0.0])
        return self.layout.build(obs, ctx.ee, ee_vel, False)

    def act(self, ctx: SkillContext) -> np.ndarray:
        self.steps += 1
        action, _ = self.model.predict(self.observation(ctx), deterministic=True)
        if self.elapsed >= self.done_after:
            self._done = True
        return np.clip(np.asarray(action, dtype=float).reshape(-1), -1.0, 1.0)
