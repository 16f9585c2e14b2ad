"""The counter-attack skill's block-and-shoot mode (the seed's counter-attack): it blocks an incoming puck with the
defend skill, then shoots it with the hit skill at once, in the counter-attack task (which plays home +
counter-attack); and the agent hands it the version's own defend and hit params."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from agent import hierarchical
from agent.versions import build_agent, load_version_file
from arena.tasks.evaluation import TASK_NAMES, draw_initial_states
from control.params import ParamError
from policies.counter_attack import CounterAttackParams

COUNTER_SCRIPT = "curricula/configs/versions/counter-script.yaml"


def _phases(episode: int) -> tuple[bool, list[str], float]:
    """Plays episode ``episode`` of the counter-attack task's seed-0 states with counter-script: whether it
    succeeded, the sequence of (state/phase) tags, and the slowest puck speed seen while blocking."""
    env = gym.make(TASK_NAMES["counter_attack"], robot="iiwa14", observation="challenge").unwrapped
    agent = build_agent(load_version_file(COUNTER_SCRIPT), env.env_info())
    state = draw_initial_states("counter_attack", "iiwa14", episode + 1, 0)[episode]
    env.reset(seed=episode, options={"initial_state": state})
    obs, tags, slowest = env.last_raw_observation, [], np.inf
    skill = agent.skills["counter_attack"]
    while True:
        action = agent.draw_action(obs.copy())
        tag = agent.strategy.state + ("/" + skill.phase if agent.strategy.state == "counter_attack" else "")
        if not tags or tags[-1] != tag:
            tags.append(tag)
        if tag == "counter_attack/block" and skill.block.contact:
            slowest = min(slowest, float(np.linalg.norm(agent.filter.state()[1])))
        _, _, terminated, truncated, info = env.step(np.asarray(action, dtype=float).reshape(-1))
        obs = env.last_raw_observation
        if terminated or truncated:
            env.close()
            return bool(info["success"]), tags, slowest


def test_block_and_shoot_blocks_the_puck_then_scores():
    success, tags, slowest = _phases(0)
    assert tags[:3] == ["home", "counter_attack/block", "counter_attack/shoot"]
    # the task serves the puck at 1-3 m/s; the block took the speed out (the filter's estimate lags the catch by a
    # step or two: DefendParams.done_speed is 0.15) before the shot
    assert slowest < 0.2
    assert success


def test_the_counter_attack_task_plays_only_the_counter_attack_state():
    env_info = {"env_name": "7dof-counter-attack", "robot": {"n_joints": 7}, "joint_pos_ids": list(range(6, 13)),
                "joint_vel_ids": list(range(13, 20)), "opponent_ee_ids": []}
    assert hierarchical.build_agent(env_info).strategy.only_tactic == "counter_attack"


def test_block_and_shoot_uses_the_versions_defend_and_hit_params():
    env_info = {"env_name": "tournament", "robot": {"n_joints": 7}, "joint_pos_ids": list(range(6, 13)),
                "joint_vel_ids": list(range(13, 20)), "opponent_ee_ids": list(range(20, 23))}
    agent = hierarchical.build_agent(env_info, skills={"defend": {"line_x": 0.9}, "hit": {"hit_speed": 1.1},
                                                       "counter_attack": {"mode": "block_and_shoot"}})
    counter = agent.skills["counter_attack"]
    assert counter.block.p.line_x == 0.9 and counter.shoot.p.hit_speed == 1.1
    # its own instances: the defend state's skill is another object
    assert counter.block is not agent.skills["defend"]


def test_an_unknown_counter_attack_mode_is_refused():
    with pytest.raises(ParamError, match="mode"):
        CounterAttackParams(mode="lob")
