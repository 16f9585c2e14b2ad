"""Referee rules on scripted puck trajectories, and matches between simple in-process agents (docs/arena.md)."""

import time

import numpy as np
import pytest

from arena.match import LocalPlayer, Referee, decide_result, play_match
from arena.specs import IIWA14


def _still(x: float, y: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    return np.array([x, y, 0.0]), np.zeros(3)


def test_goal_scores_and_the_conceding_side_serves():
    ref = Referee()
    ref.serve(1, np.random.default_rng(0))
    assert ref.observe(np.array([0.98, 0.1, 0.0]), np.array([1.0, 0.0, 0.0])).kind == "goal"
    assert ref.score == [1, 0]
    event = ref.observe(np.array([-0.98, -0.12, 0.0]), np.array([-1.0, 0.0, 0.0]))
    assert (event.kind, event.side, ref.score) == ("goal", 2, [1, 1])
    assert ref.next_serve_side(event, current=2) == 1  # agent 1 conceded: it serves
    assert ref.observe(np.array([0.96, 0.3, 0.0]), np.array([1.0, 0.0, 0.0])) is None  # beside the mouth


def test_fault_after_fifteen_seconds_and_not_before():
    ref = Referee()
    ref.serve(1, np.random.default_rng(0))
    events = [ref.observe(*_still(-0.5)) for _ in range(745)]  # 14.9 s on agent 1's side
    assert all(e is None for e in events)
    events = [ref.observe(*_still(-0.5)) for _ in range(6)]  # 15.02 s
    assert events[-1] is not None and (events[-1].kind, events[-1].side) == ("fault", 1)
    assert all(e is None for e in events[:-1])
    assert ref.faults == [1, 0] and ref.next_serve_side(events[-1], current=1) == 2


def test_fault_timer_restarts_when_the_puck_changes_side():
    ref = Referee()
    ref.serve(1, np.random.default_rng(0))
    for _ in range(700):
        assert ref.observe(*_still(-0.5)) is None
    ref.observe(np.array([0.5, 0.0, 0.0]), np.array([0.5, 0.0, 0.0]))
    for _ in range(700):
        assert ref.observe(*_still(0.5)) is None


def test_no_fault_near_the_centre_line():
    ref = Referee()
    ref.serve(1, np.random.default_rng(0))
    for _ in range(800):  # |x| < 0.15 but moving in x: neither a fault nor stuck
        assert ref.observe(np.array([-0.1, 0.0, 0.0]), np.array([-0.03, 0.2, 0.0])) is None


def test_every_third_fault_gives_the_opponent_a_point():
    ref = Referee()
    kinds = []
    for _ in range(3):
        ref.serve(2, np.random.default_rng(0))
        event = None
        while event is None:
            event = ref.observe(*_still(0.6))
        kinds.append(event.kind)
    assert kinds == ["fault", "fault", "fault_point"]
    assert ref.score == [1, 0] and ref.faults == [0, 3] and ref.goals == [0, 0]


def test_stuck_puck_in_the_middle_resets_without_fault():
    ref = Referee()
    ref.serve(1, np.random.default_rng(0))
    event = ref.observe(np.array([0.1, 0.2, 0.0]), np.array([0.02, 0.5, 0.0]))
    assert event.kind == "stuck" and ref.faults == [0, 0]
    assert ref.next_serve_side(event, current=2) == 2


def test_penalty_above_135_turns_a_win_into_a_draw():
    assert decide_result([3, 1], [135.0, 0.0]) == "home"
    assert decide_result([3, 1], [135.5, 0.0]) == "draw"
    assert decide_result([0, 2], [500.0, 20.0]) == "away"
    assert decide_result([2, 2], [0.0, 0.0]) == "draw"


class HoldAgent:
    """Holds the initial pose (order 3 command)."""

    def __init__(self, delay_s: float = 0.0, fail_at: int | None = None, nan_at: int | None = None) -> None:
        self.delay_s, self.fail_at, self.nan_at = delay_s, fail_at, nan_at
        self.calls = 0
        self.resets = 0

    def reset(self) -> None:
        self.resets += 1

    def draw_action(self, obs: np.ndarray) -> np.ndarray:
        self.calls += 1
        if self.fail_at is not None and self.calls >= self.fail_at:
            raise RuntimeError("planner crashed")
        if self.delay_s:
            time.sleep(self.delay_s)
        action = np.stack([IIWA14.q0, np.full(7, 0.01)])
        if self.nan_at is not None and self.calls >= self.nan_at:
            action[0, 0] = np.nan
        return action


def test_two_holding_agents_draw_and_the_puck_gets_re_served():
    a, b = HoldAgent(), HoldAgent()
    result = play_match((LocalPlayer(a), LocalPlayer(b)), steps=1600, seed=3)
    assert result.result == "draw" and result.forfeit is None and result.steps == 1600
    kinds = [e["kind"] for e in result.events]
    assert kinds[0] == "serve" and "fault" in kinds  # the served puck rests on one side for 15 s
    assert a.resets == b.resets == kinds.count("serve")
    assert result.penalty_points == [0.0, 0.0]


def test_a_step_over_twenty_milliseconds_repeats_the_last_command_and_is_charged():
    slow = HoldAgent(delay_s=0.025)
    result = play_match((LocalPlayer(slow), LocalPlayer(HoldAgent())), steps=20, seed=0)
    assert result.overruns[0] == 19 and result.overruns[1] == 0  # the first step has no previous command
    assert result.violations[0]["computation_time"]["points"] == 2.0  # mean above 20 ms
    assert result.penalty_points[1] == 0.0
    # without the replacement the slow commands are played, and still charged
    unlimited = play_match((LocalPlayer(HoldAgent(delay_s=0.025)), LocalPlayer(HoldAgent())), steps=20, seed=0,
                           step_time_limit=None)
    assert unlimited.overruns == [0, 0] and "overrun" not in [e["kind"] for e in unlimited.events]
    assert unlimited.violations[0]["computation_time"]["points"] == 2.0


@pytest.mark.parametrize("agent, kind", [(HoldAgent(fail_at=5), "exception"), (HoldAgent(nan_at=5), "invalid")])
def test_a_failing_agent_forfeits(agent, kind):
    result = play_match((LocalPlayer(HoldAgent()), LocalPlayer(agent)), steps=100, seed=0)
    assert result.forfeit == 2 and result.result == "home" and kind in result.forfeit_reason
    assert result.score == [0, 0] and result.steps == 4


def test_match_is_reproducible_with_a_seed():
    r1 = play_match((LocalPlayer(HoldAgent()), LocalPlayer(HoldAgent())), steps=300, seed=11, record=True)
    r2 = play_match((LocalPlayer(HoldAgent()), LocalPlayer(HoldAgent())), steps=300, seed=11, record=True)
    assert r1.events == r2.events
    np.testing.assert_array_equal(r1.recording, r2.recording)


def test_both_agents_failing_in_the_same_step_is_a_draw():
    result = play_match((LocalPlayer(HoldAgent(fail_at=3)), LocalPlayer(HoldAgent(nan_at=3))), steps=50, seed=0)
    assert result.forfeit == 0 and result.result == "draw" and result.steps == 2
    assert "agent 1 exception" in result.forfeit_reason and "agent 2 invalid_action" in result.forfeit_reason
