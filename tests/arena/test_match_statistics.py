"""Match statistics on scripted sequences of puck states (no physics): the referee's own events drive the rally
ends, so each sequence is judged exactly as in a game; then one real short match (docs/tournament.md)."""

import math

import numpy as np
import pytest

from arena.match import (
    PUCK_DECAY,
    PUCK_Y_LIMIT,
    RIM_RESTITUTION_NORMAL,
    RIM_RESTITUTION_TANGENT,
    LocalPlayer,
    MatchStatistics,
    Referee,
    play_match,
    shot_on_target,
)
from arena.specs import TABLE
from tests.arena.test_match import HoldAgent

NOBODY, HOME, AWAY = (False, False), (True, False), (False, True)


class Script:
    """Feeds scripted (position, velocity, touches) steps to a real Referee and to MatchStatistics, re-serving
    after each rally end as play_match does."""

    def __init__(self) -> None:
        self.referee = Referee()
        self.stats = MatchStatistics()
        self.events: list[str] = []
        self.rng = np.random.default_rng(0)
        self.referee.serve(1, self.rng)
        self.stats.serve()

    def step(self, x: float, y: float, vx: float = 0.0, vy: float = 0.0, touches: tuple[bool, bool] = NOBODY,
             seconds: tuple[float, float] = (0.001, 0.002)) -> None:
        position, velocity = np.array([x, y, 0.0]), np.array([vx, vy, 0.0])
        event = self.referee.observe(position, velocity)
        self.stats.observe(position, velocity, touches, seconds, event)
        if event is not None:
            self.events.append(event.kind)
            self.referee.serve(1, self.rng)  # restarts the fault timer; the script places the puck itself
            self.stats.serve()

    def sides(self) -> list[dict]:
        return self.stats.summary()["sides"]


def _counts(side: dict) -> dict:
    keys = ("touches", "shots", "shots_on_target", "shots_on_target_faced", "saves", "goals_from_shots", "own_goals",
            "other_goals", "fault_points", "faults", "stuck_resets")
    return {k: side[k] for k in keys}


def _zero(**given: int) -> dict:
    counts = dict.fromkeys(("touches", "shots", "shots_on_target", "shots_on_target_faced", "saves",
                            "goals_from_shots", "own_goals", "other_goals", "fault_points", "faults",
                            "stuck_resets"), 0)
    counts.update(given)
    return counts


def test_a_shot_on_target_that_the_defender_saves():
    s = Script()
    s.step(-0.5, 0.0)
    s.step(-0.5, 0.0, touches=HOME)
    s.step(-0.45, 0.0, 2.0, 0.0, touches=HOME)  # the same touch goes on: still one
    s.step(-0.05, 0.0, 2.0, 0.0)
    s.step(0.05, 0.0, 2.0, 0.0)  # across the centre line, straight at the goal: a shot on target at 2 m/s
    s.step(0.6, 0.0, 1.9, 0.0)
    s.step(0.7, 0.0, -0.05, 0.0, touches=AWAY)  # the defender stops it: a save
    s.step(0.7, 0.0, 0.0, 0.0)
    home, away = s.sides()
    assert _counts(home) == _zero(touches=1, shots=1, shots_on_target=1)
    assert _counts(away) == _zero(touches=1, shots_on_target_faced=1, saves=1)
    assert home["shot_speeds"] == [2.0] and home["fastest_shot"] == 2.0 and home["median_shot_speed"] == 2.0
    assert s.events == []


def test_a_shot_beside_the_goal_touched_by_the_defender_is_no_save():
    s = Script()
    s.step(-0.5, 0.3)
    s.step(-0.5, 0.3, 1.0, 0.0, touches=HOME)
    s.step(0.02, 0.3, 1.0, 0.0)  # y = 0.3 straight along x: beside the mouth
    s.step(0.6, 0.3, 0.0, 0.0, touches=AWAY)
    home, away = s.sides()
    assert _counts(home) == _zero(touches=1, shots=1)
    assert _counts(away) == _zero(touches=1)


