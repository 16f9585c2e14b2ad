"""Agents as the arena sees them: the challenge interface (``reset()``, ``draw_action(obs)``), built by a factory
``module:function(env_info, **kwargs)``, and the trivial agent that holds its pose.

One loader serves the evaluation harness, the tournament's agent processes and the agent-version registry.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from typing import Any, Protocol

import numpy as np


class ChallengeAgent(Protocol):
    """The reference framework's agent interface."""

    def reset(self) -> None: ...

    def draw_action(self, observation: np.ndarray) -> np.ndarray: ...


AgentFactory = Callable[..., ChallengeAgent]


def load_factory(factory: str | AgentFactory) -> AgentFactory:
    """The callable named by ``"module:function"`` (dotted attributes allowed), or the callable itself.

    Raises ValueError with the reason if it cannot be imported or is not callable.
    """
    if callable(factory):
        return factory
    if not isinstance(factory, str):
        raise ValueError(f"agent factory must be 'module:function' or a callable, got {factory!r}")
    module_name, sep, attr = factory.partition(":")
    if not sep or not module_name or not attr:
        raise ValueError(f"agent factory must be 'module:function', got {factory!r}")
    try:
        obj: Any = importlib.import_module(module_name)
        for part in attr.split("."):
            obj = getattr(obj, part)
    except (ImportError, AttributeError) as exc:
        raise ValueError(f"cannot load agent factory {factory!r}: {exc}") from None
    if not callable(obj):
        raise ValueError(f"agent factory {factory!r} is not callable")
    return obj


class HoldAgent:
    """Holds the pose of its first observation after each reset (position command, zero velocity)."""

    def __init__(self, env_info: dict) -> None:
        self.q_ids = list(env_info["joint_pos_ids"])
        self.hold: np.ndarray | None = None

    def reset(self) -> None:
        self.hold = None

    def draw_action(self, observation: np.ndarray) -> np.ndarray:
        if self.hold is None:
            q = np.asarray(observation)[self.q_ids]
            self.hold = np.stack([q, np.zeros_like(q)])
        return self.hold.copy()


def hold_agent(env_info: dict, **_: Any) -> HoldAgent:
    """Factory ``arena.agents:hold_agent``."""
    return HoldAgent(env_info)
