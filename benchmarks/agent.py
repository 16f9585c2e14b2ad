"""Step time and strength of a hierarchical agent version over a full match against the statue (stays home).

    python benchmarks/agent.py [--version baseline] [--steps 45000] [--seed 0] [--realism ideal] [--json PATH]

Runs in this process, pinned to one core. Goals: step time p99 <= 5 ms and max <= 20 ms (never the 20 ms
computation-time penalty), and more than 5 goals in 45,000 steps against the statue.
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

import numpy as np  # noqa: E402

from agent.simple import HoldAgent  # noqa: E402
from agent.versions import build_agent, registered_versions  # noqa: E402
from arena.match import LocalPlayer, play_match  # noqa: E402
from arena.world import AirHockeyWorld  # noqa: E402


class TimedPlayer(LocalPlayer):
    """LocalPlayer that keeps every draw_action time and the strategy state."""

    def __init__(self, agent: object) -> None:
        super().__init__(agent)
        self.seconds: list[float] = []
        self.states: dict[str, int] = {}

    def act(self, observation: np.ndarray) -> tuple[np.ndarray, float]:
        action, seconds = super().act(observation)
        self.seconds.append(seconds)
        trace = getattr(self.agent, "trace", None)
        if trace:
            self.states[trace[-1]] = self.states.get(trace[-1], 0) + 1
        return action, seconds


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--version", default="baseline")
    parser.add_argument("--steps", type=int, default=45_000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--realism", default="ideal")
    parser.add_argument("--json", default=None)
    args = parser.parse_args()
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})
    env_info = AirHockeyWorld("iiwa14", 2, seed=0).env_info(1)
    agent = build_agent(registered_versions()[args.version], env_info)
    player = TimedPlayer(agent)
    start = time.perf_counter()
    match = play_match((player, LocalPlayer(HoldAgent(env_info))), steps=args.steps, seed=args.seed,
                       realism=args.realism)
    wall = time.perf_counter() - start
    ms = np.asarray(player.seconds) * 1e3
    figures = {
        "version": args.version, "opponent": "statue", "steps": match.steps, "realism": args.realism,
        "seed": args.seed, "score": match.score, "goals": match.goals, "faults": match.faults,
        "penalty_points": match.penalty_points, "overruns": match.overruns,
        "step_ms_median": round(float(np.median(ms)), 3), "step_ms_p99": round(float(np.percentile(ms, 99)), 3),
        "step_ms_max": round(float(ms.max()), 3), "steps_over_20ms": int((ms > 20).sum()),
        "state_steps": player.states, "wall_s": round(wall, 1),
    }
    print(f"{args.version} vs statue, {match.steps} steps ({args.realism}): step time p99 {figures['step_ms_p99']} ms, "
          f"max {figures['step_ms_max']} ms (goal p99 <= 5, max <= 20); score {match.score} (goal > 5 goals); "
          f"penalties {match.penalty_points}; {wall:.0f} s")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(figures, fh, indent=2)


if __name__ == "__main__":
    main()
