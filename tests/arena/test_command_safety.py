"""Wild commands: validated, the torque kept finite before MuJoCo, physics warnings in the game's log, never printed."""

import numpy as np
import pytest

from arena.control import JointController, command_torque_bound
from arena.match import LocalPlayer, play_match
from arena.specs import IIWA14
from arena.world import AirHockeyWorld, InvalidAction

WILD = 1e6  # rad: what a broken participant sent in a tournament


class WildAgent:
    """Commands every joint to 1e6 rad."""

    def reset(self) -> None:
        pass

    def draw_action(self, obs: np.ndarray) -> np.ndarray:
        return np.stack([np.full(7, WILD), np.zeros(7)])


class HoldAgent:
    def reset(self) -> None:
        pass

    def draw_action(self, obs: np.ndarray) -> np.ndarray:
        return np.stack([IIWA14.q0, np.zeros(7)])


def test_wild_match_runs_silently_and_is_charged(tmp_path, monkeypatch, capfd):
    monkeypatch.chdir(tmp_path)
    result = play_match((LocalPlayer(WildAgent()), LocalPlayer(HoldAgent())), steps=150, seed=0)
    out, err = capfd.readouterr()
    assert (out, err) == ("", "")
    assert list(tmp_path.iterdir()) == []  # no MUJOCO_LOG.TXT
    assert result.forfeit is None and result.steps == 150
    assert not [e for e in result.events if e["kind"] == "physics_warning"]
    # the arm is driven into its limits: joint position, EE and link constraints (2 + 3 + 3) plus joint velocity
    assert result.penalty_points == [9.0, 0.0]
    assert {k for k, v in result.violations[0].items() if v["points"] > 0} == {"joint_pos", "joint_vel", "ee", "link"}


@pytest.mark.parametrize("mode", ["fast", "exact"])
def test_wild_command_saturates_the_torque_without_a_warning(mode):
    world = AirHockeyWorld("iiwa14", 1, controller_mode=mode)
    world.step([np.stack([np.full(7, WILD), np.zeros(7)])])
    assert world.take_physics_warnings() == ([], 0)
    torque = world.data.qfrc_actuator[world.robots[0].dof_idx]
    # every joint pushed at its torque limit (the reference clips the same huge torque to the same limit)
    np.testing.assert_allclose(np.abs(torque), IIWA14.torque_limit)


def test_the_clamp_only_touches_parts_beyond_the_bound():
    controller = JointController(IIWA14)
    controller.reset(IIWA14.q0)
    bound = command_torque_bound(IIWA14)
    wild = controller.plan(np.stack([np.full(7, WILD), np.zeros(7)]), IIWA14.q0, np.zeros(7))
    # 1e6 rad in 20 ms needs ~1e10 N m of feed-forward (accelerating, then braking): clamped at the bound
    np.testing.assert_array_equal(np.abs(wild[[0, -1]]), np.broadcast_to(bound, (2, 7)))
    controller.reset(IIWA14.q0)
    hold = controller.plan(np.stack([IIWA14.q0, np.zeros(7)]), IIWA14.q0, np.zeros(7))
    np.testing.assert_allclose(hold, np.broadcast_to(IIWA14.kp * IIWA14.q0, hold.shape), atol=1e-9)


def test_the_bound_exceeds_every_reachable_state_term():
    bound = command_torque_bound(IIWA14)
    q_lim = IIWA14.joint_pos_limit[1]
    state_term = IIWA14.kp * q_lim + IIWA14.kd * 10 * IIWA14.joint_vel_limit[1]
    assert (bound - state_term > IIWA14.torque_limit).all()


@pytest.mark.parametrize("value, message", [(1e10, "beyond"), (np.inf, "NaN or infinite"), (np.nan, "NaN")])
def test_unusable_values_are_rejected_before_the_physics(value, message):
    world = AirHockeyWorld("iiwa14", 1)
    before = world.data.qpos.copy()
    bad = world.hold_command(1)
    bad[1, 2] = value
    with pytest.raises(InvalidAction, match=message):
        world.step([bad])
    np.testing.assert_array_equal(world.data.qpos, before)


def test_physics_warnings_go_to_the_world_log_not_the_terminal(tmp_path, monkeypatch, capfd):
    monkeypatch.chdir(tmp_path)
    world = AirHockeyWorld("iiwa14", 1)
    world.data.qvel[world.puck_dof[0]] = 1e12  # an unstable state: MuJoCo warns and resets the data
    world.hold()
    warnings, dropped = world.take_physics_warnings()
    assert dropped == 0 and [step for step, _ in warnings] == [1]
    assert "Nan, Inf or huge value in QVEL" in warnings[0][1]
    assert world.take_physics_warnings() == ([], 0)
    assert capfd.readouterr() == ("", "")
    assert list(tmp_path.iterdir()) == []
