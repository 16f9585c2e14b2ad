"""Step time and strength of a hierarchical agent version over a full match against the statue (stays home), and the
time of the first draw_action of an episode, in the match and in task episodes.

    python benchmarks/agent.py [--version baseline] [--steps 45000] [--seed 0] [--realism ideal]
                               [--task-episodes 20] [--json PATH]

Runs in this process, pinned to one core. Goals: step time p99 <= 5 ms and max <= 20 ms (never the 20 ms
computation-time penalty), and more than 5 goals in 45,000 steps against the statue. The reference's 20 ms rule
charges the first step of an episode too, and its tournament loop has no previous action to reuse there, so the
first step is reported apart (mean and max over episodes, beside the other steps' p99): over the match's serves,
and over ``--task-episodes`` episodes of each task (hit, defend, prepare), whose first step is where a skill plans.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

# benchmarks/arena.py would shadow the arena package: put the project root first on the path.
sys.path[0] = str(Path(__file__).resolve().parents[1])

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402

from agent.versions import AgentVersion, AgentVersionError, build_agent, resolve_participant  # noqa: E402
from arena.agents import HoldAgent  # noqa: E402
from arena.match import LocalPlayer, play_match  # noqa: E402
from arena.tasks import TASK_NAMES  # noqa: E402
from arena.world import AirHockeyWorld  # noqa: E402

TASKS = ("hit", "defend", "prepare")


class TimedPlayer(LocalPlayer):
    """LocalPlayer that keeps every draw_action time (the first of each episode apart) and the strategy state."""

    def __init__(self, agent: object) -> None:
        super().__init__(agent)
        self.seconds: list[float] = []
        self.first_seconds: list[float] = []
        self.other_seconds: list[float] = []
        self.states: dict[str, int] = {}
        self._first = True

    def reset(self) -> None:
        super().reset()
        self._first = True

    def act(self, observation: np.ndarray) -> tuple[np.ndarray, float]:
        action, seconds = super().act(observation)
        self.seconds.append(seconds)
        (self.first_seconds if self._first else self.other_seconds).append(seconds)
        self._first = False
        trace = getattr(self.agent, "trace", None)
        if trace:
            self.states[trace[-1]] = self.states.get(trace[-1], 0) + 1
        return action, seconds


def first_step_figures(first_seconds: list[float], other_seconds: list[float]) -> dict[str, float | int]:
    """Mean and max of the episodes' first draw_action and p99 of the others, in ms."""
    first, other = np.asarray(first_seconds) * 1e3, np.asarray(other_seconds) * 1e3
    return {"episodes": len(first), "first_step_ms_mean": round(float(first.mean()), 3),
            "first_step_ms_max": round(float(first.max()), 3),
            "other_steps_ms_p99": round(float(np.percentile(other, 99)), 3)}


def task_first_steps(version: AgentVersion, task: str, episodes: int) -> dict[str, float | int]:
    """The first-step figures over ``episodes`` episodes of a task (initial states drawn from seeds 0, 1, ...)."""
    env = gym.make(TASK_NAMES[task], robot="iiwa14", observation="challenge").unwrapped
    player = TimedPlayer(build_agent(version, env.env_info()))
    for episode in range(episodes):
        env.reset(seed=episode)
        player.reset()
        while True:
            action, _ = player.act(env.last_raw_observation.copy())
            _, _, terminated, truncated, _ = env.step(action.reshape(-1))
            if terminated or truncated:
                break
    env.close()
    return first_step_figures(player.first_seconds, player.other_seconds)


def _first_step_line(label: str, figures: dict[str, float | int]) -> str:
    return (f"  {label}: first step mean {figures['first_step_ms_mean']} ms, max {figures['first_step_ms_max']} ms "
            f"({figures['episodes']} episodes); other steps p99 {figures['other_steps_ms_p99']} ms")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--version", default="baseline", help="a version name or version YAML file")
    parser.add_argument("--steps", type=int, default=45_000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--realism", default="ideal")
    parser.add_argument("--task-episodes", type=int, default=20, help="episodes of each task for the first step")
    parser.add_argument("--json", default=None)
    args = parser.parse_args()
    if args.task_episodes < 0:
        parser.error("--task-episodes must be >= 0")
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})
    try:
        version = resolve_participant(args.version)
    except AgentVersionError as exc:
        parser.error(str(exc))
    env_info = AirHockeyWorld("iiwa14", 2, seed=0).env_info(1)
    agent = build_agent(version, env_info)
    player = TimedPlayer(agent)
    start = time.perf_counter()
    match = play_match((player, LocalPlayer(HoldAgent(env_info))), steps=args.steps, seed=args.seed,
                       realism=args.realism)
    wall = time.perf_counter() - start
    ms = np.asarray(player.seconds) * 1e3
    first_steps = {"match": first_step_figures(player.first_seconds, player.other_seconds)}
    for task in TASKS if args.task_episodes else ():
        first_steps[task] = task_first_steps(version, task, args.task_episodes)
    figures = {
        "version": args.version, "opponent": "statue", "steps": match.steps, "realism": args.realism,
        "seed": args.seed, "score": match.score, "goals": match.goals, "faults": match.faults,
        "penalty_points": match.penalty_points, "overruns": match.overruns,
        "step_ms_median": round(float(np.median(ms)), 3), "step_ms_p99": round(float(np.percentile(ms, 99)), 3),
        "step_ms_max": round(float(ms.max()), 3), "steps_over_20ms": int((ms > 20).sum()),
        "first_steps": first_steps, "state_steps": player.states, "wall_s": round(wall, 1),
    }
    print(f"{args.version} vs statue, {match.steps} steps ({args.realism}): step time p99 {figures['step_ms_p99']} ms, "
          f"max {figures['step_ms_max']} ms (goal p99 <= 5, max <= 20); score {match.score} (goal > 5 goals); "
          f"penalties {match.penalty_points}; {wall:.0f} s")
    print("first draw_action of an episode (the 20 ms rule charges it too):")
    for label, first in first_steps.items():
        print(_first_step_line(label if label == "match" else f"{label} task", first))
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(figures, fh, indent=2)


if __name__ == "__main__":
    main()
