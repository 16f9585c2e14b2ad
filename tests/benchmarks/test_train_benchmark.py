"""benchmarks/train.py: its learner table and env-copy rates run, and bad options are refused."""

from __future__ import annotations

import pytest
from stable_baselines3 import SAC

from benchmarks import train as bench


def test_learners_resolve_and_unknown_names_are_refused(capsys):
    from sb3_contrib import TQC

    assert bench.learner_class("SAC") is SAC and bench.learner_class("TQC") is TQC
    for bad in (["--learners", "PPO"], ["--variants", "huge"], ["--env-copies", "0"], ["--env-copies", "two"]):
        with pytest.raises(SystemExit) as exit_info:
            bench.main(bad)
        assert exit_info.value.code == 2
    assert "unknown learner(s) ['PPO']" in capsys.readouterr().err


def test_env_copies_in_subprocesses_step_the_training_env():
    assert bench.subprocess_env_rate(2, 40, seed=0) > 0.0
