"""The counter-attack skill: turn an incoming puck into a shot at the opponent's goal.

Two modes:

- ``deflect`` (the baseline's): meet the puck and deflect it straight back at the goal in one touch;
- ``block_and_shoot`` (the seed's counter-attack, thesis §4.3.4: "shoot it back towards the opponent's goal
  immediately after blocking it"): block the puck with a defend skill, then shoot it with a hit skill at once,
  without going through the strategy's other states. The agent hands it the version's scripted defend and hit
  (their ``skills.defend`` / ``skills.hit`` params).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from control.params import check_fields, choice, flag, number, param
from control.puck_filter import X_CENTER
from policies.defend import DefendSkill
from policies.geometry import R_CONTACT, in_reach, move, norm, unit
from policies.hit import HitSkill
from policies.shots import plan_shot
from policies.skill import Skill, SkillContext


@dataclass(frozen=True)
class CounterAttackParams:
    """Settings of :class:`CounterAttackSkill` (the ``skills.counter_attack`` section of a version file)."""

    section: ClassVar[str] = "skills.counter_attack"

    mode: str = param("deflect", choice("deflect", "block_and_shoot"),
                      "deflect: one touch back at the goal; block_and_shoot: block (defend), then shoot (hit) at once")
    shoot_max_speed: float = param(0.6, number(0.0, 3.0),
                                   "[m/s] block_and_shoot: after the block, shoots a puck up to this speed")
    line_x: float = param(0.85, number(0.62, 1.27), "[m] interception line (robot frame x)")
    strike_time: float = param(0.15, number(0.0, 1.0), "[s] before contact the mallet starts moving along the normal")
    strike_speed: float = param(1.0, number(0.0, 3.0), "[m/s] mallet speed along the contact normal at contact")
    bank: bool = param(True, flag(), "bank shots (off a long rim) are candidates too")
    speed: float = param(1.2, number(0.05, 3.0), "[m/s] EE speed toward the contact point")
    max_time: float = param(2.5, number(0.1, 30.0), "[s] gives up after this long")

    def __post_init__(self) -> None:
        check_fields(self)


class CounterAttackSkill(Skill):
    """Turn an incoming puck into a shot (see the module docstring for the two modes).

    ``deflect``: intercept the puck and shoot it back at the opponent's goal (direct or bank) in one touch; the
    contact normal is chosen so that the deflected velocity points at the aim, and the mallet moves along it at
    contact. ``block_and_shoot``: ``block`` until it is done, then ``shoot`` if the puck is on our side, within
    reach and no faster than ``shoot_max_speed``; done when the shot is."""

    name = "counter_attack"

    def __init__(self, params: CounterAttackParams | None = None, block: Skill | None = None,
                 shoot: Skill | None = None) -> None:
        super().__init__()
        self.p = params or CounterAttackParams()
        self.contact_step: int | None = None
        #: block_and_shoot's two skills (default: the scripted defend and hit with their default params)
        self.block = block if block is not None else DefendSkill()
        self.shoot = shoot if shoot is not None else HitSkill()
        #: block_and_shoot's phase: "block", then "shoot"
        self.phase = "block"

    def bind(self, ctrl: Any) -> None:
        self.block.bind(ctrl)
        self.shoot.bind(ctrl)

    def start(self, ctx: SkillContext) -> None:
        super().start(ctx)
        self.contact_step = None
        self.phase = "block"
        if self.p.mode == "block_and_shoot":
            self.block.start(ctx)

    @property
    def stroke_active(self) -> bool:
        # the whole counter-attack is one stroke: once the puck is blocked, the counter-attack guard no longer holds
        # (the puck is slow), and the strategy would otherwise leave before the shot
        return not self._done

    def act(self, ctx: SkillContext) -> np.ndarray:
        if self.p.mode == "block_and_shoot":
            return self._block_and_shoot(ctx)
        return self._deflect(ctx)

    def _block_and_shoot(self, ctx: SkillContext) -> np.ndarray:
        self.steps += 1
        if self.phase == "block":
            action = self.block.act(ctx)
            if not self.block.done:
                return action
            pos, vel = ctx.puck.state()
            if pos[0] >= X_CENTER or not in_reach(pos) or norm(vel) > self.p.shoot_max_speed:
                self._done = True
                return action
            self.phase = "shoot"
            self.shoot.start(ctx)
        action = self.shoot.act(ctx)
        self._done = self.shoot.done
        return action

    def _deflect(self, ctx: SkillContext) -> np.ndarray:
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