def test_a_goal_from_a_shot_and_an_own_goal():
    s = Script()
    s.step(-0.5, 0.0)
    s.step(-0.5, 0.0, 3.0, 0.0, touches=HOME)
    s.step(0.1, 0.0, 3.0, 0.0)
    s.step(0.98, 0.0, 3.0, 0.0)  # home scores from its shot
    s.step(0.5, 0.1)  # the re-serve on away's half
    s.step(0.5, 0.1, 1.0, 0.0, touches=AWAY)  # away knocks it into its own goal
    s.step(0.98, 0.1, 1.0, 0.0)
    assert s.events == ["goal", "goal"] and s.referee.score == [2, 0]
    home, away = s.sides()
    assert _counts(home) == _zero(touches=1, shots=1, shots_on_target=1, goals_from_shots=1)
    assert _counts(away) == _zero(touches=1, shots_on_target_faced=1, own_goals=1)


def test_a_puck_nobody_touched_going_in_is_an_other_goal():
    s = Script()
    s.step(-0.5, 0.0, 3.0, 0.0)
    s.step(0.5, 0.0, 3.0, 0.0)  # a crossing without a touch is no shot
    s.step(0.98, 0.0, 3.0, 0.0)
    home, away = s.sides()
    assert _counts(home) == _zero(other_goals=1) and _counts(away) == _zero()


def test_a_stuck_puck_is_reset_on_its_half_and_a_bounce_back_is_not_a_second_shot():
    s = Script()
    s.step(-0.5, 0.4)
    s.step(-0.5, 0.4, 0.5, 0.0, touches=HOME)
    s.step(0.05, 0.4, 0.5, 0.0)  # shot, wide
    s.step(-0.05, 0.4, -0.3, 0.0)  # back over the line untouched: no shot of anybody
    s.step(0.1, 0.4, 0.2, 0.0)  # over again without a new touch: no second shot
    s.step(0.1, 0.4, 0.01, 0.3)  # |x| < 0.15, |vx| < 0.025: stuck
    assert s.events == ["stuck"]
    home, away = s.sides()
    assert _counts(home) == _zero(touches=1, shots=1)
    assert _counts(away) == _zero(stuck_resets=1)


def test_faults_and_the_fault_point():
    s = Script()
    for rally in range(3):
        while len(s.events) == rally:
            s.step(-0.5, 0.0)  # a puck at rest on home's half, re-served there each time
    assert s.events == ["fault", "fault", "fault_point"]
    home, away = s.sides()
    assert _counts(home) == _zero(faults=3) and _counts(away) == _zero(fault_points=1)
    summary = s.stats.summary()
    assert summary["steps"] == 3 * 751 and home["own_half_steps"] == 3 * 751 and away["own_half_steps"] == 0


def test_possession_step_times_heatmap_and_penalties():
    s = Script()
    for _ in range(6):
        s.step(-0.5, 0.0, 0.0, 0.0, seconds=(0.001, 0.004))  # home's half, still
    for _ in range(3):
        s.step(0.5, 0.0, 0.5, 0.0, seconds=(0.003, 0.004))  # away's half, moving
    s.step(-0.5, 0.0, 0.5, 0.0, seconds=(0.002, 0.010))  # home's half, moving
    summary = s.stats.summary([{"joint_position": 3.0}, {}])
    home, away = summary["sides"]
    assert (summary["steps"], summary["moving_steps"]) == (10, 4)
    assert (home["own_half_steps"], away["own_half_steps"]) == (7, 3)
    assert home["own_half_share"] == pytest.approx(0.7) and away["own_half_share"] == pytest.approx(0.3)
    assert home["opponent_half_share_moving"] == pytest.approx(0.75)
    assert away["opponent_half_share_moving"] == pytest.approx(0.25)
    assert home["step_ms_median"] == pytest.approx(1.0) and home["step_ms_max"] == pytest.approx(3.0)
    assert away["step_ms_median"] == pytest.approx(4.0) and away["step_ms_max"] == pytest.approx(10.0)
    assert away["step_ms_p99"] == pytest.approx(4.0 + 0.91 * 6.0)  # numpy's linear interpolation at 99 %
    assert home["penalty_points_by_kind"] == {"joint_position": 3.0} and away["penalty_points_by_kind"] == {}
    heat = summary["heatmap"]
    nx, ny = heat["bins"]
    counts = np.array(heat["counts"]).reshape(ny, nx)
    # x = -0.5 is in column int((0.474 / 1.948) * 20) = 4, x = 0.5 in column 15, y = 0 in row 5
    assert counts[5, 4] == 7 and counts[5, 15] == 3 and counts.sum() == 10


