"""Challenge-style evaluation of an agent on a task (docs/tasks.md, "Evaluation").

:func:`evaluate` pre-draws the episodes' initial states from the seed (the same seed gives the same episodes to
every agent), splits them over worker processes (multiprocessing, spawn), and in each episode runs an agent built
by ``agent_factory(env_info, **agent_kwargs)`` -- an object with ``reset()`` and ``draw_action(obs) -> (2, n)``
order-3 command -- on the task environment with the challenge observation layout and the joint interface. Every
``draw_action`` is timed with ``time.perf_counter``; the constraint values and step time of each step feed a
:class:`arena.penalties.PenaltyAccount`. The result reports success (with a 95 % Wilson interval), penalty points
per kind and in total, the deployability class and step-time statistics, and how every episode ended
(:data:`OUTCOMES`: :class:`OutcomeTracker` watches each episode, :func:`episode_outcome` names its ending; the
counts sum to the episodes).

``agent_factory`` is a callable or a ``"module:function"`` string; with ``workers > 1`` it must be the string (so
that spawned workers can import it). ``arena.tasks.evaluation:hold_agent`` (from :mod:`arena.agents`) is a trivial
factory for tests and the command line.
"""

from __future__ import annotations

import math
import multiprocessing as mp
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from arena.agents import AgentFactory, hold_agent, load_factory
from arena.penalties import PenaltyAccount
from arena.specs import TABLE
from arena.tasks import TASK_NAMES
from arena.tasks.ranges import Y_HIT, InitialState, default_ranges

__all__ = ["evaluate", "hold_agent", "wilson_interval", "draw_initial_states", "OUTCOMES", "EpisodeEnd",
           "OutcomeTracker", "episode_outcome"]
#: episodes per work item sent to a worker (small enough for a smooth progress bar)
CHUNK = 10

#: how an episode of each task can end, in the order :func:`episode_outcome` tests them (docs/tasks.md,
#: "Evaluation outcomes"); the first of each task is its success
OUTCOMES: dict[str, tuple[str, ...]] = {
    "hit": ("scored", "no_contact", "blocked", "wide", "timed_out", "other"),
    "defend": ("stopped", "conceded", "returned", "stopped_outside_zone", "still_moving", "other"),
    "prepare": ("placed", "crossed_centre_line", "left_zone", "still_moving"),
    "counter_attack": ("scored", "conceded", "no_contact", "blocked", "wide", "timed_out", "other"),
}
#: the defend and prepare target zone along x (world frame): -0.8 < x <= -0.2, and below this speed along x
ZONE_X = (-0.8, -0.2)
ZONE_MAX_VX = 0.1
#: the defend task ends when the puck slows below this speed (m/s)
DEFEND_SLOW_SPEED = 0.1


@dataclass(frozen=True)
class EpisodeEnd:
    """What :func:`episode_outcome` needs of a finished episode (world frame, robot 1 at -x)."""

    success: bool
    position: tuple[float, float]
    velocity: tuple[float, float]
    truncated: bool
    #: our mallet touched the puck during the episode
    contact: bool = False
    #: the opponent's mallet touched the puck after our first contact
    opponent_touch_after_contact: bool = False
    #: after our contact the puck reached the opponent's end rim beside the goal mouth
    far_end_miss: bool = False


def _in_goal(position: tuple[float, float], side: int) -> bool:
    """The puck centre past the goal line of ``side`` (1: ours at -x, 2: the opponent's) inside the mouth."""
    x, y = position
    beyond = x < -TABLE.half_length if side == 1 else x > TABLE.half_length
    return beyond and abs(y) <= TABLE.goal_half_width


def _in_zone(position: tuple[float, float], velocity: tuple[float, float]) -> bool:
    return ZONE_X[0] < position[0] <= ZONE_X[1] and velocity[0] < ZONE_MAX_VX


