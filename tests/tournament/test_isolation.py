"""AgentProcess with real child processes: a good agent works, and each faulty agent becomes its AgentFault."""

from __future__ import annotations

import os
import time

import numpy as np
import pytest

from tournament.isolation import AgentFault, AgentProcess

OBS = np.zeros(12)
#: the faulty test agents, as "module:function" factories
FA = "tests.tournament.faulty_agents"
NO_ROBOT = {"robot": None, "expected_shape": (2, 3)}


def _gone(pid: int) -> bool:
    """True once ``pid`` is no process at all (reaped, not a zombie)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return True
    return False


def test_good_agent_with_env_info() -> None:
    with AgentProcess(f"{FA}:good", {"robot": "planar3", "robot_id": 2, "kwargs": {"value": 0.25}},
                      timeout_s=5.0) as agent:
        pid = agent.pid
        assert agent.expected_shape == (2, 3)
        agent.reset()
        action, seconds = agent.draw_action(OBS)
        assert action.shape == (2, 3) and np.all(action == 0.25)
        assert 0.0 < seconds < 0.5  # the child's own time for draw_action, measured there
        action, _ = agent.act(OBS)  # the arena.match Player protocol
        assert action.shape == (2, 3)
    assert agent.pid is None and _gone(pid)


def test_two_agents_build_concurrently() -> None:
    agents = [AgentProcess(f"{FA}:good", {"robot": "iiwa14", "robot_id": rid}) for rid in (1, 2)]
    try:
        for agent in agents:
            agent.start(wait=False)
        for agent in agents:
            agent.wait_ready()
            assert agent.draw_action(OBS)[0].shape == (2, 7)
    finally:
        for agent in agents:
            agent.close()


@pytest.mark.parametrize(("factory", "kind", "text"), [
    (f"{FA}:raises", "exception", "ZeroDivisionError"),
    (f"{FA}:sleeps", "timeout", "within 0.5 s"),
    (f"{FA}:returns_nan", "invalid_action", "NaN"),
    (f"{FA}:wrong_shape", "invalid_action", "shape (7,)"),
    (f"{FA}:exits", "died", "exit code 17"),
])
def test_faulty_agent(factory: str, kind: str, text: str) -> None:
    agent = AgentProcess(factory, NO_ROBOT, timeout_s=0.5).start()
    pid = agent.pid
    agent.reset()
    t0 = time.monotonic()
    with pytest.raises(AgentFault) as info:
        agent.draw_action(OBS)
    assert time.monotonic() - t0 < 3.0
    assert info.value.kind == kind
    assert text in info.value.message
    # The fault already reaped the child; later calls say it is gone, and close is harmless.
    assert _gone(pid)
    with pytest.raises(AgentFault, match="died"):
        agent.draw_action(OBS)
    agent.close()


@pytest.mark.parametrize(("factory", "text"), [(f"{FA}:fails_to_build", "cannot build this agent"),
                                               (f"{FA}:no_such_factory", "has no attribute"),
                                               ("no_such_module_xyz:agent", "No module named")])
def test_build_failure(factory: str, text: str) -> None:
    agent = AgentProcess(factory, NO_ROBOT)
    with pytest.raises(AgentFault) as info:
        agent.start()
    assert info.value.kind == "build"
    assert text in info.value.message
    assert agent.pid is None


def test_keyboard_interrupt_cleans_up(monkeypatch: pytest.MonkeyPatch) -> None:
    agent = AgentProcess(f"{FA}:good", NO_ROBOT).start()
    pid = agent.pid

    def interrupted(timeout: float) -> bool:
        raise KeyboardInterrupt

    monkeypatch.setattr(agent, "_wait_readable", interrupted)
    with pytest.raises(KeyboardInterrupt):
        agent.draw_action(OBS)
    assert agent.pid is None and _gone(pid)
