"""Challenge-style evaluation of an agent on a task (docs/tasks.md, "Evaluation").

:func:`evaluate` pre-draws the episodes' initial states from the seed (the same seed gives the same episodes to
every agent), splits them over worker processes (multiprocessing, spawn), and in each episode runs an agent built
by ``agent_factory(env_info, **agent_kwargs)`` -- an object with ``reset()`` and ``draw_action(obs) -> (2, n)``
order-3 command -- on the task environment with the challenge observation layout and the joint interface. Every
``draw_action`` is timed with ``time.perf_counter``; the constraint values and step time of each step feed a
:class:`arena.penalties.PenaltyAccount`. The result reports success (with a 95 % Wilson interval), penalty points
per kind and in total, the deployability class and step-time statistics.

``agent_factory`` is a callable or a ``"module:function"`` string; with ``workers > 1`` it must be the string (so
that spawned workers can import it). ``arena.tasks.evaluation:hold_agent`` (from :mod:`arena.agents`) is a trivial
factory for tests and the command line.
"""

from __future__ import annotations

import math
import multiprocessing as mp
import time
from collections.abc import Sequence
from typing import Any

import numpy as np

from arena.agents import AgentFactory, hold_agent, load_factory
from arena.penalties import PenaltyAccount
from arena.tasks import TASK_NAMES
from arena.tasks.ranges import InitialState, default_ranges

__all__ = ["evaluate", "hold_agent", "wilson_interval", "draw_initial_states"]
#: episodes per work item sent to a worker (small enough for a smooth progress bar)
CHUNK = 10


def wilson_interval(successes: int, n: int, z: float = 1.959963984540054) -> tuple[float, float]:
    """95 % Wilson score interval of a success rate."""
    if n == 0:
        return (0.0, 1.0)
    p = successes / n
    denom = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    return (max(0.0, centre - half), min(1.0, centre + half))


def draw_initial_states(task: str, robot: str, episodes: int, seed: int) -> list[InitialState]:
    """The evaluation's episodes: the task's challenge distribution drawn from ``seed``."""
    rng = np.random.default_rng(seed)
    ranges = default_ranges(task, robot)
    return [ranges.draw(rng) for _ in range(episodes)]


def _run_chunk(job: tuple) -> tuple[list[bool], PenaltyAccount, list[float], list[int]]:
    """Run some episodes in one process: (factory, its kwargs, task, robot, realism, seed, states, index offset,
    opponents)."""
    factory_ref, kwargs, task, robot, realism, seed, states, offset, opponents = job
    import gymnasium as gym

    env = gym.make(TASK_NAMES[task], robot=robot, observation="challenge", realism=realism,
                   opponents=opponents).unwrapped
    agent = load_factory(factory_ref)(env.env_info(), **kwargs)
    account = PenaltyAccount()
    successes: list[bool] = []
    times: list[float] = []
    lengths: list[int] = []
    for i, state in enumerate(states):
        env.reset(seed=seed + offset + i, options={"initial_state": state})
        obs = env.last_raw_observation
        agent.reset()
        steps = 0
        while True:
            t0 = time.perf_counter()
            action = agent.draw_action(obs.copy())
            dt = time.perf_counter() - t0
            _, _, terminated, truncated, info = env.step(np.asarray(action, dtype=float).reshape(-1))
            obs = env.last_raw_observation
            account.record_step(info["constraint_worst"], dt)
            times.append(dt)
            steps += 1
            if terminated or truncated:
                break
        account.end_episode()
        successes.append(bool(info["success"]))
        lengths.append(steps)
    env.close()
    return successes, account, times, lengths


def evaluate(agent_factory: str | AgentFactory, task: str, episodes: int = 1000, robot: str = "iiwa14",
             realism: str = "ideal", workers: int = 1, seed: int = 0, progress: bool = True,
             agent_kwargs: dict[str, Any] | None = None,
             opponents: Sequence[str | AgentFactory] | None = None) -> dict:
    """Evaluate an agent on ``task`` ('hit', 'defend', 'prepare', 'counter_attack'); returns a JSON-ready dict.

    ``opponents``: agent factories for robot 2 (``TaskEnv``'s pool, one drawn per episode after the initial state,
    in place of the task's own opponent; picklable with ``workers`` > 1); None plays the task as it is."""
    if task not in TASK_NAMES:
        raise ValueError(f"unknown task {task!r}; choose one of {sorted(TASK_NAMES)}")
    if not isinstance(episodes, int) or episodes < 1:
        raise ValueError(f"episodes must be a positive int, got {episodes!r}")
    if not isinstance(workers, int) or workers < 1:
        raise ValueError(f"workers must be a positive int, got {workers!r}")
    if workers > 1 and not isinstance(agent_factory, str):
        raise ValueError("with workers > 1 the agent factory must be a 'module:function' string")
    load_factory(agent_factory)  # fail early in the parent
    states = draw_initial_states(task, robot, episodes, seed)
    kwargs = dict(agent_kwargs or {})
    opponents = None if opponents is None else list(opponents)
    jobs = [(agent_factory, kwargs, task, robot, realism, seed, states[i:i + CHUNK], i, opponents)
            for i in range(0, episodes, CHUNK)]
    start = time.perf_counter()
    results: list[tuple] = [None] * len(jobs)  # type: ignore[list-item]

    def collect(iterator: Any) -> None:
        bar = _progress(progress, episodes, f"{task} ({robot})")
        with bar as p:
            tid = p.add_task("episodes", total=episodes) if p is not None else None
            for k, res in iterator:
                results[k] = res
                if p is not None:
                    p.advance(tid, len(res[0]))

    if workers == 1:
        collect((k, _run_chunk(job)) for k, job in enumerate(jobs))
    else:
        ctx = mp.get_context("spawn")
        with ctx.Pool(min(workers, len(jobs))) as pool:
            collect(pool.imap_unordered(_indexed, list(enumerate(jobs))))
    account = PenaltyAccount()
    successes: list[bool] = []
    times: list[float] = []
    lengths: list[int] = []
    for s, acc, t, ln in results:
        successes += s
        account.merge(acc)
        times += t
        lengths += ln
    n_success = int(sum(successes))
    t_ms = np.asarray(times) * 1e3
    return {
        "task": task,
        "robot": robot,
        "realism": realism,
        "seed": seed,
        "opponents": None if opponents is None else [getattr(o, "spec", str(o)) for o in opponents],
        "episodes": episodes,
        "workers": workers,
        "success_rate": n_success / episodes,
        "success_ci95": list(wilson_interval(n_success, episodes)),
        "penalty_points": {**account.points_by_kind(), "total": account.total_points},
        "deployability": account.deployability,
        "violations": account.report()["kinds"],
        "step_ms_median": float(np.median(t_ms)),
        "step_ms_p99": float(np.percentile(t_ms, 99)),
        "step_ms_max": float(t_ms.max()),
        "mean_episode_steps": float(np.mean(lengths)),
        "wall_s": time.perf_counter() - start,
    }


def _indexed(item: tuple[int, tuple]) -> tuple[int, tuple]:
    k, job = item
    return k, _run_chunk(job)


class _NoProgress:
    def __enter__(self) -> None:
        return None

    def __exit__(self, *exc: object) -> None:
        return None


def _progress(enabled: bool, total: int, label: str) -> Any:
    if not enabled:
        return _NoProgress()
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    return Progress(TextColumn(f"[bold]{label}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn())
