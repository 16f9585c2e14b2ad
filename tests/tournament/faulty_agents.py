"""Agent factories for the isolation and fault tests: one well-behaved agent and one per kind of failure.

Each is a ``module:function`` factory as :class:`tournament.isolation.AgentProcess` expects: ``f(env_info, **kw)``
returns an object with ``reset()`` and ``draw_action(obs)``. Without a robot ``env_info`` is None and the action
shape is (2, 3), like the planar arm's.
"""

from __future__ import annotations

import os
import time

import numpy as np

SHAPE = (2, 3)


class _Agent:
    """Returns a fixed, valid action; subclasses break in one way."""

    def __init__(self, env_info: dict | None, value: float = 0.0) -> None:
        n = SHAPE[1] if env_info is None else env_info["robot"]["n_joints"]
        self.action = np.full((2, n), value)
        self.resets = 0

    def reset(self) -> None:
        self.resets += 1

    def draw_action(self, obs: np.ndarray) -> np.ndarray:
        return self.action.copy()


class _Raises(_Agent):
    def draw_action(self, obs: np.ndarray) -> np.ndarray:
        raise ZeroDivisionError("this agent always divides by zero")


class _Sleeps(_Agent):
    def draw_action(self, obs: np.ndarray) -> np.ndarray:
        while True:
            time.sleep(3600)


class _NaN(_Agent):
    def draw_action(self, obs: np.ndarray) -> np.ndarray:
        return np.full_like(self.action, np.nan)


class _WrongShape(_Agent):
    def draw_action(self, obs: np.ndarray) -> np.ndarray:
        return np.zeros(7)


class _Exits(_Agent):
    def draw_action(self, obs: np.ndarray) -> np.ndarray:
        os._exit(17)


def good(env_info: dict | None, value: float = 0.0) -> _Agent:
    return _Agent(env_info, value)


def raises(env_info: dict | None) -> _Agent:
    return _Raises(env_info)


def sleeps(env_info: dict | None) -> _Agent:
    return _Sleeps(env_info)


def returns_nan(env_info: dict | None) -> _Agent:
    return _NaN(env_info)


def wrong_shape(env_info: dict | None) -> _Agent:
    return _WrongShape(env_info)


def exits(env_info: dict | None) -> _Agent:
    return _Exits(env_info)


def fails_to_build(env_info: dict | None) -> _Agent:
    raise RuntimeError("cannot build this agent")


FACTORIES = {
    "good": f"{__name__}:good",
    "raises": f"{__name__}:raises",
    "sleeps": f"{__name__}:sleeps",
    "nan": f"{__name__}:returns_nan",
    "exits": f"{__name__}:exits",
}
