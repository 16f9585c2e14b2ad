"""The high-level strategy: a finite-state machine (``transitions``) that picks which base skill plays.

States: home, defend, counter_attack, hit, prepare. Each control step :meth:`Strategy.update` computes the puck
features (side of the table, speed, direction, predicted crossing of the defence line, distance to the rims, the
15 s side timer) and fires the ``tick`` trigger; its transitions are tried in order and the first whose guards pass
is taken (the order is the priority). Anti-chatter rules:

- ``dwell``: a state is left only after ``min_dwell_steps`` steps in it, or once its skill is done;
- ``finish the stroke``: never while the skill is mid-stroke (except the fault rule);
- ``hysteresis``: the current state's own guard is evaluated with relaxed thresholds (``*_hysteresis``), and a
  state whose guard still holds is not left for a lower-priority one.

The fault rule: when the puck has been on our side for ``fault_time`` seconds (the referee faults at 15 s), play it
(hit, or prepare at a rim) regardless of dwell and stroke.
Every threshold is a field of :class:`StrategyParams`; :func:`describe` and :func:`mermaid` print the machine.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import Any, ClassVar

import numpy as np
from transitions import Machine

from control.params import ParamError, check_fields, from_mapping, integer, number, param
from control.puck_filter import X_CENTER, PuckModel, predict_state, time_to_line

STATES = ["home", "defend", "counter_attack", "hit", "prepare"]

@dataclass(frozen=True)
class StrategyParams:
    """The strategy's thresholds (robot frame; the ``strategy`` section of a version file)."""

    section: ClassVar[str] = "strategy"

    min_dwell_steps: int = param(10, integer(0, 100), "steps in a state before it may be left (unless done)")
    fault_time: float = param(11.0, number(1.0, 14.9), "[s] puck on our side this long: play it (referee: 15 s)")
    own_side_margin: float = param(0.05, number(0.0, 0.5), "[m] 'own side' ends this far before the centre line")
    defend_line_x: float = param(0.80, number(0.62, 1.2), "[m] the defence line the crossing is predicted at")
    defend_min_speed: float = param(0.5, number(0.05, 5.0), "[m/s] defend pucks approaching faster (-vx)")
    defend_width: float = param(0.45, number(0.1, 0.6), "[m] ... that cross the defence line within abs(y) <= this")
    defend_min_time: float = param(0.08, number(0.0, 1.0), "[s] ... no sooner than this")
    max_prediction_time: float = param(2.5, number(0.1, 5.0), "[s] crossings further ahead are not predicted")
    counter_min_speed: float = param(0.3, number(0.0, 5.0), "[m/s] counter-attack approaching pucks from this speed")
    counter_max_speed: float = param(0.5, number(0.0, 5.0), "[m/s] ... up to this speed")
    counter_width: float = param(0.35, number(0.0, 0.6), "[m] ... crossing the defence line within abs(y) <= this")
    counter_min_time: float = param(0.35, number(0.0, 2.0), "[s] ... no sooner than this")
    hit_max_speed: float = param(0.6, number(0.0, 3.0), "[m/s] hit pucks slower than this in the hit zone")
    hit_x_min: float = param(0.74, number(0.55, 1.5), "[m] hit zone: x from")
    hit_x_max: float = param(1.35, number(0.6, 1.51), "[m] hit zone: x to")
    hit_y_max: float = param(0.38, number(0.1, 0.5), "[m] hit zone: abs(y) up to")
    prepare_max_speed: float = param(0.12, number(0.0, 3.0), "[m/s] prepare pucks slower than this outside the zone "
                                                             "(a rolling puck stays with the hit skill)")
    speed_hysteresis: float = param(0.1, number(0.0, 1.0), "[m/s] the current state's speed thresholds relax by this")
    zone_hysteresis: float = param(0.03, number(0.0, 0.2), "[m] the current state's zone bounds relax by this")

    def __post_init__(self) -> None:
        check_fields(self)
        if self.counter_min_speed > self.counter_max_speed:
            raise ParamError("strategy.counter_min_speed must be <= strategy.counter_max_speed, got "
                             f"{self.counter_min_speed} > {self.counter_max_speed}")
        if self.hit_x_min >= self.hit_x_max:
            raise ParamError(f"strategy.hit_x_min must be < strategy.hit_x_max, got {self.hit_x_min} >= "
                             f"{self.hit_x_max}")


