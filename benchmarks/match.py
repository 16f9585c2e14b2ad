"""Wall time of one full tournament game (45,000 steps) between two agent versions, each in its own process.

    python benchmarks/match.py [--home baseline] [--away baseline] [--steps 45000] [--one-core] [--json PATH]

Goal: <= 90 s for two copies of the scripted baseline on one core (the reference framework needs about 11 minutes
on this machine for the same game). ``--one-core`` pins this process and the agents' processes to one CPU.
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

from agent.versions import registered_versions  # noqa: E402
from tournament.game import run_match  # noqa: E402


def main() -> None:
    default = "baseline" if "baseline" in registered_versions() else "guard"
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--home", default=default)
    parser.add_argument("--away", default=default)
    parser.add_argument("--steps", type=int, default=45_000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--one-core", action="store_true")
    parser.add_argument("--json", default=None)
    args = parser.parse_args()
    if args.one_core and hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})  # children inherit the mask
    start = time.perf_counter()
    match, failed, reason = run_match(args.home, args.away, args.steps, args.seed)
    wall = time.perf_counter() - start
    if match is None:
        raise SystemExit(f"{failed} agent failed to start: {reason}")
    figures = {"home": args.home, "away": args.away, "steps": match.steps, "wall_s": round(wall, 2),
               "steps_per_s": round(match.steps / wall, 1), "score": match.score, "faults": match.faults,
               "penalty_points": match.penalty_points, "overruns": match.overruns, "one_core": args.one_core,
               "forfeit": match.forfeit}
    print(f"{args.home} vs {args.away}: {match.steps} steps in {wall:.1f} s ({match.steps / wall:.0f} steps/s), "
          f"score {match.score}, penalties {match.penalty_points}, 20 ms overruns {match.overruns}")
    print("goal: <= 90 s for 45,000 steps of baseline vs baseline on one core")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(figures, fh, indent=2)


if __name__ == "__main__":
    main()
