"""Serve one shipped agent version to a parent process over stdin/stdout, one JSON object per line.

Run inside the compatibility venv (MuJoCo 3.1.1, numpy 1.26; see compat/requirements.txt) with the repository root
on ``PYTHONPATH``; ``compat/check_playing_side.py`` starts it and drives the agent from the main venv's world. JSON
keeps the two venvs apart (a numpy 2 pickle does not load in numpy 1.26) and round-trips every float64 exactly.

Requests and answers (every answer has ``ok``; a failure answers ``ok: false`` with the traceback in ``error``):

- ``{"op": "hello"}`` -> the MuJoCo, numpy and scipy versions of this process;
- ``{"op": "build", "version": NAME, "env": {"kind", "n_robots", "orders", "env_name", "robot_id"}}`` builds the
  registered version NAME from an ``env_info`` made here by :func:`arena.env_info.build_env_info` and answers that
  ``env_info``'s plain keys (``summary``), so the parent can compare it with its own;
- ``{"op": "reset"}``; ``{"op": "act", "obs": [...]}`` -> ``action`` (nested lists), ``shape`` and ``seconds``, the
  time of ``draw_action`` measured here;
- ``{"op": "close"}`` ends the process.
"""

from __future__ import annotations

import json
import os
import sys
import time
import traceback
from typing import Any, TextIO

import numpy as np


def plain_summary(value: Any) -> Any:
    """The JSON-able part of an ``env_info``: dicts, lists, arrays, numbers and strings (MuJoCo objects, gym spaces
    and the constraint list are left out)."""
    if isinstance(value, dict):
        out = {}
        for key, item in value.items():
            summary = plain_summary(item)
            if summary is not None:
                out[str(key)] = summary
        return out
    if isinstance(value, np.ndarray) and value.dtype.kind in "fiub":
        return value.tolist()
    if isinstance(value, (list, tuple)):
        items = [plain_summary(v) for v in value]
        return None if any(v is None for v in items) else items
    if isinstance(value, (bool, int, float, str, np.integer, np.floating)):
        return value.item() if isinstance(value, (np.integer, np.floating)) else value
    return None


class AgentServer:
    """Holds the agent that the last ``build`` made and answers the requests above."""

    def __init__(self) -> None:
        self.agent: Any = None

    def handle(self, request: dict[str, Any]) -> dict[str, Any]:
        op = request.get("op")
        if op == "hello":
            import mujoco
            import scipy

            return {"mujoco": mujoco.__version__, "numpy": np.__version__, "scipy": scipy.__version__,
                    "python": sys.version.split()[0]}
        if op == "build":
            return self._build(request["version"], request["env"])
        if self.agent is None:
            raise RuntimeError(f"{op!r} before build")
        if op == "reset":
            self.agent.reset()
            return {}
        if op == "act":
            observation = np.asarray(request["obs"], dtype=float)
            start = time.perf_counter()
            action = self.agent.draw_action(observation)
            seconds = time.perf_counter() - start
            action = np.asarray(action, dtype=float)
            return {"action": action.tolist(), "shape": list(action.shape), "seconds": seconds}
        raise ValueError(f"unknown op {op!r}")

    def _build(self, name: str, env: dict[str, Any]) -> dict[str, Any]:
        from agent.versions import build_agent, registered_versions
        from arena.env_info import build_env_info
        from arena.specs import robot_spec

        versions = registered_versions()
        if name not in versions:
            raise ValueError(f"unknown version {name!r}; shipped: {sorted(versions)}")
        env_info = build_env_info(robot_spec(env["kind"]), env["n_robots"], env["orders"], env["env_name"],
                                  env["robot_id"])
        self.agent = None
        start = time.perf_counter()
        self.agent = build_agent(versions[name], env_info)
        return {"summary": plain_summary(env_info), "build_seconds": time.perf_counter() - start}


def serve(requests: TextIO, answers: TextIO) -> None:
    server = AgentServer()
    for line in requests:
        request = json.loads(line)
        if request.get("op") == "close":
            break
        try:
            answer = {"ok": True, **server.handle(request)}
        except Exception:  # noqa: BLE001 - every failure goes back to the parent, which decides
            answer = {"ok": False, "error": traceback.format_exc()}
        answers.write(json.dumps(answer) + "\n")
        answers.flush()


def main() -> None:
    # the protocol owns stdout: whatever the agents print goes to stderr
    answers = os.fdopen(os.dup(sys.stdout.fileno()), "w")
    sys.stdout = sys.stderr
    serve(sys.stdin, answers)


if __name__ == "__main__":
    main()