def strategy_params(params: StrategyParams | Mapping[str, Any] | None) -> StrategyParams:
    """``params`` as :class:`StrategyParams`: a version file's ``strategy`` mapping holds only overrides."""
    return params if isinstance(params, StrategyParams) else from_mapping(StrategyParams, params)


@dataclass
class PuckFeatures:
    """What the guards look at, computed once per step from the filtered puck state."""

    x: float
    y: float
    vx: float
    vy: float
    speed: float
    own_side: bool
    #: predicted crossing of the defence line: time (s) and y; None when not coming
    cross_t: float | None
    cross_y: float | None
    side_timer: float
    #: where the puck comes to rest (3 s ahead, rim bounces included): a slow puck rolling into the hit zone
    #: needs no preparing
    rest_x: float = 0.0
    rest_y: float = 0.0


#: the guard of each playing state, its transitions' documentation (for describe / mermaid)
GUARD_TEXT = {
    "defend": "approaching: vx < -defend_min_speed, crosses defend_line_x within max_prediction_time "
              "(t >= defend_min_time) at |y| <= defend_width",
    "counter_attack": "approaching: counter_min_speed <= speed <= counter_max_speed, crosses the defence line "
                      "with t >= counter_min_time at |y| <= counter_width",
    "hit": "own side, speed < hit_max_speed, hit_x_min <= x <= hit_x_max, |y| <= hit_y_max",
    "prepare": "own side, speed < prepare_max_speed, outside the hit zone (|y| > hit_y_max or x < hit_x_min), "
               "and not coming to rest inside it",
    "home": "none of the above (puck on the opponent's side, moving away, or unreachable)",
}
FAULT_TEXT = "fault: puck on our side for side_timer >= fault_time (referee: 15 s) -> play it, ignoring dwell/stroke"