@pytest.mark.parametrize("position, velocity, toward, expected", [
    ((0.0, 0.0), (2.0, 0.0), 2, True),
    ((0.0, 0.1), (2.0, 0.0), 2, True),
    ((0.0, 0.13), (2.0, 0.0), 2, False),  # the centre passes beside the mouth
    ((0.0, 0.0), (0.4, 0.0), 2, False),  # stops after 0.8 m, before the goal line at 0.974
    ((0.0, 0.0), (0.5, 0.0), 2, True),  # just reaches it: 2 x 0.5 = 1 m of slide
    ((0.0, 0.0), (-2.0, 0.0), 2, False),  # moving away from that goal
    ((0.0, 0.0), (-2.0, 0.0), 1, True),
])
def test_shot_on_target_cases(position, velocity, toward, expected):
    assert shot_on_target(position, velocity, toward) is expected


def _stepped_on_target(x: float, y: float, vx: float, vy: float, dt: float = 1e-4) -> tuple[bool, float]:
    """The same motion model integrated in small steps: (on target, |y| margin to the mouth edge at the line)."""
    bounces = 0
    while abs(vx) > 1e-4:
        x, y = x + vx * dt, y + vy * dt
        vx, vy = vx * math.exp(-PUCK_DECAY * dt), vy * math.exp(-PUCK_DECAY * dt)
        if abs(y) >= PUCK_Y_LIMIT:
            y = math.copysign(PUCK_Y_LIMIT, y)
            vx, vy = RIM_RESTITUTION_TANGENT * vx, -RIM_RESTITUTION_NORMAL * vy
            bounces += 1
            if bounces > 4:
                return False, 1.0
        if x >= TABLE.half_length:
            return abs(y) <= TABLE.goal_half_width, abs(abs(y) - TABLE.goal_half_width)
    return False, 1.0


def test_shot_on_target_agrees_with_a_stepped_model_including_bank_shots():
    rng = np.random.default_rng(0)
    compared = banked = 0
    for _ in range(150):
        y = rng.uniform(-0.45, 0.45)
        angle = rng.uniform(-1.2, 1.2)
        speed = rng.uniform(0.5, 4.0)
        vx, vy = speed * math.cos(angle), speed * math.sin(angle)
        expected, margin = _stepped_on_target(0.0, y, vx, vy)
        if margin < 0.005:
            continue  # too close to the mouth's edge for the stepped model's resolution
        compared += 1
        banked += expected and abs(y + vy / vx * TABLE.half_length) > PUCK_Y_LIMIT
        assert shot_on_target((0.0, y), (vx, vy), 2) is expected, (y, vx, vy)
    assert compared > 100 and banked > 0


def test_a_real_match_gathers_statistics_for_both_sides():
    result = play_match((LocalPlayer(HoldAgent()), LocalPlayer(HoldAgent())), steps=800, seed=3)
    stats = result.statistics
    home, away = stats["sides"]
    assert stats["steps"] == 800 and sum(stats["heatmap"]["counts"]) == 800
    assert home["own_half_steps"] + away["own_half_steps"] == 800
    faults = [sum(1 for e in result.events if e["kind"] in ("fault", "fault_point") and e["side"] == side)
              for side in (1, 2)]
    assert [home["faults"], away["faults"]] == result.faults == faults and sum(faults) == 1  # 15 s at rest
    assert home["touches"] == away["touches"] == 0  # holding arms never reach the served puck
    assert len(set(home)) == len(home) and 0.0 < home["step_ms_median"] <= home["step_ms_max"]
