"""Episode ends and success tests (docs/tasks.md) on crafted puck trajectories, robot holding q0."""

from __future__ import annotations

import numpy as np
import pytest

from .helpers import make, run_from

# The held mallet sits at world (-0.86, 0); crafted paths keep clear of it unless they test a hit.


def last(records):
    return records[-1]


def test_defend_success_when_puck_stops_in_zone():
    env = make("AirHockey/Defend-v0")
    rec = run_from(env, (-0.5, 0.3), (0.05, 0.0, 0.0))
    _, r, term, trunc, info = last(rec)
    assert term and not trunc and len(rec) == 1  # |v| < 0.1 ends at once
    assert info["success"] and info["reward_features"]["defend_stop"] == 2000.0


@pytest.mark.parametrize("position,velocity", [((-0.1, 0.3), (-0.05, 0.0, 0.0)),   # stopped, but x > -0.2
                                               ((-0.85, 0.4), (0.0, 0.05, 0.0)),   # stopped, but x <= -0.8
                                               ((0.05, 0.0), (1.0, 0.0, 0.0))])    # back over the centre line
def test_defend_failures(position, velocity):
    env = make("AirHockey/Defend-v0")
    rec = run_from(env, position, velocity)
    _, _, term, _, info = last(rec)
    assert term and not info["success"]
    assert len(rec) == 1


def test_defend_goal_conceded_ends_with_penalty():
    env = make("AirHockey/Defend-v0")
    rec = run_from(env, (-0.95, 0.05), (-2.0, 0.0, 0.0))
    _, _, term, _, info = last(rec)
    puck, _ = env.world.puck_state()
    assert term and puck[0] < -0.974 and not info["success"]
    assert info["reward_features"]["defend_conceded"] == -2000.0
    assert env.hit_step is None


def test_defend_horizon_truncates():
    env = make("AirHockey/Defend-v0", horizon=5)
    rec = run_from(env, (0.5, 0.3), (-0.5, 0.0, 0.0))
    _, _, term, trunc, info = last(rec)
    assert len(rec) == 5 and trunc and not term and not info["success"]


@pytest.mark.parametrize("robot", ["iiwa14", "planar3"])
def test_hit_goal_is_success(robot):
    env = make("AirHockey/Hit-v0", robot=robot)
    rec = run_from(env, (0.93, 0.09), (2.0, 0.0, 0.0))  # clear of the iiwa opponent at (0.86, 0)
    _, _, term, _, info = last(rec)
    assert term and info["success"] and info["reward_features"]["goal"] == 2000.0


def test_hit_ends_when_puck_comes_back():
    env = make("AirHockey/Hit-v0", robot="planar3")
    rec = run_from(env, (0.1, 0.2), (-0.5, 0.0, 0.0))
    _, _, term, _, info = last(rec)
    assert term and len(rec) == 1 and not info["success"]


def test_hit_rim_bounce_is_not_success():
    env = make("AirHockey/Hit-v0", robot="planar3")
    rec = run_from(env, (0.85, 0.3), (2.0, 0.0, 0.0))
    _, _, term, _, info = last(rec)
    assert term and not info["success"]  # bounced off the end rim, came back: x > 0, vx < 0


def test_leaving_table_ends():
    env = make("AirHockey/Prepare-v0")
    env.reset(seed=0)
    env.world.set_puck((0.5, 0.6), (0.0, 0.0, 0.0))  # off the table in y
    _, _, term, _, info = env.step(np.concatenate([env.robot_spec.q0, np.zeros(7)]).astype(np.float32))
    assert term and not info["success"]


@pytest.mark.parametrize("position,success", [((-0.5, 0.2), True), ((-0.5, 0.45), False), ((-0.1, 0.2), False),
                                              ((-0.9, 0.2), False)])
def test_prepare_success_at_truncation(position, success):
    env = make("AirHockey/Prepare-v0", horizon=3)
    rec = run_from(env, position, (0.0, 0.0, 0.0))
    _, _, term, trunc, info = last(rec)
    assert trunc and not term and info["success"] is success


# |y| < 0.01 ends the episode; the success test still applies to that last step (it passes in the hit zone)
@pytest.mark.parametrize("position,velocity,success", [((-0.5, 0.005), (0.0, 0.0, 0.0), True),
                                                       ((-0.1, 0.005), (0.0, 0.0, 0.0), False),
                                                       ((0.05, 0.3), (0.5, 0.0, 0.0), False)])
def test_prepare_ends(position, velocity, success):
    env = make("AirHockey/Prepare-v0")
    rec = run_from(env, position, velocity)
    assert last(rec)[2] and len(rec) == 1 and last(rec)[4]["success"] is success


def _counter(teleport):
    """Puck shot into the held mallet (a hit), then teleported to a crafted state."""
    env = make("AirHockey/CounterAttack-v0")
    rec = run_from(env, (-0.6, 0.0), (-2.0, 0.0, 0.0), teleport_at=12, teleport=teleport)
    return env, rec


def test_counter_attack_goal_after_hit_is_success():
    env, rec = _counter(((0.85, 0.0), (2.0, 0.0, 0.0)))
    hits = [k for k, r in enumerate(rec) if r[4]["hit"]]
    assert len(hits) == 1 and hits[0] < 12 and env.hit_step == hits[0] + 1
    _, _, term, _, info = last(rec)
    assert term and info["success"] and info["reward_features"]["counter_goal"] == 2000.0


def test_counter_attack_far_rim_miss_ends():
    env, rec = _counter(((0.85, 0.3), (2.0, 0.0, 0.0)))
    _, _, term, _, info = last(rec)
    assert term and not info["success"]
    p = env._far_end_miss
    puck, _ = env.world.puck_state()
    assert p is not None and p[0] == 0.974 and p[1] == pytest.approx(puck[1])
    # Eq. 5.6: -100 * distance from the rim point to the goal centre (0.974, 0)
    assert info["reward_features"]["counter_miss"] == pytest.approx(-100.0 * abs(puck[1]))
    assert info["reward_features"]["counter_miss"] == pytest.approx(-30.0, abs=1.0)


def test_counter_attack_goal_without_hit_is_no_success():
    env = make("AirHockey/CounterAttack-v0")
    rec = run_from(env, (0.85, 0.0), (2.0, 0.0, 0.0))
    _, _, term, _, info = last(rec)
    assert term and not info["success"] and info["reward_features"]["counter_goal"] == 0.0


def test_counter_attack_conceded():
    env = make("AirHockey/CounterAttack-v0")
    rec = run_from(env, (-0.95, 0.05), (-2.0, 0.0, 0.0))
    _, _, term, _, info = last(rec)
    assert term and not info["success"] and info["reward_features"]["counter_conceded"] == -100.0


def test_fast_contact_check_matches_world():
    env = make("AirHockey/Defend-v0")
    env.reset(seed=0)
    env.world.set_puck((-0.6, 0.02), (-2.0, 0.0, 0.0))
    seen = []
    for _ in range(25):
        env.step(np.concatenate([env.robot_spec.q0, np.zeros(7)]).astype(np.float32))
        assert env.mallet_contact() == env.world.puck_mallet_contact(1)
        seen.append(env.mallet_contact())
    assert any(seen)