class Strategy:
    """The FSM; ``state`` is the current skill's name (the ``transitions`` model attribute)."""

    state: str

    def __init__(self, params: StrategyParams | None = None, model: PuckModel | None = None,
                 only_tactic: str | None = None) -> None:
        self.p = params or StrategyParams()
        if only_tactic is not None and only_tactic not in STATES[1:]:
            raise ValueError(f"parameter 'only_tactic' must be null or one of {STATES[1:]}, got {only_tactic!r}")
        #: like the reference's only_tactic: restrict play to home + one skill (task evaluations)
        self.only_tactic = only_tactic
        self.model = model or PuckModel()
        self.f: PuckFeatures | None = None
        self.skill_done = False
        self.stroke_active = False
        self.steps_in_state = 0
        self.machine = Machine(model=self, states=STATES, initial="home", auto_transitions=False,
                               ignore_invalid_triggers=True, after_state_change="_entered")
        for dest in ("hit", "prepare"):
            self.machine.add_transition("tick", [s for s in STATES if s != dest], dest,
                                        conditions=["fault_imminent", f"want_{dest}"])
        for dest in ("defend", "hit", "counter_attack", "prepare"):
            self.machine.add_transition("tick", [s for s in STATES if s != dest], dest,
                                        conditions=["may_leave", f"want_{dest}"], unless=["keep_current"])
        self.machine.add_transition("tick", [s for s in STATES if s != "home"], "home",
                                    conditions=["may_leave"], unless=["keep_current"])

    def reset(self) -> None:
        self.machine.set_state("home")
        self.steps_in_state = 0
        self.f = None

    def _entered(self) -> None:
        self.steps_in_state = 0

    # ------------------------------------------------------------------------------------------------ features
    def features(self, position: np.ndarray, velocity: np.ndarray, side_timer: float) -> PuckFeatures:
        p = self.p
        x, y = float(position[0]), float(position[1])
        vx, vy = float(velocity[0]), float(velocity[1])
        cross = None
        if vx < 0 and x > p.defend_line_x:
            cross = time_to_line(np.array([x, y]), np.array([vx, vy]), p.defend_line_x,
                                 p.max_prediction_time, self.model)
        speed = float(np.hypot(vx, vy))
        rest_x, rest_y = x, y
        if 0.0 < speed < p.prepare_max_speed + p.speed_hysteresis:
            rest = predict_state(np.array([x, y]), np.array([vx, vy]), 3.0, self.model)
            rest_x, rest_y = float(rest.position[0]), float(rest.position[1])
        return PuckFeatures(x, y, vx, vy, speed, x < X_CENTER - p.own_side_margin,
                            None if cross is None else cross.t, None if cross is None else float(cross.position[1]),
                            float(side_timer), rest_x, rest_y)

    def update(self, position: np.ndarray, velocity: np.ndarray, side_timer: float = 0.0,
               skill_done: bool = False, stroke_active: bool = False) -> str:
        """One decision: the state (skill) to play this step."""
        self.f = self.features(position, velocity, side_timer)
        self.skill_done = skill_done
        self.stroke_active = stroke_active
        self.steps_in_state += 1
        # Most steps change nothing: the trigger (whose bookkeeping costs several times the guards) is fired only
        # when one of its transitions will pass; the guards have no side effects, so this is the same machine.
        if self._tick_would_fire():
            self.tick()
        return self.state

    def _tick_would_fire(self) -> bool:
        """Whether some ``tick`` transition from the current state passes all its conditions, checked in the
        machine's own order with the machine's own conditions (``predicate() == target``, first failure stops)."""
        for transition in self.machine.events["tick"].transitions.get(self.state, ()):
            for cond in transition.conditions:
                predicate = cond.func if callable(cond.func) else getattr(self, cond.func)
                if predicate() != cond.target:
                    break
            else:
                return True
        return False

    # ------------------------------------------------------------------------------------------------ guards
    def _relax(self, state: str) -> float:
        return 1.0 if self.state == state else 0.0

    def may_leave(self) -> bool:
        """Dwell and finish-the-stroke."""
        if self.stroke_active:
            return False
        # home is the ready state: it is left as soon as there is something to play
        return self.state == "home" or self.skill_done or self.steps_in_state >= self.p.min_dwell_steps

    def keep_current(self) -> bool:
        """Hysteresis: the current state's own guard (relaxed) still holds and its skill is not done."""
        if self.skill_done or self.state == "home":
            return False
        return bool(getattr(self, f"want_{self.state}")())

    def fault_imminent(self) -> bool:
        f = self.f
        return bool(f is not None and f.own_side and f.side_timer >= self.p.fault_time)

    def want_defend(self) -> bool:
        f, p = self.f, self.p
        if self.only_tactic not in (None, "defend"):
            return False
        r = self._relax("defend")
        if f is None or f.cross_t is None:
            return False
        return (f.vx < -(p.defend_min_speed - r * p.speed_hysteresis)
                and f.cross_t >= p.defend_min_time * (1 - r)
                and abs(f.cross_y) <= p.defend_width + r * p.zone_hysteresis)

    def want_counter_attack(self) -> bool:
        f, p = self.f, self.p
        if self.only_tactic not in (None, "counter_attack"):
            return False
        r = self._relax("counter_attack")
        if f is None or f.cross_t is None:
            return False
        h = r * p.speed_hysteresis
        return (p.counter_min_speed - h <= f.speed <= p.counter_max_speed + h and f.vx < 0
                and f.cross_t >= p.counter_min_time * (1 - r)
                and abs(f.cross_y) <= p.counter_width + r * p.zone_hysteresis)

    def _in_hit_zone(self, relax: float, at_rest: bool = False) -> bool:
        f, p = self.f, self.p
        z = relax * p.zone_hysteresis
        x, y = (f.rest_x, f.rest_y) if at_rest else (f.x, f.y)
        return p.hit_x_min - z <= x <= p.hit_x_max + z and abs(y) <= p.hit_y_max + z

    def want_hit(self) -> bool:
        f, p = self.f, self.p
        if self.only_tactic not in (None, "hit"):
            return False
        if f is None or not f.own_side:
            return False
        r = self._relax("hit")
        return f.speed < p.hit_max_speed + r * p.speed_hysteresis and self._in_hit_zone(r)

    def want_prepare(self) -> bool:
        f, p = self.f, self.p
        if self.only_tactic not in (None, "prepare"):
            return False
        if f is None or not f.own_side:
            return False
        r = self._relax("prepare")
        # leaving prepare needs the puck clearly inside the hit zone (the zone shrinks by the hysteresis)
        return (f.speed < p.prepare_max_speed + r * p.speed_hysteresis and not self._in_hit_zone(-r)
                and not self._in_hit_zone(-r, at_rest=True))


