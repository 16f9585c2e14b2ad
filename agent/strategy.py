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
Every threshold is a key of :data:`DEFAULTS`; :func:`describe` and :func:`mermaid` print the machine.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from transitions import Machine

from control.puck_filter import X_CENTER, PuckModel, predict_state, time_to_line

STATES = ["home", "defend", "counter_attack", "hit", "prepare"]

#: strategy thresholds (robot frame, m, m/s, s) with (min, max) ranges for validation
DEFAULTS: dict[str, float] = {
    "min_dwell_steps": 10,
    "fault_time": 11.0,
    "own_side_margin": 0.05,
    "defend_line_x": 0.80,
    "defend_min_speed": 0.5,
    "defend_width": 0.45,
    "defend_min_time": 0.08,
    "max_prediction_time": 2.5,
    "counter_min_speed": 0.3,
    "counter_max_speed": 0.5,
    "counter_width": 0.35,
    "counter_min_time": 0.35,
    "hit_max_speed": 0.6,
    "hit_x_min": 0.74,
    "hit_x_max": 1.35,
    "hit_y_max": 0.38,
    "prepare_max_speed": 0.3,
    "speed_hysteresis": 0.1,
    "zone_hysteresis": 0.03,
}
RANGES: dict[str, tuple[float, float]] = {
    "min_dwell_steps": (0, 100),
    "fault_time": (1.0, 14.9),
    "own_side_margin": (0.0, 0.5),
    "defend_line_x": (0.62, 1.2),
    "defend_min_speed": (0.05, 5.0),
    "defend_width": (0.1, 0.6),
    "defend_min_time": (0.0, 1.0),
    "max_prediction_time": (0.1, 5.0),
    "counter_min_speed": (0.0, 5.0),
    "counter_max_speed": (0.0, 5.0),
    "counter_width": (0.0, 0.6),
    "counter_min_time": (0.0, 2.0),
    "hit_max_speed": (0.0, 3.0),
    "hit_x_min": (0.55, 1.5),
    "hit_x_max": (0.6, 1.51),
    "hit_y_max": (0.1, 0.5),
    "prepare_max_speed": (0.0, 3.0),
    "speed_hysteresis": (0.0, 1.0),
    "zone_hysteresis": (0.0, 0.2),
}
INT_KEYS = {"min_dwell_steps"}


