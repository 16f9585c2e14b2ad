"""Benchmark of ATACOM's box-constrained fallback: the exact active-set solve against SciPy's BVLS.

Records every box-constrained problem the controller meets in a version's hit-task episodes (the striker's approach
meets them in about 2 % of its steps), then solves each one again with the controller's own solve
(``AtacomController._box_correction``: the slack rates eliminated in closed form, ``box_quadratic_minimum`` on the 7
joints) and with ``scipy.optimize.lsq_linear(method="bvls")`` on the full problem (joints boxed, slack rates free,
ridge 1e-3), and prints both times per call and the largest difference of their joint commands.

    .venv/bin/python benchmarks/atacom_box_solve.py [--agent striker] [--episodes 15] [--seed 0] [--repeats 3]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

if not __package__:  # run as a script: benchmarks/arena.py would shadow the arena package, so the root goes first
    sys.path[0] = str(Path(__file__).resolve().parents[1])

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402
from scipy.optimize import lsq_linear  # noqa: E402

import arena.tasks  # noqa: E402,F401  (registers the task ids)
from agent.versions import resolve_participant  # noqa: E402
from arena.agents import load_factory  # noqa: E402
from arena.tasks.evaluation import TASK_NAMES, draw_initial_states  # noqa: E402
from control.atacom import AtacomController  # noqa: E402

Problem = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]


def record_problems(agent_spec: str, episodes: int, seed: int) -> tuple[AtacomController, list[Problem]]:
    """The agent's controller and the (J_u, rhs, low, high) of every box-constrained solve in its hit episodes."""
    env = gym.make(TASK_NAMES["hit"], robot="iiwa14", observation="challenge").unwrapped
    version = resolve_participant(agent_spec)
    agent = load_factory(version.factory)(env.env_info(), **version.params)
    ctrl = agent.ctrl
    problems: list[Problem] = []
    solve = ctrl._box_correction

    def recording(J_u: np.ndarray, rhs: np.ndarray, low: np.ndarray, high: np.ndarray) -> np.ndarray:
        problems.append((J_u.copy(), rhs.copy(), low.copy(), high.copy()))
        return solve(J_u, rhs, low, high)

    ctrl._box_correction = recording  # type: ignore[method-assign]
    for i, state in enumerate(draw_initial_states("hit", "iiwa14", episodes, seed)):
        env.reset(seed=seed + i, options={"initial_state": state})
        obs = env.last_raw_observation
        agent.reset()
        while True:
            action = agent.draw_action(obs.copy())
            _, _, terminated, truncated, _ = env.step(np.asarray(action, dtype=float).reshape(-1))
            obs = env.last_raw_observation
            if terminated or truncated:
                break
    env.close()
    ctrl._box_correction = solve  # type: ignore[method-assign]
    return ctrl, problems


def bvls(n: int, J_u: np.ndarray, rhs: np.ndarray, low: np.ndarray, high: np.ndarray) -> np.ndarray:
    """The joint part of the full problem's BVLS solution (a joint with low == high gets a 1e-12 sliver)."""
    width = J_u.shape[1]
    free = np.full(width - n, np.inf)
    fit = lsq_linear(np.vstack([J_u, 1e-3 * np.eye(width)]), np.r_[rhs, np.zeros(width)],
                     bounds=(np.r_[low, -free], np.r_[np.maximum(high, low + 1e-12), free]), method="bvls")
    return np.clip(fit.x[:n], low, high)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--agent", default="striker", help="a version name or version YAML file")
    parser.add_argument("--episodes", type=int, default=15)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--repeats", type=int, default=3, help="timing passes over the recorded problems")
    args = parser.parse_args()
    ctrl, problems = record_problems(args.agent, args.episodes, args.seed)
    if not problems:
        raise SystemExit(f"{args.agent}: no box-constrained solve in {args.episodes} hit episodes")
    ours = [ctrl._box_correction(*p) for p in problems]
    theirs = [bvls(ctrl.n, *p) for p in problems]
    diff = max(float(np.abs(a - b).max()) for a, b in zip(ours, theirs, strict=True))
    print(f"{args.agent}: {len(problems)} box-constrained problems in {args.episodes} hit episodes; "
          f"largest |ours - BVLS| {diff:.1e}")
    for k in range(args.repeats):
        t0 = time.perf_counter()
        for p in problems:
            ctrl._box_correction(*p)
        t1 = time.perf_counter()
        for p in problems:
            bvls(ctrl.n, *p)
        t2 = time.perf_counter()
        print(f"pass {k + 1}: active set {1e3 * (t1 - t0) / len(problems):.3f} ms a call, "
              f"BVLS {1e3 * (t2 - t1) / len(problems):.3f} ms a call")


if __name__ == "__main__":
    main()
