"""Agent version files: the registry, validation errors, sha256-checked checkpoints, the simple agents."""

import hashlib

import numpy as np
import pytest

from agent.simple import GoalGuardAgent, predict_crossing_y
from agent.versions import AgentVersionError, build_agent, load_version_file, registered_versions, resolve_participant
from arena.match import LocalPlayer, play_match
from arena.world import AirHockeyWorld


def test_shipped_versions_load_and_build():
    versions = registered_versions()
    assert {"guard", "statue"} <= set(versions)
    world = AirHockeyWorld("iiwa14", 2)
    for v in versions.values():
        agent = build_agent(v, world.env_info(1))
        agent.reset()
        assert np.asarray(agent.draw_action(world.observe(1))).shape == (2, 7)


def test_module_function_participant():
    v = resolve_participant("agent.simple:build_hold_agent")
    assert v.factory == "agent.simple:build_hold_agent" and v.params == {}


@pytest.mark.parametrize("text, message", [
    ("name: x\nfactory: a:b\nthresholds: 1\n", "unknown fields"),
    ("name: Bad Name\nfactory: a:b\n", "must match"),
    ("name: x\nfactory: nocolon\n", "module:function"),
    ("name: x\nfactory: a:b\nversion: 0\n", "positive integer"),
    ("name: x\nfactory: a:b\ninterpolation_order: 9\n", "interpolation_order"),
    ("name: x\nfactory: a:b\ncheckpoints: [{path: a.zip}]\n", "checkpoints[0]"),
    ("name: x\nfactory: a:b\nparams: [1, 2]\n", "params must be a mapping"),
    ("name: x\nfactory: [a:b\n", "malformed YAML"),
    ("- just a list\n", "must be a mapping"),
])
def test_malformed_version_files_are_clear_errors(tmp_path, text, message):
    path = tmp_path / "v.yaml"
    path.write_text(text)
    with pytest.raises(AgentVersionError, match=message.replace("[", r"\[")):
        load_version_file(path)


def test_unknown_version_names_the_shipped_ones():
    with pytest.raises(AgentVersionError, match="unknown agent version 'nosuch'; shipped: .*guard"):
        resolve_participant("nosuch")


def test_checkpoint_sha256_is_verified(tmp_path):
    ckpt = tmp_path / "policy.zip"
    ckpt.write_bytes(b"weights")
    good = hashlib.sha256(b"weights").hexdigest()
    path = tmp_path / "v.yaml"
    path.write_text(f"name: learned\nfactory: agent.simple:build_hold_agent\n"
                    f"checkpoints: [{{path: {ckpt}, sha256: {good}}}]\n")
    load_version_file(path).verify_checkpoints()
    ckpt.write_bytes(b"tampered")
    with pytest.raises(AgentVersionError, match="has sha256"):
        load_version_file(path).verify_checkpoints()
    ckpt.unlink()
    with pytest.raises(AgentVersionError, match="not found"):
        load_version_file(path).verify_checkpoints()


def test_crossing_prediction_folds_rim_bounces():
    assert predict_crossing_y(1.5, 0.0, -1.0, 0.0, 0.7) == pytest.approx(0.0)
    assert predict_crossing_y(1.5, 0.0, 1.0, 0.0, 0.7) is None
    bounce_y = 0.519 - 0.03165
    # aimed to hit the rim halfway: comes back to the centre line
    y = predict_crossing_y(1.5, 0.0, -1.0, 2 * bounce_y / 0.8, 0.7)
    assert y == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize("vy", [0.0, 0.25, -0.4])
def test_goal_guard_blocks_shots_at_its_goal(vy):
    world = AirHockeyWorld("iiwa14", 1)
    guard = GoalGuardAgent(world.env_info(1))
    world.reset(puck_position=(0.5, 0.0), puck_velocity=(-1.5, vy, 0.0))
    for _ in range(100):
        world.step([guard.draw_action(world.observe(1))])
        x, y, _ = world.puck_state()[0]
        assert not (x < -0.974 and abs(y) < 0.125), "conceded"
        assert all(v <= 0 for v in world.constraint_worst(1).values())


def test_two_guards_play_without_penalties():
    world = AirHockeyWorld("iiwa14", 2)
    players = (LocalPlayer(GoalGuardAgent(world.env_info(1))), LocalPlayer(GoalGuardAgent(world.env_info(2))))
    result = play_match(players, steps=400, seed=2)
    assert result.penalty_points == [0.0, 0.0] and result.forfeit is None