def validate_strategy_params(params: dict[str, Any], prefix: str = "strategy") -> dict[str, float]:
    """Defaults updated by ``params``; unknown key, wrong type or out of range -> ValueError naming the key."""
    out: dict[str, float] = dict(DEFAULTS)
    for key, value in params.items():
        name = f"{prefix}.{key}"
        if key not in DEFAULTS:
            raise ValueError(f"unknown parameter {name!r}; valid: {sorted(DEFAULTS)}")
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ValueError(f"parameter {name!r} must be a number, got {value!r}")
        if key in INT_KEYS and not isinstance(value, int):
            raise ValueError(f"parameter {name!r} must be an integer, got {value!r}")
        lo, hi = RANGES[key]
        if not (lo <= value <= hi) or not np.isfinite(value):
            raise ValueError(f"parameter {name!r} must be in [{lo}, {hi}], got {value!r}")
        out[key] = value
    if out["counter_min_speed"] > out["counter_max_speed"]:
        raise ValueError(f"parameter {prefix}.counter_min_speed must be <= counter_max_speed")
    if out["hit_x_min"] >= out["hit_x_max"]:
        raise ValueError(f"parameter {prefix}.hit_x_min must be < hit_x_max")
    return out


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

    def __init__(self, params: dict[str, Any] | None = None, model: PuckModel | None = None,
                 only_tactic: str | None = None) -> None:
        self.p = validate_strategy_params(params or {})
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
        if vx < 0 and x > p["defend_line_x"]:
            cross = time_to_line(np.array([x, y]), np.array([vx, vy]), p["defend_line_x"],
                                 p["max_prediction_time"], self.model)
        speed = float(np.hypot(vx, vy))
        rest_x, rest_y = x, y
        if 0.0 < speed < p["prepare_max_speed"] + p["speed_hysteresis"]:
            rest = predict_state(np.array([x, y]), np.array([vx, vy]), 3.0, self.model)
            rest_x, rest_y = float(rest.position[0]), float(rest.position[1])
        return PuckFeatures(x, y, vx, vy, speed, x < X_CENTER - p["own_side_margin"],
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
        return self.state == "home" or self.skill_done or self.steps_in_state >= self.p["min_dwell_steps"]

    def keep_current(self) -> bool:
        """Hysteresis: the current state's own guard (relaxed) still holds and its skill is not done."""
        if self.skill_done or self.state == "home":
            return False
        return bool(getattr(self, f"want_{self.state}")())

    def fault_imminent(self) -> bool:
        f = self.f
        return bool(f is not None and f.own_side and f.side_timer >= self.p["fault_time"])

    def want_defend(self) -> bool:
        f, p = self.f, self.p
        if self.only_tactic not in (None, "defend"):
            return False
        r = self._relax("defend")
        if f is None or f.cross_t is None:
            return False
        return (f.vx < -(p["defend_min_speed"] - r * p["speed_hysteresis"])
                and f.cross_t >= p["defend_min_time"] * (1 - r)
                and abs(f.cross_y) <= p["defend_width"] + r * p["zone_hysteresis"])

    def want_counter_attack(self) -> bool:
        f, p = self.f, self.p
        if self.only_tactic not in (None, "counter_attack"):
            return False
        r = self._relax("counter_attack")
        if f is None or f.cross_t is None:
            return False
        h = r * p["speed_hysteresis"]
        return (p["counter_min_speed"] - h <= f.speed <= p["counter_max_speed"] + h and f.vx < 0
                and f.cross_t >= p["counter_min_time"] * (1 - r)
                and abs(f.cross_y) <= p["counter_width"] + r * p["zone_hysteresis"])

    def _in_hit_zone(self, relax: float, at_rest: bool = False) -> bool:
        f, p = self.f, self.p
        z = relax * p["zone_hysteresis"]
        x, y = (f.rest_x, f.rest_y) if at_rest else (f.x, f.y)
        return p["hit_x_min"] - z <= x <= p["hit_x_max"] + z and abs(y) <= p["hit_y_max"] + z

    def want_hit(self) -> bool:
        f, p = self.f, self.p
        if self.only_tactic not in (None, "hit"):
            return False
        if f is None or not f.own_side:
            return False
        r = self._relax("hit")
        return f.speed < p["hit_max_speed"] + r * p["speed_hysteresis"] and self._in_hit_zone(r)

    def want_prepare(self) -> bool:
        f, p = self.f, self.p
        if self.only_tactic not in (None, "prepare"):
            return False
        if f is None or not f.own_side:
            return False
        r = self._relax("prepare")
        # leaving prepare needs the puck clearly inside the hit zone (the zone shrinks by the hysteresis)
        return (f.speed < p["prepare_max_speed"] + r * p["speed_hysteresis"] and not self._in_hit_zone(-r)
                and not self._in_hit_zone(-r, at_rest=True))


def _transitions_table(params: dict[str, Any] | None = None) -> list[tuple[str, str, str]]:
    p = validate_strategy_params(params or {})
    rows: list[tuple[str, str, str]] = []
    for dest in ("hit", "prepare"):
        cond = f"fault_imminent (side_timer >= {p['fault_time']} s) and want_{dest}"
        rows.append(("* (not " + dest + ")", dest, cond))
    for dest in ("defend", "hit", "counter_attack", "prepare"):
        rows.append(("* (not " + dest + ")", dest, f"may_leave and want_{dest} and not keep_current"))
    rows.append(("* (not home)", "home", "may_leave and not keep_current"))
    return rows


def describe(params: dict[str, Any] | None = None) -> str:
    """The machine as text: states, transitions in priority order, guards with this version's thresholds."""
    p = validate_strategy_params(params or {})
    lines = ["states: " + ", ".join(STATES) + " (initial: home)", "",
             "transitions (trigger 'tick' every control step, first match wins):"]
    for i, (src, dst, cond) in enumerate(_transitions_table(params), 1):
        lines.append(f"  {i}. {src} -> {dst}: {cond}")
    lines += ["", "guards:"]
    for state in ("defend", "counter_attack", "hit", "prepare", "home"):
        lines.append(f"  want_{state}: {GUARD_TEXT[state]}")
    lines.append(f"  may_leave: skill done, or >= min_dwell_steps ({p['min_dwell_steps']}) steps in the state, "
                 "and the skill is not mid-stroke")
    lines.append("  keep_current: the current state's guard with relaxed thresholds (speed_hysteresis "
                 f"{p['speed_hysteresis']}, zone_hysteresis {p['zone_hysteresis']}) and its skill not done")
    lines.append(f"  {FAULT_TEXT}")
    lines += ["", "thresholds:"]
    lines += [f"  {k}: {p[k]}" for k in DEFAULTS]
    return "\n".join(lines)


def mermaid(params: dict[str, Any] | None = None) -> str:
    """A Mermaid ``stateDiagram-v2`` of the machine (guards abbreviated; see :func:`describe`)."""
    p = validate_strategy_params(params or {})
    lines = ["stateDiagram-v2", "    [*] --> home"]
    labels = {
        "defend": f"vx < -{p['defend_min_speed']}, crosses x={p['defend_line_x']} at abs(y) <= {p['defend_width']}",
        "counter_attack": (f"{p['counter_min_speed']} <= speed <= {p['counter_max_speed']}, "
                           f"t >= {p['counter_min_time']}"),
        "hit": f"own side, speed < {p['hit_max_speed']}, in hit zone",
        "prepare": f"own side, speed < {p['prepare_max_speed']}, at a rim, not rolling into the hit zone",
    }
    for src in STATES:
        for dst in ("defend", "counter_attack", "hit", "prepare"):
            if src != dst:
                lines.append(f"    {src} --> {dst}: {labels[dst]}")
        if src != "home":
            lines.append(f"    {src} --> home: nothing to play (after dwell / stroke)")
    lines.append(f"    note right of home: fault rule at {p['fault_time']} s forces hit / prepare")
    return "\n".join(lines)