def episode_outcome(task: str, end: EpisodeEnd) -> str:
    """How an episode of ``task`` ended: one of ``OUTCOMES[task]``, the first rule that holds (docs/tasks.md).

    - hit: scored (success); no_contact; blocked (the opponent touched it after our contact); wide (it reached the
      far end rim beside the mouth); timed_out (500 steps); other (it left the table elsewhere, e.g. into our goal,
      or turned back in the opponent's half without reaching the far end rim).
    - defend: stopped (success); conceded (into our goal); returned (the puck ended in the opponent's half);
      stopped_outside_zone (slower than 0.1 m/s, but not in -0.8 < x <= -0.2 with vx < 0.1); still_moving (500
      steps); other (it left the table over a rim).
    - prepare: placed (success); crossed_centre_line (it ended at x > 0); left_zone (it ended outside -0.8 < x <=
      -0.2, |y| < 0.39105); still_moving (in that zone but vx >= 0.1).
    - counter_attack: scored (success); conceded; no_contact; blocked; wide; timed_out; other (as for hit).
    """
    if task not in OUTCOMES:
        raise ValueError(f"unknown task {task!r}; choose one of {sorted(OUTCOMES)}")
    if end.success:
        return OUTCOMES[task][0]
    x, y = end.position
    speed = math.hypot(*end.velocity)
    if task == "prepare":
        if x > 0.0:
            return "crossed_centre_line"
        if not (ZONE_X[0] < x <= ZONE_X[1] and abs(y) < Y_HIT):
            return "left_zone"
        return "still_moving"
    if task == "defend":
        if _in_goal(end.position, 1):
            return "conceded"
        if x > 0.0:
            return "returned"
        if end.truncated:
            return "still_moving"
        if speed < DEFEND_SLOW_SPEED:
            return "stopped_outside_zone"
        return "other"
    if task == "counter_attack" and _in_goal(end.position, 1):
        return "conceded"
    if not end.contact:
        return "no_contact"
    if end.opponent_touch_after_contact:
        return "blocked"
    if end.far_end_miss:
        return "wide"
    if end.truncated:
        return "timed_out"
    return "other"


class OutcomeTracker:
    """Watches one task environment's episodes for :func:`episode_outcome`: call :meth:`reset` after
    ``env.reset``, :meth:`step` after every ``env.step`` and :meth:`end` after the last one."""

    def __init__(self, env: Any) -> None:
        self.env = env
        self._two_robots = len(env.world.robots) > 1
        self.reset()

    def reset(self) -> None:
        self.contact = False
        self.opponent_touch = False

    def step(self, info: dict) -> None:
        """Record the contacts of the step the env just took (``info`` is its step info)."""
        self.contact |= bool(info["contact"])
        if self.contact and self._two_robots and self.env.world.puck_mallet_contact(2):
            self.opponent_touch = True

    def end(self, info: dict, truncated: bool) -> EpisodeEnd:
        """The finished episode, after the last :meth:`step`."""
        position, velocity = self.env.world.puck_state()
        return EpisodeEnd(success=bool(info["success"]), position=(float(position[0]), float(position[1])),
                          velocity=(float(velocity[0]), float(velocity[1])), truncated=bool(truncated),
                          contact=self.contact, opponent_touch_after_contact=self.opponent_touch,
                          # set by the task env when the puck, after our hit, reaches the far end rim beside the goal
                          far_end_miss=self.env.far_end_miss)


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


def _run_chunk(job: tuple) -> tuple[list[bool], PenaltyAccount, list[float], list[int], list[str]]:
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
    outcomes: list[str] = []
    tracker = OutcomeTracker(env)
    for i, state in enumerate(states):
        env.reset(seed=seed + offset + i, options={"initial_state": state})
        obs = env.last_raw_observation
        agent.reset()
        tracker.reset()
        steps = 0
        while True:
            t0 = time.perf_counter()
            action = agent.draw_action(obs.copy())
            dt = time.perf_counter() - t0
            _, _, terminated, truncated, info = env.step(np.asarray(action, dtype=float).reshape(-1))
            obs = env.last_raw_observation
            account.record_step(info["constraint_worst"], dt)
            tracker.step(info)
            times.append(dt)
            steps += 1
            if terminated or truncated:
                break
        account.end_episode()
        successes.append(bool(info["success"]))
        outcomes.append(episode_outcome(task, tracker.end(info, truncated)))
        lengths.append(steps)
    env.close()
    return successes, account, times, lengths, outcomes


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
    outcomes = dict.fromkeys(OUTCOMES[task], 0)
    for s, acc, t, ln, ends in results:
        successes += s
        account.merge(acc)
        times += t
        lengths += ln
        for end in ends:
            outcomes[end] += 1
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
        "outcomes": outcomes,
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
