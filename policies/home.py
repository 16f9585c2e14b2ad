"""The home skill: back to the ready pose in front of the goal, without sweeping a slow puck along on the way, and
in the way of a slow puck that creeps toward our goal mouth."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from control.params import check_fields, number, param
from policies.geometry import R_CONTACT, goal_threat, move, norm, unit
from policies.skill import Skill, SkillContext


@dataclass(frozen=True)
class HomeParams:
    """Settings of :class:`HomeSkill` (the ``skills.home`` section of a version file)."""

    section: ClassVar[str] = "skills.home"

    x_home: float = param(0.68, number(0.62, 1.27), "[m] x of the ready pose (robot frame)")
    y_home: float = param(0.0, number(-0.44, 0.44), "[m] y of the ready pose")
    speed: float = param(0.8, number(0.05, 3.0), "[m/s] EE speed on the way home")
    tolerance: float = param(0.03, number(0.001, 0.2), "[m] done within this distance of the pose (and slow)")

    def __post_init__(self) -> None:
        check_fields(self)


class HomeSkill(Skill):
    """Return to the ready pose (x_home, y_home) and wait there; done when close and slow. A slow puck whose path
    runs into the area in front of our goal mouth (``policies.geometry.goal_threat``) is blocked first: the ready
    pose leaves a gap in front of the end rim that such a puck slides through."""

    name = "home"

    def __init__(self, params: HomeParams | None = None) -> None:
        super().__init__()
        self.p = params or HomeParams()
        self.target = np.array([self.p.x_home, self.p.y_home])

    def act(self, ctx: SkillContext) -> np.ndarray:
        self.steps += 1
        block = goal_threat(ctx.puck, ctx.ee[:2])
        if block is not None:
            return move(ctx, block, gain=6.0, v_max=self.p.speed)
        if norm(ctx.ee[:2] - self.target) < self.p.tolerance and norm(ctx.ee_velocity) < 0.1:
            self._done = True
        return move(ctx, self._clear_target(ctx), gain=4.0, v_max=self.p.speed)

    def _clear_target(self, ctx: SkillContext) -> np.ndarray:
        """The home target, unless a slow puck lies on the way there: then hold (or step back from a puck that is
        too close) instead of sweeping it along, e.g. a puck just prepared and still rolling."""
        pos, vel = ctx.puck.state()
        ee = ctx.ee[:2]
        if norm(vel) > 1.0:
            return self.target
        path = self.target - ee
        length = norm(path)
        if length < 1e-6:
            return self.target
        along = float(np.clip((pos - ee) @ path / (length * length), 0.0, 1.0))
        if norm(ee + along * path - pos) > R_CONTACT + 0.05:
            return self.target
        away = ee - pos
        if norm(away) < R_CONTACT + 0.04:
            return ee + unit(away) * 0.05
        return ee
