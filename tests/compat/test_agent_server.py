"""The compatibility step's agent server (compat/agent_server.py), run here in the main venv: its JSON-lines protocol
and the env_info summary it answers. The step itself (the server on MuJoCo 3.1.1) is `make compat`."""

from __future__ import annotations

import io
import json

import numpy as np

from arena.env_info import build_env_info
from arena.specs import IIWA14
from compat.agent_server import plain_summary, serve

MATCH_ENV = {"kind": "iiwa14", "n_robots": 2, "orders": [3, 3], "env_name": "tournament", "robot_id": 1}


def exchange(requests: list[dict]) -> list[dict]:
    answers = io.StringIO()
    serve(io.StringIO("".join(json.dumps(r) + "\n" for r in requests)), answers)
    return [json.loads(line) for line in answers.getvalue().splitlines()]


def test_server_builds_a_version_and_answers_its_commands() -> None:
    q = IIWA14.q0 + 0.1
    observation = np.r_[np.zeros(6), q, np.zeros(7), np.zeros(3)]
    answers = exchange([
        {"op": "act", "obs": observation.tolist()},
        {"op": "build", "version": "statue", "env": MATCH_ENV},
        {"op": "reset"},
        {"op": "act", "obs": observation.tolist()},
        {"op": "build", "version": "no_such_version", "env": MATCH_ENV},
        {"op": "close"},
        {"op": "reset"},  # after close: not answered
    ])
    assert len(answers) == 5
    assert not answers[0]["ok"] and "'act' before build" in answers[0]["error"]
    assert answers[1]["ok"] and answers[1]["summary"]["env_name"] == "tournament"
    assert answers[2] == {"ok": True}
    assert answers[3]["ok"] and answers[3]["shape"] == [2, 7]
    # the statue holds the pose of its first observation: exactly q, at rest (floats survive JSON exactly)
    np.testing.assert_array_equal(np.array(answers[3]["action"]), np.stack([q, np.zeros(7)]))
    assert not answers[4]["ok"] and "unknown version 'no_such_version'" in answers[4]["error"]


def test_env_info_summary_keeps_the_plain_keys_only() -> None:
    env_info = build_env_info(IIWA14, 2, [3, 3], "tournament", 1)
    summary = plain_summary(env_info)
    assert summary == json.loads(json.dumps(summary))  # JSON-able as it is
    assert "constraints" not in summary and "rl_info" not in summary
    assert "robot_model" not in summary["robot"] and "robot_data" not in summary["robot"]
    assert summary["robot"]["joint_vel_limit"] == IIWA14.joint_vel_limit.tolist()
    assert summary["joint_pos_ids"] == list(range(6, 13)) and summary["n_agents"] == 2
