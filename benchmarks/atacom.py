"""Benchmark of the ATACOM controller: time of one step and the safety of a random-action rollout in the arena.

Times ``AtacomController.step`` (kinematics included) over uniform random actions in AirHockeyWorld('iiwa14', 1),
the first step of each episode apart (the first after the constructor included), and reports the rollout's worst
constraint value per kind (> 0 = violated) and the arena's penalty points.

    .venv/bin/python benchmarks/atacom.py [--episodes 10] [--steps 500] [--robot iiwa14] [--json PATH]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

# benchmarks/ holds arena.py, named like the package: put the project root, not benchmarks/, first on the path.
sys.path[0] = str(Path(__file__).resolve().parents[1])

from arena.penalties import PenaltyAccount  # noqa: E402
from arena.world import AirHockeyWorld  # noqa: E402
from control.atacom import AtacomController, load_atacom_config  # noqa: E402


def run(robot: str, episodes: int, steps: int, config: str | None, seed: int) -> dict:
    """Roll out random actions; return the timing figures, the worst values per kind and the penalty points."""
    world = AirHockeyWorld(robot, 1)
    start = time.perf_counter()
    ctrl = AtacomController(robot, load_atacom_config(config))
    constructor_ms = (time.perf_counter() - start) * 1e3
    account = PenaltyAccount()
    rng = np.random.default_rng(seed)
    times = []
    first_times = []
    for _ in range(episodes):
        world.reset()
        q, dq = world.joint_state(1)
        ctrl.reset(q, dq)
        for k in range(steps):
            action = rng.uniform(-1.0, 1.0, ctrl.action_dim)
            start = time.perf_counter()
            command = ctrl.step(action, q, dq)
            (times if k else first_times).append(time.perf_counter() - start)
            world.step([command])
            q, dq = world.joint_state(1)
            account.record_step(world.constraint_worst(1))
        account.end_episode()
    step_ms = np.array(times) * 1e3
    first_ms = np.array(first_times) * 1e3
    kinds = account.report()["kinds"]
    return {
        "robot": robot,
        "episodes": episodes,
        "steps": steps,
        "step_ms_median": float(np.median(step_ms)),
        "step_ms_p99": float(np.percentile(step_ms, 99)),
        "step_ms_max": float(step_ms.max()),
        "constructor_ms": constructor_ms,
        "first_step_ms_mean": float(first_ms.mean()),
        "first_step_ms_max": float(first_ms.max()),
        "first_step_after_constructor_ms": float(first_ms[0]),
        "penalty_points": account.total_points,
        "worst_by_kind": {k: v["worst_value"] for k, v in kinds.items() if k != "computation_time"},
        "warnings": dict(ctrl.warnings),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot", default="iiwa14", choices=["iiwa14", "planar3"])
    parser.add_argument("--episodes", type=int, default=10)
    parser.add_argument("--steps", type=int, default=500)
    parser.add_argument("--config", default=None, help="ATACOM YAML (default: the shipped defaults)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", type=Path, default=None, help="write the figures to this JSON file")
    args = parser.parse_args()
    result = run(args.robot, args.episodes, args.steps, args.config, args.seed)
    print(f"ATACOM step ({result['robot']}, {result['episodes']} x {result['steps']} random-action steps): "
          f"median {result['step_ms_median']:.3f} ms, p99 {result['step_ms_p99']:.3f} ms, "
          f"max {result['step_ms_max']:.3f} ms (first steps of the episodes apart)")
    print(f"first step of an episode: mean {result['first_step_ms_mean']:.3f} ms, "
          f"max {result['first_step_ms_max']:.3f} ms; "
          f"the first after the constructor {result['first_step_after_constructor_ms']:.3f} ms "
          f"(constructor {result['constructor_ms']:.1f} ms, warm-up included)")
    print("worst constraint value per kind (> 0 = violated): "
          + ", ".join(f"{k} {v:+.4f}" for k, v in result["worst_by_kind"].items() if v is not None))
    print(f"penalty points {result['penalty_points']}; warnings {result['warnings']}")
    if args.json is not None:
        args.json.write_text(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
