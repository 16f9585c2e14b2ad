"""Reward stages: which features each of the seed's steps weights, per task."""

from __future__ import annotations

import pytest

from arena.tasks.tasks import CounterAttackEnv, DefendEnv
from curricula.rewards import stage_weights


def test_counter_attack_stages_add_the_conceded_goal_then_the_constraint():
    f, w = CounterAttackEnv.features, CounterAttackEnv.default_weights
    outcome = {"ee_puck_distance": 1.0, "counter_hit": 1.0, "counter_goal": 1.0, "counter_miss": 1.0}
    assert stage_weights(f, w, 1) == outcome
    assert stage_weights(f, w, 2) == {**outcome, "counter_conceded": 1.0}
    assert stage_weights(f, w, 3, constraint_weight=0.5) == {**outcome, "counter_conceded": 1.0, "constraint": 0.5}


def test_defend_stages_add_the_conceded_goal_then_the_constraint():
    f, w = DefendEnv.features, DefendEnv.default_weights
    outcome = {"ee_puck_distance": 1.0, "defend_hit": 1.0, "defend_stop": 1.0}
    assert stage_weights(f, w, 1) == outcome
    assert stage_weights(f, w, 2) == {**outcome, "defend_conceded": 1.0}
    assert stage_weights(f, w, 3) == {**outcome, "defend_conceded": 1.0, "constraint": 1.0}
    assert stage_weights(f, w, 3, constraint_weight=0.0) == {**outcome, "defend_conceded": 1.0}


@pytest.mark.parametrize("stage", [0, 4, "1"])
def test_unknown_stage_is_refused(stage):
    with pytest.raises(ValueError, match="reward stage must be one of"):
        stage_weights(DefendEnv.features, DefendEnv.default_weights, stage)


def test_negative_constraint_weight_is_refused():
    with pytest.raises(ValueError, match="constraint_weight must be >= 0"):
        stage_weights(DefendEnv.features, DefendEnv.default_weights, 3, constraint_weight=-1.0)
