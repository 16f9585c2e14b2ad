"""The counter-attack skill: meet an incoming puck and deflect it straight back at the opponent's goal."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from control.params import check_fields, flag, number, param
from policies.geometry import R_CONTACT, move, norm, unit
from policies.shots import plan_shot
from policies.skill import Skill, SkillContext


@dataclass(frozen=True)
class CounterAttackParams:
    """Settings of :class:`CounterAttackSkill` (the ``skills.counter_attack`` section of a version file)."""

    section: ClassVar[str] = "skills.counter_attack"

    line_x: float = param(0.85, number(0.62, 1.27), "[m] interception line (robot frame x)")
    strike_time: float = param(0.15, number(0.0, 1.0), "[s] before contact the mallet starts moving along the normal")
    strike_speed: float = param(1.0, number(0.0, 3.0), "[m/s] mallet speed along the contact normal at contact")
    bank: bool = param(True, flag(), "bank shots (off a long rim) are candidates too")
    speed: float = param(1.2, number(0.05, 3.0), "[m/s] EE speed toward the contact point")
    max_time: float = param(2.5, number(0.1, 30.0), "[s] gives up after this long")

    def __post_init__(self) -> None:
        check_fields(self)


class CounterAttackSkill(Skill):
    """Intercept the incoming puck and shoot it back at the opponent's goal (direct or bank): the contact normal
    is chosen so that the deflected velocity points at the aim, and the mallet moves along it at contact."""

    name = "counter_attack"

    def __init__(self, params: CounterAttackParams | None = None) -> None:
        super().__init__()
        self.p = params or CounterAttackParams()
        self.contact_step: int | None = None

    def start(self, ctx: SkillContext) -> None:
        super().start(ctx)
        self.contact_step = None

    @property
    def stroke_active(self) -> bool:
        return not self._done

    def act(self, ctx: SkillContext) -> np.ndarray:
        cfg = self.p
        self.steps += 1
        pos, vel = ctx.puck.state()
        if self.contact_step is None and norm(pos - ctx.ee[:2]) - R_CONTACT < 0.01:
            self.contact_step = self.steps
        if self.contact_step is not None:
            if self.steps - self.contact_step > 10 or vel[0] > 0.3:
                self._done = True
            return move(ctx, ctx.ee[:2], gain=2.0, v_max=0.5)
        if self.elapsed > cfg.max_time or vel[0] > 0.1:
            self._done = True
        pred = ctx.puck.time_to_line(cfg.line_x, horizon=2.0)
        if pred is None:
            return move(ctx, np.array([cfg.line_x - 0.05, pos[1]]), v_max=cfg.speed)
        p = pred.position
        d = plan_shot(p, ctx.ee, ctx.opponent_ee, cfg.bank).direction
        # outgoing v' = v - (1 + e)((v - v_m).n) n: for v' along d the normal bisects -v and d
        n = unit(d * (0.6 * norm(pred.velocity) + cfg.strike_speed) - pred.velocity)
        contact = p - n * R_CONTACT
        if pred.t < cfg.strike_time:
            v_ff = n * cfg.strike_speed
            return move(ctx, contact - v_ff * pred.t, v_ff=v_ff, gain=8.0, v_max=cfg.speed)
        return move(ctx, contact - n * cfg.strike_speed * cfg.strike_time, v_max=cfg.speed)
