"""The hierarchical agent: params validation, version files, the challenge interface, a short match smoke test
against the statue and the golden state trace of a recorded game (regenerate on purpose with
``AIRHOCKEY_UPDATE_GOLDEN=1 .venv/bin/pytest tests/agent/test_hierarchical.py``)."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest

from agent.hierarchical import HierarchicalAgent, baseline_params, build_agent, validate_params
from agent.simple import HoldAgent
from agent.strategy import STATES
from agent.versions import build_agent as build_version
from agent.versions import registered_versions
from arena.match import LocalPlayer, play_match
from arena.world import AirHockeyWorld

GOLDEN = Path(__file__).with_name("golden_trace.json")
GOLDEN_STEPS = 1500


@pytest.fixture(scope="module")
def env_info() -> dict:
    return AirHockeyWorld("iiwa14", 2, seed=0).env_info(1)


@pytest.mark.parametrize(("params", "key"), [
    ({"bogus": 1}, "bogus"),
    ({"strategy": {"hit_max_speed": "x"}}, "strategy.hit_max_speed"),
    ({"strategy": {"fault_time": 20.0}}, "strategy.fault_time"),
    ({"strategy": {"typo": 1.0}}, "strategy.typo"),
    ({"filter": {"latency_steps": 1.5}}, "filter.latency_steps"),
    ({"filter": {"position_std": -1.0}}, "filter.position_std"),
    ({"filter": {"estimate_damping": 1}}, "filter.estimate_damping"),
    ({"filter": {"estimate_latency": "yes"}}, "filter.estimate_latency"),
    ({"skills": {"hit": {"hit_speed": -1.0}}}, "skills.hit.hit_speed"),
    ({"skills": {"hit": {"bank": 1}}}, "skills.hit.bank"),
    ({"skills": {"hit": {"nope": 1.0}}}, "skills.hit.nope"),
    ({"skills": {"dance": {}}}, "skills.dance"),
    ({"learned": {"hit": {"path": "x"}}}, "learned.hit"),
    ({"only_tactic": "dance"}, "only_tactic"),
])
def test_validation_names_the_key(env_info, params, key):
    with pytest.raises(ValueError, match=key.replace(".", r"\.")):
        build_agent(env_info, **params)


def test_baseline_yaml_is_complete_and_valid():
    params = validate_params(baseline_params())
    assert params["only_tactic"] is None and params["learned"] == {}


@pytest.mark.parametrize("name", ["baseline", "aggressive"])
def test_shipped_versions_build_and_act(env_info, name):
    version = registered_versions()[name]
    agent = build_version(version, env_info)
    assert isinstance(agent, HierarchicalAgent)
    world = AirHockeyWorld("iiwa14", 2, seed=1)
    world.reset(puck_position=(-0.5, 0.1))
    agent.reset()
    for _ in range(20):
        action = agent.draw_action(world.observe(1))
        assert action.shape == (2, 7) and np.isfinite(action).all()
        world.step([action, world.hold_command(2)])


def test_versions_differ_in_strategy():
    versions = registered_versions()
    a = validate_params(versions["aggressive"].params | {})
    assert a["strategy"] != validate_params(versions["baseline"].params)["strategy"]


class _Recorder(LocalPlayer):
    """Keeps the agent's state sequence across the match's resets."""

    def __init__(self, agent: HierarchicalAgent) -> None:
        super().__init__(agent)
        self.states: list[str] = []

    def act(self, observation):
        out = super().act(observation)
        self.states.append(self.agent.trace[-1])
        return out


def _run_length(states: list[str]) -> list[list]:
    out: list[list] = []
    for s in states:
        if out and out[-1][0] == s:
            out[-1][1] += 1
        else:
            out.append([s, 1])
    return out


def test_match_smoke_and_golden_trace(env_info):
    player = _Recorder(build_agent(env_info))
    result = play_match((player, LocalPlayer(HoldAgent(env_info))), steps=GOLDEN_STEPS, seed=3)
    assert result.forfeit is None
    assert set(player.states) <= set(STATES)
    # constraint penalties stay at zero (computation time may be charged on a loaded machine)
    violated = {k: r["steps_violated"] for k, r in result.violations[0].items()
                if k != "computation_time" and r["steps_violated"]}
    assert not violated
    trace = {"seed": 3, "steps": GOLDEN_STEPS, "score": result.score, "states": _run_length(player.states)}
    if os.environ.get("AIRHOCKEY_UPDATE_GOLDEN") == "1" or not GOLDEN.exists():
        GOLDEN.write_text(json.dumps(trace, indent=0) + "\n")
    golden = json.loads(GOLDEN.read_text())
    assert trace == golden, "state sequence changed; regenerate with AIRHOCKEY_UPDATE_GOLDEN=1 if on purpose"


def test_atacom_config_as_a_mapping_of_overrides(env_info):
    agent = build_agent(env_info, atacom_config={"ee_x_upper": 1.4})
    assert agent.ctrl.cfg.ee_x_upper == 1.4
    with pytest.raises(ValueError, match="atacom_config.*ee_x_upperr"):
        build_agent(env_info, atacom_config={"ee_x_upperr": 1.4})


def test_damping_estimate_reaches_the_filter_and_resets(env_info):
    # the noisy profile draws the puck's damping per episode: the agent's filter follows the estimate
    world = AirHockeyWorld("iiwa14", 1, realism="noisy", seed=5)
    world.reset(puck_position=(-0.45, 0.1), puck_velocity=(0.35, -0.2, 0.0))
    agent = build_agent(world.env_info(1), filter={"estimate_damping": True})
    m, dof = world.model, world.puck_dof[0]
    truth = float(m.dof_damping[dof] / m.body_mass[m.dof_bodyid[dof]])
    agent.reset()
    for _ in range(60):
        world.step([agent.draw_action(world.observe(1))])
    assert agent.damping is not None and agent.damping.blocks >= 1
    assert agent.filter.model.damping == agent.damping.estimate
    assert abs(agent.filter.model.damping - truth) < abs(0.5 - truth) or abs(0.5 - truth) < 0.02
    agent.reset()
    assert agent.filter.model.damping == 0.5 and agent.damping.blocks == 0