def _transitions_table(p: StrategyParams) -> list[tuple[str, str, str]]:
    rows: list[tuple[str, str, str]] = []
    for dest in ("hit", "prepare"):
        cond = f"fault_imminent (side_timer >= {p.fault_time} s) and want_{dest}"
        rows.append(("* (not " + dest + ")", dest, cond))
    for dest in ("defend", "hit", "counter_attack", "prepare"):
        rows.append(("* (not " + dest + ")", dest, f"may_leave and want_{dest} and not keep_current"))
    rows.append(("* (not home)", "home", "may_leave and not keep_current"))
    return rows


def describe(params: StrategyParams | Mapping[str, Any] | None = None) -> str:
    """The machine as text: states, transitions in priority order, guards with this version's thresholds."""
    p = strategy_params(params)
    lines = ["states: " + ", ".join(STATES) + " (initial: home)", "",
             "transitions (trigger 'tick' every control step, first match wins):"]
    for i, (src, dst, cond) in enumerate(_transitions_table(p), 1):
        lines.append(f"  {i}. {src} -> {dst}: {cond}")
    lines += ["", "guards:"]
    for state in ("defend", "counter_attack", "hit", "prepare", "home"):
        lines.append(f"  want_{state}: {GUARD_TEXT[state]}")
    lines.append(f"  may_leave: skill done, or >= min_dwell_steps ({p.min_dwell_steps}) steps in the state, "
                 "and the skill is not mid-stroke")
    lines.append("  keep_current: the current state's guard with relaxed thresholds (speed_hysteresis "
                 f"{p.speed_hysteresis}, zone_hysteresis {p.zone_hysteresis}) and its skill not done")
    lines.append(f"  {FAULT_TEXT}")
    lines += ["", "thresholds:"]
    lines += [f"  {f.name}: {getattr(p, f.name)}" for f in fields(p)]
    return "\n".join(lines)


def mermaid(params: StrategyParams | Mapping[str, Any] | None = None) -> str:
    """A Mermaid ``stateDiagram-v2`` of the machine (guards abbreviated; see :func:`describe`)."""
    p = strategy_params(params)
    lines = ["stateDiagram-v2", "    [*] --> home"]
    labels = {
        "defend": f"vx < -{p.defend_min_speed}, crosses x={p.defend_line_x} at abs(y) <= {p.defend_width}",
        "counter_attack": (f"{p.counter_min_speed} <= speed <= {p.counter_max_speed}, "
                           f"t >= {p.counter_min_time}"),
        "hit": f"own side, speed < {p.hit_max_speed}, in hit zone",
        "prepare": f"own side, speed < {p.prepare_max_speed}, at a rim, not rolling into the hit zone",
    }
    for src in STATES:
        for dst in ("defend", "counter_attack", "hit", "prepare"):
            if src != dst:
                lines.append(f"    {src} --> {dst}: {labels[dst]}")
        if src != "home":
            lines.append(f"    {src} --> home: nothing to play (after dwell / stroke)")
    lines.append(f"    note right of home: fault rule at {p.fault_time} s forces hit / prepare")
    return "\n".join(lines)
