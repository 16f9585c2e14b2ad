"""Regression tests of the strategy's switching rules: every transition and guard boundary, dwell, hysteresis,
finish-the-stroke and the fault timer, table-driven on puck states (robot frame)."""

from __future__ import annotations

import numpy as np
import pytest

from agent.strategy import STATES, Strategy, StrategyParams, describe, mermaid, strategy_params
from control.params import ParamError

P = StrategyParams()
EPS = 0.01


def run(start: str, pos: tuple[float, float], vel: tuple[float, float], timer: float = 0.0, steps_in: int = 100,
        done: bool = False, stroke: bool = False, params: dict | None = None) -> str:
    """The state after one decision from ``start`` (that has been active ``steps_in`` steps)."""
    s = Strategy(strategy_params(params))
    s.machine.set_state(start)
    s.steps_in_state = steps_in
    return s.update(np.array(pos), np.array(vel), timer, done, stroke)


# puck states from home (fresh decision): (position, velocity, expected state)
FROM_HOME = [
    # defend: fast approach crossing the defence line inside the width
    ((1.3, 0.0), (-(P.defend_min_speed + EPS), 0.0), "defend"),
    ((1.9, 0.0), (-2.0, 0.0), "defend"),
    # just outside the speed boundary: too slow to defend, counter window (0.3..0.5) if it reaches the line
    ((1.45, 0.0), (-(P.defend_min_speed - EPS), 0.0), "counter_attack"),
    # the same slow approach inside the hit zone: hit has priority over counter-attack
    ((1.2, 0.0), (-(P.defend_min_speed - EPS), 0.0), "hit"),
    # defend width: predicted crossing just inside / outside |y| <= defend_width (no bounce: straight path)
    ((1.9, P.defend_width - EPS), (-2.0, 0.0), "defend"),
    ((1.9, P.defend_width + EPS), (-2.0, 0.0), "home"),
    # too late to react: crossing within defend_min_time
    ((0.80 + 0.03, 0.0), (-2.0, 0.0), "home"),
    # hit: slow puck on our side inside the hit zone; boundaries of speed, x and |y|
    ((1.0, 0.0), (0.0, 0.0), "hit"),
    ((1.0, 0.0), (P.hit_max_speed - EPS, 0.0), "hit"),
    ((1.0, 0.0), (P.hit_max_speed + EPS, 0.0), "home"),
    ((P.hit_x_min + EPS, 0.0), (0.0, 0.0), "hit"),
    ((P.hit_x_max - EPS, 0.0), (0.0, 0.0), "hit"),
    ((1.0, P.hit_y_max - EPS), (0.0, 0.0), "hit"),
    # prepare: slow, outside the hit zone (rim or corner); speed boundary
    ((1.0, P.hit_y_max + EPS), (0.0, 0.0), "prepare"),
    ((P.hit_x_min - EPS, 0.2), (0.0, 0.0), "prepare"),
    ((1.0, 0.45), (P.prepare_max_speed - EPS, 0.0), "prepare"),
    ((1.0, 0.45), (P.prepare_max_speed + EPS, 0.0), "home"),
    # opponent's side: nothing to play (own side needs x < 1.51 - own_side_margin)
    ((1.51 - P.own_side_margin + EPS, 0.0), (0.0, 0.0), "home"),
    ((P.hit_x_max - EPS, 0.0), (0.0, 0.0), "hit"),
    ((2.0, 0.0), (0.5, 0.0), "home"),
    # counter-attack window: speed just inside / outside, crossing time boundary
    ((1.40, 0.0), (-0.45, 0.0), "counter_attack"),
    ((1.45, P.counter_width + 0.02), (-0.45, 0.0), "home"),
]


@pytest.mark.parametrize(("pos", "vel", "expected"), FROM_HOME)
def test_guards_from_home(pos, vel, expected):
    assert run("home", pos, vel) == expected


LONG = {"max_prediction_time": 5.0, "counter_min_speed": 0.4}


@pytest.mark.parametrize(("speed", "expected"), [(0.4 + EPS, "counter_attack"), (0.4 - EPS, "home")])
def test_counter_min_speed_boundary(speed, expected):
    assert run("home", (1.45, 0.0), (-speed, 0.0), params=LONG) == expected


@pytest.mark.parametrize(("x", "expected"), [(0.8 + 0.2, "counter_attack"), (0.8 + 0.1, "home")])
def test_counter_min_time_boundary(x, expected):
    # 0.45 m/s toward the line: crossing after ~0.46 s from 0.2 m, ~0.23 s from 0.1 m (counter_min_time 0.35);
    # the hit zone is moved away so that hit does not take priority
    params = {"hit_x_min": 1.2, "hit_x_max": 1.3}
    assert run("home", (x, 0.0), (-0.45, 0.0), params=params) == expected


# from each playing state back to home when nothing holds (after dwell, skill done)
@pytest.mark.parametrize("state", STATES[1:])
def test_back_home_when_done(state):
    assert run(state, (2.0, 0.0), (0.5, 0.0), done=True) == "home"


@pytest.mark.parametrize(("start", "pos", "vel", "expected"), [
    # a fast puck pre-empts a finished hit / prepare
    ("hit", (1.9, 0.0), (-2.0, 0.0), "defend"),
    ("prepare", (1.9, 0.0), (-2.0, 0.0), "defend"),
    # defend done, the puck is slow in the zone: hit it
    ("defend", (1.0, 0.1), (0.05, 0.0), "hit"),
    ("defend", (1.0, 0.45), (0.05, 0.0), "prepare"),
    ("counter_attack", (1.0, 0.0), (0.1, 0.0), "hit"),
    ("prepare", (1.0, 0.0), (0.0, 0.0), "hit"),
])
def test_transitions_between_skills(start, pos, vel, expected):
    assert run(start, pos, vel, done=True) == expected


