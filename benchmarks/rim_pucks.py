"""Pucks left at our side rims: how often an agent lets the referee fault it (the 15 s rule).

    python benchmarks/rim_pucks.py [--agent baseline] [--episodes 60] [--seed 0] [--json PATH]

Each episode puts the puck at rest against a side rim of agent 1's half (world x uniform in [-0.85, -0.16], |y| in
[0.44, 0.487], the sign at random), with the statue (which never plays) as agent 2, and plays it under the match's
referee (arena.match.Referee) until the rally ends or the puck crosses the centre line. Outcomes: cleared (over the
centre line), goal (ours, straight from the rim), fault (the referee's 15 s fault on our side), own_goal, other
(a stuck or lost puck). In full games such pucks cost faults: docs/agent.md, "Open".
"""

from __future__ import annotations

import argparse
import collections
import json
import sys
from pathlib import Path

# benchmarks/arena.py would shadow the arena package: put the project root first on the path.
sys.path[0] = str(Path(__file__).resolve().parents[1])

import numpy as np  # noqa: E402

from agent.versions import AgentVersion, build_agent, resolve_participant  # noqa: E402
from arena.match import Referee  # noqa: E402
from arena.specs import CONTROL_DT  # noqa: E402
from arena.tasks.evaluation import wilson_interval  # noqa: E402
from arena.world import AirHockeyWorld  # noqa: E402

#: the rallies last at most the fault time and a little more (the referee faults after 15 s)
MAX_STEPS = 800
#: world x: the referee calls a still puck within 0.15 m of the centre line stuck (re-served), never a fault
X_RANGE = (-0.85, -0.16)
ABS_Y_RANGE = (0.44, 0.487)


def rim_positions(episodes: int, seed: int) -> list[tuple[float, float]]:
    """The episodes' puck positions (world frame), drawn from ``seed``."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(episodes):
        x = rng.uniform(*X_RANGE)
        y = rng.choice([-1.0, 1.0]) * rng.uniform(*ABS_Y_RANGE)
        out.append((float(x), float(y)))
    return out


def play_rim_puck(agent: AgentVersion, statue_version: AgentVersion, position: tuple[float, float]) -> tuple[str, int]:
    """One episode: (outcome, control steps). A fresh world and fresh agents each time, so episodes are independent."""
    world = AirHockeyWorld("iiwa14", 2, interpolation_orders=(3, 3), seed=1)
    me = build_agent(agent, world.env_info(1))
    statue = build_agent(statue_version, world.env_info(2))
    world.reset(puck_position=position)
    me.reset()
    statue.reset()
    referee = Referee()  # its fault timer starts at the first step, on agent 1's side
    for step in range(MAX_STEPS):
        world.step([me.draw_action(world.observe(1)), statue.draw_action(world.observe(2))])
        pos, vel = world.puck_state()
        event = referee.observe(pos, vel)
        if event is not None:
            if event.kind == "goal":
                return ("goal" if event.side == 1 else "own_goal"), step + 1
            if event.kind in ("fault", "fault_point"):
                return ("fault" if event.side == 1 else "other"), step + 1
            return "other", step + 1
        if pos[0] > 0.0:
            return "cleared", step + 1
    return "other", MAX_STEPS


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--agent", default="baseline", help="a version name or version YAML file (default: baseline)")
    parser.add_argument("--episodes", type=int, default=60, help="rim pucks to play (default: 60)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the puck positions (default: 0)")
    parser.add_argument("--json", default=None, help="also write the figures as JSON to this path")
    args = parser.parse_args(argv)
    outcomes = collections.Counter()
    steps_cleared = []
    agent, statue = resolve_participant(args.agent), resolve_participant("statue")
    for position in rim_positions(args.episodes, args.seed):
        outcome, steps = play_rim_puck(agent, statue, position)
        outcomes[outcome] += 1
        if outcome == "cleared":
            steps_cleared.append(steps)
    faults = outcomes["fault"]
    low, high = wilson_interval(faults, args.episodes)
    figures = {"agent": args.agent, "episodes": args.episodes, "seed": args.seed, "outcomes": dict(outcomes),
               "fault_share": faults / args.episodes, "fault_ci95": [low, high],
               "median_s_to_clear": float(np.median(steps_cleared)) * CONTROL_DT if steps_cleared else None}
    print(f"{args.agent}: {args.episodes} rim pucks (seed {args.seed}): "
          + ", ".join(f"{k} {outcomes[k]}" for k in ("cleared", "goal", "fault", "own_goal", "other"))
          + f"; faults {faults / args.episodes:.3f} [{low:.3f}, {high:.3f}]"
          + (f"; cleared after {figures['median_s_to_clear']:.1f} s (median)" if steps_cleared else ""))
    if args.json:
        Path(args.json).write_text(json.dumps(figures, indent=1))
    return figures


if __name__ == "__main__":
    main()
