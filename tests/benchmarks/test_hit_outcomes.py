"""benchmarks/hit_outcomes.py: the shot-speed quantiles on exact inputs, and its episodes counted as
``airhockey evaluate`` counts them (outcomes, penalty points) for a version and for a ``module:function`` agent."""

from __future__ import annotations

import pytest

from arena.tasks.evaluation import evaluate
from benchmarks.hit_outcomes import (
    FAST_SHOT_SPEED,
    classify,
    penalty_points,
    shot_speed_quantiles,
    step_time_quantiles,
)


def test_quantiles_of_known_speeds() -> None:
    # 0, 1, ..., 10 m/s: numpy's linear percentiles land on the integers; 2 ... 10 are at or above 1.5
    q = shot_speed_quantiles([float(v) for v in range(11)])
    assert q == {"shots": 11, "p10": 1.0, "median": 5.0, "p90": 9.0, "max": 10.0, "fast": FAST_SHOT_SPEED,
                 "fast_share": 9 / 11}
    # the bar counts a shot at exactly the bar's speed
    assert shot_speed_quantiles([1.5, 1.0], fast=1.5)["fast_share"] == 0.5


def test_step_time_quantiles_in_ms() -> None:
    q = step_time_quantiles([0.001 * v for v in range(101)])  # 0 ... 100 ms
    assert q == {"p50": pytest.approx(50.0), "p99": pytest.approx(99.0), "max": pytest.approx(100.0)}
    assert all(v != v for v in step_time_quantiles([]).values())  # nan without steps


def test_quantiles_without_shots() -> None:
    q = shot_speed_quantiles([])
    assert q["shots"] == 0 and q["median"] is None and q["max"] is None and q["fast_share"] is None


def test_classify_counts_as_evaluate() -> None:
    """The same 3 seeded episodes of the baseline: the outcomes and penalty points classify measures are the
    evaluation's, and every episode with a contact has one shot speed and one on-target verdict."""
    run = classify("agent.hierarchical:build_agent", 3, 0, "ideal", {}, agent_spec="baseline")
    report = evaluate("agent.hierarchical:build_agent", "hit", episodes=3, seed=0, progress=False)
    assert {k: v for k, v in report["outcomes"].items() if v} == dict(run.outcomes)
    assert run.episodes == 3
    # computation-time points depend on this machine's timing, the constraint kinds do not
    ours = {k: v for k, v in penalty_points(run.penalties).items() if k not in ("computation_time", "total")}
    theirs = {k: v for k, v in report["penalty_points"].items() if k not in ("computation_time", "total")}
    assert ours == theirs
    contacts = 3 - run.outcomes.get("no_contact", 0)
    assert len(run.speeds) == len(run.on_target) == contacts > 0
    assert all(v > 0.0 for v in run.speeds)


def test_classify_plays_a_module_function_agent() -> None:
    """A reference-style agent (here the one that holds its pose) never touches the puck: no shots."""
    run = classify("unused:factory", 1, 0, "ideal", {}, agent_spec="arena.agents:hold_agent")
    assert dict(run.outcomes) == {"no_contact": 1}
    assert run.speeds == [] and run.strike_speeds == [] and run.on_target_share is None
    assert shot_speed_quantiles(run.speeds)["median"] is None


def test_classify_refuses_an_unknown_version() -> None:
    with pytest.raises(ValueError, match="unknown agent version"):
        classify("agent.hierarchical:build_agent", 1, 0, "ideal", {}, agent_spec="no-such-version")


def test_workers_play_the_same_episodes() -> None:
    """Four episodes of the striker in two spawned workers (two ranges of two): the same outcomes, shots and strikes
    as in one process, in episode order (every episode starts from the agent's reset)."""
    one = classify("agent.hierarchical:build_agent", 4, 0, "ideal", {}, agent_spec="striker")
    two = classify("agent.hierarchical:build_agent", 4, 0, "ideal", {}, agent_spec="striker", workers=2)
    assert dict(two.outcomes) == dict(one.outcomes) and two.episodes == 4
    assert two.speeds == one.speeds and two.on_target == one.on_target and two.mallet_speeds == one.mallet_speeds
    assert two.strikes == one.strikes and two.strike_outcomes == one.strike_outcomes
    # the hit skill's strokes are a part of the first contacts, the same in both
    assert one.strike_speeds and two.strike_speeds == one.strike_speeds
    assert set(one.strike_speeds) <= set(one.speeds)
    # each first-strike group's outcomes add up to its strikes, and its "scored" to the scored count
    assert one.strikes
    for group, (struck, scored) in one.strikes.items():
        assert sum(one.strike_outcomes[group].values()) == struck and one.strike_outcomes[group]["scored"] == scored
    assert two.penalties.episodes == 4 and len(two.step_seconds) == len(one.step_seconds)
    with pytest.raises(ValueError, match="workers"):
        classify("agent.hierarchical:build_agent", 4, 0, "ideal", {}, agent_spec="striker", workers=0)