def test_dwell_blocks_switching_until_min_steps():
    s = Strategy()
    assert s.update(np.array([1.0, 0.0]), np.zeros(2)) == "hit"
    nothing = (np.array([2.0, 0.0]), np.array([0.5, 0.0]))
    states = [s.update(*nothing) for _ in range(P.min_dwell_steps + 2)]
    # no switch back within the dwell time, then home
    assert states[: P.min_dwell_steps - 1] == ["hit"] * (P.min_dwell_steps - 1)
    assert states[-1] == "home"


def test_skill_done_allows_leaving_before_dwell():
    assert run("hit", (2.0, 0.0), (0.5, 0.0), steps_in=1, done=True) == "home"
    assert run("hit", (2.0, 0.0), (0.5, 0.0), steps_in=1, done=False) == "hit"


def test_finish_the_stroke():
    # mid-stroke nothing else is taken, not even defend, however long the state has lasted
    assert run("hit", (1.9, 0.0), (-2.0, 0.0), steps_in=500, stroke=True) == "hit"
    assert run("hit", (1.9, 0.0), (-2.0, 0.0), steps_in=500, stroke=False) == "defend"


@pytest.mark.parametrize(("speed", "expected"), [
    (P.hit_max_speed + P.speed_hysteresis - EPS, "hit"),
    (P.hit_max_speed + P.speed_hysteresis + EPS, "home"),
])
def test_hysteresis_keeps_hit(speed, expected):
    # moving sideways (no defence-line crossing): only the hit guard matters
    assert run("hit", (1.0, 0.0), (0.0, speed), steps_in=100) == expected


def test_hysteresis_zone_edge_does_not_chatter():
    # a puck sitting on the hit-zone |y| edge: entering prepare from home, then it stays (prepare's exit needs the
    # puck zone_hysteresis inside the zone)
    y_edge = P.hit_y_max + 0.001
    s = Strategy()
    seq = [s.update(np.array([1.0, y + y_edge]), np.zeros(2)) for y in (0.0, -0.005, 0.0, -0.005, 0.0, -0.005) * 5]
    assert seq[0] == "prepare"
    assert set(seq) == {"prepare"}


@pytest.mark.parametrize(("timer", "expected"), [
    (P.fault_time + EPS, "hit"),
    (P.fault_time - EPS, "defend"),
])
def test_fault_timer_forces_play_before_15_s(timer, expected):
    # mid-stroke in defend, before dwell: only the fault rule may take over
    assert run("defend", (1.0, 0.1), (0.05, 0.0), timer=timer, steps_in=1, stroke=True) == expected
    assert P.fault_time < 15.0


def test_fault_timer_prepare_at_the_rim():
    assert run("home", (1.0, 0.45), (0.0, 0.0), timer=P.fault_time + EPS, steps_in=0, stroke=True) == "prepare"


def test_only_tactic_restricts_the_machine():
    s = Strategy(only_tactic="defend")
    assert s.update(np.array([1.0, 0.0]), np.zeros(2)) == "home"  # would be hit
    assert s.update(np.array([1.9, 0.0]), np.array([-2.0, 0.0])) == "defend"
    with pytest.raises(ValueError, match="only_tactic"):
        Strategy(only_tactic="dance")


@pytest.mark.parametrize(("key", "value"), [
    ("nope", 1.0), ("hit_max_speed", "fast"), ("hit_max_speed", -1.0), ("min_dwell_steps", 2.5),
    ("fault_time", 15.5), ("defend_width", True),
])
def test_validation_names_the_key(key, value):
    with pytest.raises(ParamError, match=f"strategy.{key}"):
        strategy_params({key: value})


@pytest.mark.parametrize(("params", "message"), [
    ({"counter_min_speed": 0.6, "counter_max_speed": 0.5}, "counter_min_speed must be <= strategy.counter_max_speed"),
    ({"hit_x_min": 1.3, "hit_x_max": 1.3}, "hit_x_min must be < strategy.hit_x_max"),
])
def test_thresholds_that_contradict_each_other_are_refused(params, message):
    with pytest.raises(ParamError, match=message):
        StrategyParams(**params)


def test_an_int_for_a_float_threshold_becomes_a_float():
    p = strategy_params({"fault_time": 8})
    assert p.fault_time == 8.0 and isinstance(p.fault_time, float)
    assert strategy_params(None) == StrategyParams() and strategy_params(p) is p


def test_describe_and_mermaid_list_states_and_guards():
    text = describe({})
    for state in STATES:
        assert state in text
    assert "fault_time" in text and "min_dwell_steps" in text
    diagram = mermaid({"hit_max_speed": 0.7})
    assert diagram.startswith("stateDiagram-v2")
    assert "speed < 0.7" in diagram


def test_a_puck_rolling_into_the_hit_zone_is_not_prepared():
    # just outside the zone's x_min, slow, rolling in: it comes to rest inside, so the strategy stays home
    x = P.hit_x_min - 0.03
    assert run("home", (x, 0.2), (0.1, 0.0)) == "home"
    # the same puck rolling away from the zone is prepared
    assert run("home", (x, 0.2), (-0.1, 0.0)) == "prepare"
