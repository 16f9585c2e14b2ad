"""Task envs with a pool of opponents playing robot 2: the pool is drawn per episode from the env's generator
(after the initial state, so a seed gives the same states as without a pool), each agent is reset at its episode's
start and plays with robot 2's observation; a bad pool or a bad command is refused."""

from __future__ import annotations

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from arena.agents import HoldAgent
from arena.tasks.tasks import DefendEnv, HitEnv
from arena.world import InvalidAction


class CountingHold(HoldAgent):
    """Holds its pose and counts its resets and its observations (robot 2's, in its own frame)."""

    instances: list[CountingHold] = []

    def __init__(self, env_info: dict) -> None:
        super().__init__(env_info)
        self.env_info = env_info
        self.resets = 0
        self.observations: list[np.ndarray] = []
        CountingHold.instances.append(self)

    def reset(self) -> None:
        super().reset()
        self.resets += 1

    def draw_action(self, observation: np.ndarray) -> np.ndarray:
        self.observations.append(np.array(observation))
        return super().draw_action(observation)


def hold_still(env: HitEnv | DefendEnv) -> np.ndarray:
    q = env.last_raw_observation[6:13]
    return np.concatenate([q, np.zeros(7)])


def test_the_pool_is_drawn_per_episode_and_each_agent_plays_robot_2():
    CountingHold.instances.clear()
    env = HitEnv(observation="challenge", opponents=[CountingHold, CountingHold])
    assert len(env.opponent_agents) == 2 and env.opponent is None
    # built for robot 2 of a two-robot world, whose name makes a hierarchical agent play its full machine
    assert all(a.env_info["env_name"] == "tournament" for a in CountingHold.instances)
    drawn = []
    for episode in range(12):
        _, info = env.reset(seed=episode)
        drawn.append(info["opponent"])
        for _ in range(3):
            env.step(hold_still(env))
    assert set(drawn) == {0, 1}
    agents = CountingHold.instances
    assert [a.resets for a in agents] == [drawn.count(0), drawn.count(1)]
    assert [len(a.observations) for a in agents] == [3 * drawn.count(0), 3 * drawn.count(1)]
    # the agent sees robot 2's observation: the puck in its own (turned) frame
    env.reset(seed=0)
    agent = agents[env.opponent_index]
    before = env.world.observe(2)
    env.step(hold_still(env))
    assert np.array_equal(agent.observations[-1], before) and before[0] > 1.51  # our half is far in its frame


def test_a_seed_gives_the_same_initial_states_with_a_pool_as_without_one():
    plain, pooled = DefendEnv(), DefendEnv(opponents=["arena.agents:hold_agent", "arena.agents:hold_agent"])
    for seed in range(5):
        a, _ = plain.reset(seed=seed)
        b, info = pooled.reset(seed=seed)
        assert plain.initial_state == pooled.initial_state and "opponent" in info
        assert a.shape == b.shape


# the raw joint action space is the challenge's, not normalised (the learners' ATACOM space is)
@pytest.mark.filterwarnings("ignore:.*we recommend using a symmetric and normalized space:UserWarning")
def test_a_task_env_with_a_pool_passes_the_gymnasium_checks():
    check_env(DefendEnv(opponents=["agent.simple:build_goal_guard"]), skip_render_check=True)


def test_a_bad_pool_or_a_bad_command_is_refused():
    with pytest.raises(ValueError, match="opponents must be a non-empty list of agent factories"):
        HitEnv(opponents=[])
    with pytest.raises(ValueError, match="opponents must be a non-empty list of agent factories"):
        HitEnv(opponents="arena.agents:hold_agent")
    with pytest.raises(ValueError, match="cannot load agent factory 'nowhere:agent'"):
        HitEnv(opponents=["nowhere:agent"])

    class NaNAgent(HoldAgent):
        def draw_action(self, observation: np.ndarray) -> np.ndarray:
            return np.full((2, 7), np.nan)

    env = HitEnv(observation="challenge", opponents=[NaNAgent])
    env.reset(seed=0)
    with pytest.raises(InvalidAction):
        env.step(hold_still(env))


def test_evaluate_plays_the_opponents_as_robot_2():
    from arena.tasks.evaluation import evaluate

    CountingHold.instances.clear()
    report = evaluate("arena.tasks.evaluation:hold_agent", "hit", episodes=2, seed=5, progress=False,
                      opponents=[CountingHold])
    (opponent,) = CountingHold.instances
    # built once for the run's env, with robot 2's env_info of the two-robot world, reset at each episode
    assert opponent.env_info["env_name"] == "tournament" and opponent.resets == 2
    assert len(opponent.observations) == 2 * report["mean_episode_steps"]
    assert report["opponents"] == [str(CountingHold)]
    assert evaluate("arena.tasks.evaluation:hold_agent", "hit", episodes=1, progress=False)["opponents"] is None
