"""The hierarchical agent: params validation, version files, the challenge interface, and its play against the
statue checked by properties over several seeded matches (it scores, is charged no constraint points, never faults,
does not flap between states faster than its dwell time).

The exact state trace of one recorded game is an opt-in check (``pytest --golden`` or ``-m golden``): any change of
the agent's numerics changes it. A missing golden file fails; ``AIRHOCKEY_UPDATE_GOLDEN=1 .venv/bin/pytest --golden
tests/agent/test_hierarchical.py`` rewrites it on purpose (and fails once, so the new file is reviewed).
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from agent.hierarchical import HierarchicalAgent, build_agent, validate_params
from agent.simple import HoldAgent
from agent.strategy import STATES
from agent.versions import build_agent as build_version
from agent.versions import registered_versions
from arena.match import FAULT_TIME_S, LocalPlayer, MatchResult, play_match
from arena.world import AirHockeyWorld

GOLDEN = Path(__file__).with_name("golden_trace.json")
GOLDEN_SEED, GOLDEN_STEPS = 3, 1500
#: the statue matches of the property checks: 40 s of game each (~2 s of CPU), long enough for several serves
STATUE_SEEDS = (0, 1, 2)
STATUE_STEPS = 2000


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


def test_baseline_version_is_the_defaults():
    params = validate_params(registered_versions()["baseline"].params)
    assert params == validate_params({})
    assert params.only_tactic == "auto" and dict(params.learned) == {}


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
    aggressive = validate_params(versions["aggressive"].params)
    baseline = validate_params(versions["baseline"].params)
    assert aggressive.strategy != baseline.strategy
    assert (aggressive.strategy.min_dwell_steps, baseline.strategy.min_dwell_steps) == (6, 10)


class _Recorder(LocalPlayer):
    """Keeps the agent's state at every step across the match's serves (each serve resets the agent)."""

    def __init__(self, agent: HierarchicalAgent) -> None:
        super().__init__(agent)
        self.states: list[str] = []
        #: the step index of every serve (where the agent's strategy restarts at home)
        self.serves: list[int] = []

    def reset(self) -> None:
        super().reset()
        self.serves.append(len(self.states))

    def act(self, observation):
        out = super().act(observation)
        self.states.append(self.agent.trace[-1])
        return out


@dataclass
class _Visit:
    state: str
    steps: int
    #: whether the strategy left the state itself (not cut short by a serve or by the end of the match)
    left: bool


def _visits(states: list[str], serves: list[int]) -> list[_Visit]:
    """The runs of one state, split at the serves."""
    cuts = set(serves) | {len(states)}
    visits: list[_Visit] = []
    for i, state in enumerate(states):
        if visits and i not in cuts and visits[-1].state == state:
            visits[-1].steps += 1
        else:
            if visits:
                visits[-1].left = i not in cuts
            visits.append(_Visit(state, 1, False))
    return visits


@dataclass
class _StatueMatch:
    seed: int
    result: MatchResult
    visits: list[_Visit]
    #: the agent's own strategy config: steps a state is held before it may be left, and the fault rule's time
    min_dwell_steps: int
    fault_time: float


def _play_the_statue(env_info: dict, seed: int) -> _StatueMatch:
    """The baseline (agent 1) against the statue, in this process."""
    agent = build_agent(env_info)
    player = _Recorder(agent)
    # without the 20 ms replacement: on a loaded machine it would change the play this test checks
    result = play_match((player, LocalPlayer(HoldAgent(env_info))), steps=STATUE_STEPS, seed=seed,
                        step_time_limit=None)
    assert result.forfeit is None, result.forfeit_reason
    assert set(player.states) <= set(STATES)
    strategy = agent.params.strategy  # the dwell and fault times of this agent's own config
    return _StatueMatch(seed, result, _visits(player.states, player.serves), strategy.min_dwell_steps,
                        strategy.fault_time)


def test_baseline_against_the_statue(env_info):
    """One test for the four properties, so that the matches are played once (also with pytest -n)."""
    statue_matches = [_play_the_statue(env_info, seed) for seed in STATUE_SEEDS]
    goals = {m.seed: m.result.goals[0] for m in statue_matches}
    assert sum(goals.values()) > 0, f"no goal against the statue: {goals}"
    # constraint points: none (computation time may be charged on a loaded machine, so it is not part of this)
    charged = {(m.seed, kind): report["steps_violated"] for m in statue_matches
               for kind, report in m.result.violations[0].items()
               if kind != "computation_time" and report["steps_violated"]}
    assert charged == {}
    # the fault rule: the strategy plays a puck on its side before the referee's 15 s, so it never faults
    assert all(m.fault_time < FAULT_TIME_S for m in statue_matches)
    assert {m.seed: m.result.faults[0] for m in statue_matches} == dict.fromkeys(STATUE_SEEDS, 0)
    # no flapping: a state the strategy leaves by itself was held for at least its dwell time
    flapping = [(m.seed, v.state, v.steps) for m in statue_matches for v in m.visits
                if v.left and v.state != "home" and v.steps < m.min_dwell_steps]
    assert flapping == []
    assert sum(v.left and v.state != "home" for m in statue_matches for v in m.visits) > 0, "no state was left"


def _run_length(states: list[str]) -> list[list]:
    out: list[list] = []
    for s in states:
        if out and out[-1][0] == s:
            out[-1][1] += 1
        else:
            out.append([s, 1])
    return out


@pytest.mark.golden
def test_golden_trace(env_info):
    player = _Recorder(build_agent(env_info))
    result = play_match((player, LocalPlayer(HoldAgent(env_info))), steps=GOLDEN_STEPS, seed=GOLDEN_SEED)
    trace = {"seed": GOLDEN_SEED, "steps": GOLDEN_STEPS, "score": result.score, "states": _run_length(player.states)}
    if os.environ.get("AIRHOCKEY_UPDATE_GOLDEN") == "1":
        GOLDEN.write_text(json.dumps(trace, indent=0) + "\n")
        pytest.fail(f"wrote {GOLDEN.name}: review the change and commit it, then run again without "
                    "AIRHOCKEY_UPDATE_GOLDEN")
    if not GOLDEN.exists():
        pytest.fail(f"{GOLDEN} is missing; write it on purpose with AIRHOCKEY_UPDATE_GOLDEN=1")
    assert trace == json.loads(GOLDEN.read_text()), "the state sequence changed"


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
    nominal = agent.params.filter.damping
    # seed 5 draws a damping of 0.70 /s against the nominal 0.5: one free-flight block moves the estimate to 0.66
    assert truth == pytest.approx(0.6997, abs=1e-4) and nominal == 0.5
    assert agent.damping is not None and agent.damping.blocks == 1
    assert agent.filter.model.damping == agent.damping.estimate
    assert abs(agent.filter.model.damping - truth) < 0.25 * abs(nominal - truth)
    agent.reset()
    assert agent.filter.model.damping == nominal and agent.damping.blocks == 0
