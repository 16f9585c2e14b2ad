"""Arena speed on one core: control steps per second of the world and of bare ``mujoco.mj_step`` on the same model.

A control step here is what a task environment does every 20 ms: the command path (interpolation, limiter,
feed-forward), 20 physics steps, the observation of every robot and the constraint evaluation of every robot.
The raw figure is 20 ``mj_step`` calls on the same model and state. Trials alternate between the two and the best
of several trials is reported, so that other load on the machine affects both alike.

    python benchmarks/arena.py [--steps 2000] [--trials 5] [--json PATH]
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

# This file is named like the package it measures: put the project root, not benchmarks/, first on the path.
sys.path[0] = str(Path(__file__).resolve().parents[1])

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from arena.world import AirHockeyWorld  # noqa: E402


def _world_rate(world: AirHockeyWorld, steps: int) -> float:
    commands = [world.hold_command(r.id) for r in world.robots]
    ids = [r.id for r in world.robots]
    start = time.perf_counter()
    for _ in range(steps):
        world.step(commands)
        for rid in ids:
            world.observe(rid)
            world.constraint_worst(rid)
    return steps / (time.perf_counter() - start)


def _raw_rate(world: AirHockeyWorld, steps: int) -> float:
    data = mujoco.MjData(world.model)
    mujoco.mj_copyData(data, world.model, world.data)
    start = time.perf_counter()
    for _ in range(steps * 20):
        mujoco.mj_step(world.model, data)
    return steps / (time.perf_counter() - start)


def measure(robot: str, n_robots: int, steps: int, trials: int, mode: str = "fast") -> tuple[float, float]:
    """Best-of-trials (world, raw) control steps per second."""
    world = AirHockeyWorld(robot, n_robots, controller_mode=mode)
    world.reset(puck_position=(0.2, 0.1), puck_velocity=(0.5, 0.3, 0.0))
    world_rates, raw_rates = [], []
    for _ in range(trials):
        world_rates.append(_world_rate(world, steps))
        raw_rates.append(_raw_rate(world, steps))
    return max(world_rates), max(raw_rates)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=2000)
    parser.add_argument("--trials", type=int, default=5)
    parser.add_argument("--json", type=str, default=None)
    args = parser.parse_args()
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})  # one core
    figures: dict[str, float] = {}
    rows = []
    for key, robot, n, mode in [("single_iiwa", "iiwa14", 1, "fast"), ("double_iiwa", "iiwa14", 2, "fast"),
                                ("planar", "planar3", 1, "fast"), ("single_iiwa_exact", "iiwa14", 1, "exact")]:
        rate, raw = measure(robot, n, args.steps, args.trials, mode)
        figures[f"{key}_steps_per_s"] = round(rate, 1)
        figures[f"{key}_raw_steps_per_s"] = round(raw, 1)
        figures[f"{key}_overhead_vs_raw"] = round(raw / rate, 3)
        rows.append((key, rate, raw, raw / rate))
    reference = 90.0  # the reference framework's 7-DoF hit task on this machine (spec, measured)
    figures["single_iiwa_speedup_vs_reference"] = round(figures["single_iiwa_steps_per_s"] / reference, 1)
    print(f"{'scene':<20}{'steps/s':>10}{'raw steps/s':>14}{'overhead':>10}")
    for key, rate, raw, ratio in rows:
        print(f"{key:<20}{rate:>10.0f}{raw:>14.0f}{ratio:>10.2f}")
    print(f"single iiwa vs the reference framework's ~{reference:.0f} steps/s: "
          f"{figures['single_iiwa_speedup_vs_reference']}x")
    print("goals: single >= 1500, double >= 1000 steps/s; overhead <= 1.6; >= 15x the reference")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(figures, fh, indent=2)


if __name__ == "__main__":
    np.set_printoptions(precision=3)
    main()
