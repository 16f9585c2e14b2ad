"""How evaluation episodes end (arena.tasks.evaluation.episode_outcome) on scripted endings, and the outcome counts
of real evaluations (docs/tasks.md, "Evaluation outcomes")."""

import pytest

from arena.tasks.evaluation import OUTCOMES, EpisodeEnd, episode_outcome, evaluate


def _end(x: float, y: float = 0.0, vx: float = 0.0, vy: float = 0.0, **flags: bool) -> EpisodeEnd:
    return EpisodeEnd(success=flags.pop("success", False), position=(x, y), velocity=(vx, vy),
                      truncated=flags.pop("truncated", False), **flags)


@pytest.mark.parametrize("end, expected", [
    (_end(0.98, success=True, contact=True), "scored"),
    (_end(0.5, vx=-0.3), "no_contact"),
    (_end(-0.98, vx=-1.0), "no_contact"),  # rolled into our goal untouched
    (_end(0.7, vx=-0.5, contact=True, opponent_touch_after_contact=True, far_end_miss=True), "blocked"),
    (_end(0.9, 0.3, vx=-0.5, contact=True, far_end_miss=True), "wide"),
    (_end(0.3, vx=0.05, contact=True, truncated=True), "timed_out"),
    (_end(-0.98, vx=-1.0, contact=True), "other"),  # our own goal after our hit
])
def test_hit_outcomes(end, expected):
    assert episode_outcome("hit", end) == expected


@pytest.mark.parametrize("end, expected", [
    (_end(-0.5, vx=0.02, success=True, contact=True), "stopped"),
    (_end(-0.98, 0.05, vx=-1.0, contact=True), "conceded"),
    (_end(0.05, vx=0.8, contact=True), "returned"),
    (_end(-0.1, vx=0.05), "stopped_outside_zone"),  # slowed on the wrong side of x = -0.2
    (_end(-0.9, 0.3, vx=-0.05), "stopped_outside_zone"),
    (_end(-0.5, 0.2, vx=0.4, truncated=True), "still_moving"),
    (_end(-0.5, 0.56, vy=2.0), "other"),  # over the side rim
])
def test_defend_outcomes(end, expected):
    assert episode_outcome("defend", end) == expected


@pytest.mark.parametrize("end, expected", [
    (_end(-0.5, 0.1, success=True), "placed"),
    (_end(0.01, 0.4, vx=0.3), "crossed_centre_line"),
    (_end(-0.1, 0.005, vx=0.05), "left_zone"),
    (_end(-0.5, 0.45), "left_zone"),  # |y| beyond 0.39105
    (_end(-0.5, 0.0, vx=0.2), "still_moving"),
    (_end(-0.5, 0.2, vx=0.3, truncated=True), "still_moving"),
])
def test_prepare_outcomes(end, expected):
    assert episode_outcome("prepare", end) == expected


@pytest.mark.parametrize("end, expected", [
    (_end(0.98, success=True, contact=True), "scored"),
    (_end(-0.98, vx=-1.0), "conceded"),
    (_end(-0.98, vx=-1.0, contact=True), "conceded"),
    (_end(-0.4, vx=-0.1, truncated=True), "no_contact"),
    (_end(0.8, vx=-0.3, contact=True, opponent_touch_after_contact=True), "blocked"),
    (_end(0.97, 0.3, vx=1.0, contact=True, far_end_miss=True), "wide"),
    (_end(0.2, vx=0.1, contact=True, truncated=True), "timed_out"),
    (_end(0.5, 0.56, vy=1.0, contact=True), "other"),
])
def test_counter_attack_outcomes(end, expected):
    assert episode_outcome("counter_attack", end) == expected


def test_every_outcome_is_reachable_and_success_is_the_first():
    assert OUTCOMES["hit"][0] == "scored" and OUTCOMES["defend"][0] == "stopped"
    assert OUTCOMES["prepare"][0] == "placed" and OUTCOMES["counter_attack"][0] == "scored"
    with pytest.raises(ValueError, match="unknown task"):
        episode_outcome("juggle", _end(0.0))


def test_a_holding_agent_never_touches_the_hit_puck():
    report = evaluate("arena.tasks.evaluation:hold_agent", "hit", episodes=3, seed=5, progress=False)
    assert report["outcomes"] == {"scored": 0, "no_contact": 3, "blocked": 0, "wide": 0, "timed_out": 0, "other": 0}


def test_the_baseline_defend_outcomes_sum_to_the_episodes_and_stopped_is_its_success():
    report = evaluate("agent.hierarchical:build_agent", "defend", episodes=6, seed=0, progress=False)
    outcomes = report["outcomes"]
    assert list(outcomes) == list(OUTCOMES["defend"]) and sum(outcomes.values()) == 6
    assert outcomes["stopped"] == round(report["success_rate"] * 6)
