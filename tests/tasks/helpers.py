"""Shared helpers for the task-environment tests (imported relatively: tests/ is not a package)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np

import arena.tasks  # noqa: F401  (registers the ids)

TASK_IDS = ["AirHockey/Hit-v0", "AirHockey/Defend-v0", "AirHockey/Prepare-v0", "AirHockey/CounterAttack-v0"]
ROBOTS = ["iiwa14", "planar3"]


def make(task_id: str, **kwargs):
    """The unwrapped env (raw joint commands)."""
    return gym.make(task_id, **kwargs).unwrapped


def hold(env) -> np.ndarray:
    """A joint action holding q0."""
    q0 = env.robot_spec.q0
    return np.concatenate([q0, np.zeros_like(q0)]).astype(np.float32)


def run_from(env, position, velocity, steps: int = 600, teleport_at: int | None = None, teleport=None):
    """Reset, put the puck at a crafted state, then hold until the episode ends; returns the step records."""
    env.reset(seed=0)
    env.world.set_puck(position, velocity)
    env._puck, env._puck_velocity = env._puck_xy()
    records = []
    for k in range(steps):
        if teleport_at is not None and k == teleport_at:
            env.world.set_puck(*teleport)
            env._puck, env._puck_velocity = env._puck_xy()
        obs, r, term, trunc, info = env.step(hold(env))
        records.append((obs, r, term, trunc, info))
        if term or trunc:
            break
    return records
