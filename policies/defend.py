"""The defend skill: meet a fast puck on the defence line and take its speed out with a soft catch."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from control.params import check_fields, number, param
from policies.geometry import R_CONTACT, goal_threat, move, norm
from policies.skill import Skill, SkillContext


@dataclass(frozen=True)
class DefendParams:
    """Settings of :class:`DefendSkill` (the ``skills.defend`` section of a version file)."""

    section: ClassVar[str] = "skills.defend"

    line_x: float = param(0.80, number(0.62, 1.27), "[m] defence line (robot frame x)")
    catch_time: float = param(0.25, number(0.0, 1.0), "[s] before contact the mallet starts giving way")
    catch_ratio: float = param(0.3, number(0.0, 1.0), "share of the puck velocity the mallet moves with at contact")
    done_speed: float = param(0.15, number(0.0, 2.0), "[m/s] after contact, done once the puck is slower")
    leave_speed: float = param(0.6, number(0.0, 5.0), "[m/s] after contact, done once the puck leaves faster")
    max_time: float = param(3.0, number(0.1, 30.0), "[s] gives up after this long")
    speed: float = param(1.2, number(0.05, 3.0), "[m/s] EE speed toward the interception point")

    def __post_init__(self) -> None:
        check_fields(self)


class DefendSkill(Skill):
    """Intercept on the defence line and take the speed out of the puck: at arrival the mallet gives way along
    the puck's direction (a soft catch), then holds; done when the puck is slow or leaves. A glancing contact that
    sends the puck toward our goal (off the mallet and a side rim) is blocked instead of held
    (``policies.geometry.goal_threat``)."""

    name = "defend"

    def __init__(self, params: DefendParams | None = None) -> None:
        super().__init__()
        self.p = params or DefendParams()
        self.contact = False

    def start(self, ctx: SkillContext) -> None:
        super().start(ctx)
        self.contact = False

    @property
    def stroke_active(self) -> bool:
        return not self._done

    def act(self, ctx: SkillContext) -> np.ndarray:
        p = self.p
        self.steps += 1
        pos, vel = ctx.puck.state()
        gap = norm(pos - ctx.ee[:2]) - R_CONTACT
        if gap < 0.01:
            self.contact = True
        speed = norm(vel)
        if (self.contact and (speed < p.done_speed or vel[0] > p.leave_speed)) or self.elapsed > p.max_time:
            self._done = True
        if self.contact or vel[0] > -0.05:
            block = goal_threat(ctx.puck, ctx.ee[:2]) if self.contact else None
            if block is not None:
                return move(ctx, block, gain=6.0, v_max=p.speed)
            # after the catch: stay put (a moving mallet would re-launch the puck)
            return move(ctx, ctx.ee[:2], gain=2.0, v_max=0.3)
        # the puck centre meets the mallet one contact distance in front of the defence line
        pred = ctx.puck.time_to_line(p.line_x + R_CONTACT, horizon=2.5)
        if pred is None:
            return move(ctx, np.array([p.line_x, pos[1]]), v_max=p.speed)
        meet = np.array([p.line_x, float(pred.position[1])])
        if pred.t < p.catch_time:
            # give way: at contact the mallet moves with catch_ratio of the puck velocity (less relative speed,
            # less rebound); now it must be that far ahead of the meeting point
            v_ff = p.catch_ratio * pred.velocity
            return move(ctx, meet - v_ff * pred.t, v_ff=v_ff, gain=8.0, v_max=p.speed)
        return move(ctx, meet - p.catch_ratio * pred.velocity * p.catch_time, v_max=p.speed)
