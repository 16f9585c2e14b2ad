"""Benchmarks of the task environments.

1. Env steps per second of ``AirHockey/Defend-v0`` (single iiwa14, learning layout) in the ATACOM action space
   (``control.atacom.envs.AtacomAction``) and with raw joint commands, random actions, resets included, in this one
   process (one core). Goal: >= 1,000 steps/s.
2. The 1000-episode evaluation of ``arena.tasks.evaluation:hold_agent`` on defend with 2 workers. Goal: < 2 min; it
   reports success and penalty points.

Usage: ``.venv/bin/python benchmarks/tasks.py [--steps 5000] [--episodes 1000] [--workers 2] [--json PATH]``.
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def env_steps_per_second(steps: int, interface: str, robot: str = "iiwa14") -> dict:
    import gymnasium as gym

    import arena.tasks  # noqa: F401
    from control.atacom.envs import AtacomAction

    env = gym.make("AirHockey/Defend-v0", robot=robot).unwrapped
    if interface == "atacom":
        env = AtacomAction(env)
    rng = np.random.default_rng(0)
    env.reset(seed=0)
    episodes = 1
    low, high = env.action_space.low, env.action_space.high
    if interface == "joint":  # random joint targets around q0, so the arm does something plausible
        spec = env.robot_spec
        low = np.concatenate([spec.q0 - 0.3, -0.5 * spec.joint_vel_limit[1]])
        high = np.concatenate([spec.q0 + 0.3, 0.5 * spec.joint_vel_limit[1]])
    actions = rng.uniform(low, high, size=(steps, len(low))).astype(np.float32)
    t0 = time.perf_counter()
    for a in actions:
        _, _, term, trunc, _ = env.step(a)
        if term or trunc:
            env.reset()
            episodes += 1
    wall = time.perf_counter() - t0
    return {"robot": robot, "interface": interface, "steps": steps, "episodes": episodes, "wall_s": wall,
            "steps_per_s": steps / wall, "goal_steps_per_s": 1000}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=5000)
    parser.add_argument("--episodes", type=int, default=1000)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--json", type=Path, default=None, help="write the results here")
    args = parser.parse_args()

    results: dict = {"machine": {"python": platform.python_version(), "processor": platform.processor(),
                                 "cpus": __import__("os").cpu_count()}}
    for interface in ("atacom", "joint"):
        results[f"env_steps_{interface}"] = s = env_steps_per_second(args.steps, interface)
        print(f"Defend-v0 iiwa14 via {interface}: {s['steps_per_s']:.0f} env steps/s ({s['steps']} steps, "
              f"{s['episodes']} episodes, one process)")

    from arena.tasks.evaluation import evaluate

    ev = evaluate("arena.tasks.evaluation:hold_agent", "defend", episodes=args.episodes, robot="iiwa14",
                  workers=args.workers, seed=0, progress=True)
    ev["goal_wall_s"] = 120
    results["evaluation"] = ev
    print(f"hold_agent defend x{ev['episodes']} with {ev['workers']} workers: {ev['wall_s']:.1f} s, success "
          f"{ev['success_rate']:.3f} (95% {ev['success_ci95'][0]:.3f}-{ev['success_ci95'][1]:.3f}), penalty "
          f"{ev['penalty_points']['total']:.1f} points ({ev['deployability']}), draw_action median "
          f"{ev['step_ms_median']:.4f} ms, max {ev['step_ms_max']:.3f} ms")
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(results, indent=2))
        print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
