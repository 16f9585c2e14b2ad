"""Training against opponents: a config's env.opponents (version names or files) becomes a pool of frozen version
agents playing robot 2 of every training copy; the factories pickle (SubprocVecEnv) and bad names are refused at
config load with the entry named."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

from agent.hierarchical import HierarchicalAgent
from agent.simple import GoalGuardAgent
from arena.world import AirHockeyWorld
from curricula.config import ConfigError, config_from_mapping
from curricula.opponents import VersionOpponent, version_opponents
from curricula.training import build_vec_env

SCHEDULE = {"classes": {"hard": {}}, "phases": [{"hold": "hard", "steps": 100}]}


def test_a_config_with_opponents_trains_every_copy_against_the_pool():
    config = config_from_mapping({"skill": "hit", "total_steps": 100, "schedule": SCHEDULE, "n_envs": 2,
                                  "env": {"opponents": ["baseline", "guard"]}})
    vec = build_vec_env(config)
    for task in (e.unwrapped for e in vec.envs):
        assert [type(a) for a in task.opponent_agents] == [HierarchicalAgent, GoalGuardAgent]
        assert task.opponent is None  # the hit task's scripted opponent is replaced
    vec.reset()
    for _ in range(5):
        vec.step(np.zeros((2, vec.action_space.shape[0]), dtype=np.float32))
    assert all(e.unwrapped.opponent_index in (0, 1) for e in vec.envs)
    vec.close()


def test_opponent_factories_pickle_and_build_the_version():
    factory = pickle.loads(pickle.dumps(VersionOpponent("guard")))
    assert factory.spec == "guard" and repr(factory) == "VersionOpponent('guard')"
    assert type(factory(AirHockeyWorld("iiwa14", 2).env_info(2))) is GoalGuardAgent


@pytest.mark.parametrize(("opponents", "message"), [
    (["baseline", "no-such-version"], "env.opponents: opponent 'no-such-version': .*no-such-version"),
    ([], "env.opponents: opponents must be a non-empty list of version names or files, got \\[\\]"),
    ("baseline", "env.opponents: opponents must be a non-empty list of version names or files, got 'baseline'"),
    ([""], "env.opponents: an opponent is a version name or version file, got ''"),
])
def test_bad_opponents_are_refused_at_config_load(opponents, message):
    with pytest.raises(ConfigError, match=message):
        config_from_mapping({"skill": "hit", "total_steps": 100, "schedule": SCHEDULE,
                             "env": {"opponents": opponents}})


def test_version_opponents_name_the_bad_entry():
    with pytest.raises(ValueError, match="opponent 'nope'"):
        version_opponents(["guard", "nope"])
