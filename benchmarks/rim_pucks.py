"""Pucks left at our side rims or rolling into our corners: how often an agent lets the referee fault it (the 15 s
rule).

    python benchmarks/rim_pucks.py [--agent baseline] [--start side|corner|slide|end] [--episodes 60] [--seed 0]
        [--json PATH]

With ``--start side`` (the default) each episode puts the puck at rest against a side rim of agent 1's half (world x
uniform in [-0.85, -0.16], |y| in [0.44, 0.487], the sign at random). With ``--start corner`` the puck rolls into
one of our corners instead, the way a shot that misses our goal arrives: from world x in [-0.7, -0.3], |y| in
[0.1, 0.45], aimed at the corner (the puck centre's corner point) within +-15 degrees, at 0.3 to 1.2 m/s. With
``--start slide`` it slides along a side rim toward our end (world x in [-0.5, -0.1], |y| in [0.46, 0.487], at 0.3
to 0.9 m/s), the way an opponent's shot that met the rim comes back. With ``--start end`` it lies at rest at our end
rim (world x within 4 cm of touching it, |y| from 0.14 m, beside the goal mouth, to the corner), where the faults of
full games lie. The
statue (which never plays) is agent 2; the match's referee (arena.match.Referee) judges until the rally ends or the
puck crosses the centre line. Outcomes: cleared (over the
centre line), goal (ours, straight from the rim), fault (the referee's 15 s fault on our side), own_goal, other
(a stuck or lost puck). In full games such pucks cost faults: docs/agent.md, "Open".
"""

from __future__ import annotations

import argparse
import collections
import json
import math
import sys
from pathlib import Path

# benchmarks/arena.py would shadow the arena package: put the project root first on the path.
sys.path[0] = str(Path(__file__).resolve().parents[1])

import numpy as np  # noqa: E402

from agent.versions import AgentVersion, build_agent, resolve_participant  # noqa: E402
from arena.match import Referee  # noqa: E402
from arena.specs import CONTROL_DT, PUCK, TABLE  # noqa: E402
from arena.tasks.evaluation import wilson_interval  # noqa: E402
from arena.world import AirHockeyWorld  # noqa: E402

#: the rallies last at most the fault time and a little more (the referee faults after 15 s)
MAX_STEPS = 800
#: world x: the referee calls a still puck within 0.15 m of the centre line stuck (re-served), never a fault
X_RANGE = (-0.85, -0.16)
ABS_Y_RANGE = (0.44, 0.487)
#: --start corner: where the rolling puck starts (world x, |y|), its aim's spread and its speed
CORNER_X_RANGE = (-0.7, -0.3)
CORNER_ABS_Y_RANGE = (0.1, 0.45)
CORNER_AIM_SPREAD = np.radians(15.0)
CORNER_SPEED_RANGE = (0.3, 1.2)
#: the puck centre's corner point of our half (world, upper side; the lower one mirrors it)
CORNER = (-(TABLE.half_length - PUCK.radius), TABLE.half_width - PUCK.radius)
#: --start slide: the puck slides along a side rim toward our end (a shot of the opponent's that met the rim)
SLIDE_X_RANGE = (-0.5, -0.1)
SLIDE_ABS_Y_RANGE = (0.46, 0.487)
SLIDE_SPEED_RANGE = (0.3, 0.9)
#: --start end: the puck at rest at our end rim, from touching it to 4 cm off it, beside the goal mouth to the corner
#: (world), where a game's faults lie: the mallet, held inside the EE box, reaches it only from the field side
END_X_RANGE = (-(TABLE.half_length - PUCK.radius), -(TABLE.half_length - PUCK.radius) + 0.04)
END_ABS_Y_RANGE = (0.14, TABLE.half_width - PUCK.radius)

#: a start: world position (x, y) and velocity (vx, vy)
Start = tuple[tuple[float, float], tuple[float, float]]


def positions_at_rest(episodes: int, seed: int, x_range: tuple[float, float],
                      abs_y_range: tuple[float, float]) -> list[tuple[float, float]]:
    """The episodes' puck positions (world frame), drawn from ``seed``: x uniform in ``x_range``, |y| uniform in
    ``abs_y_range``, the side at random."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(episodes):
        x = rng.uniform(*x_range)
        y = rng.choice([-1.0, 1.0]) * rng.uniform(*abs_y_range)
        out.append((float(x), float(y)))
    return out


def rim_positions(episodes: int, seed: int) -> list[tuple[float, float]]:
    """The episodes' puck positions at a side rim (world frame), drawn from ``seed``."""
    return positions_at_rest(episodes, seed, X_RANGE, ABS_Y_RANGE)


def corner_starts(episodes: int, seed: int) -> list[Start]:
    """The episodes' rolling pucks aimed into our corners (world frame), drawn from ``seed``."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(episodes):
        sign = rng.choice([-1.0, 1.0])
        x, y = rng.uniform(*CORNER_X_RANGE), sign * rng.uniform(*CORNER_ABS_Y_RANGE)
        aim = math.atan2(sign * CORNER[1] - y, CORNER[0] - x) + rng.uniform(-CORNER_AIM_SPREAD, CORNER_AIM_SPREAD)
        speed = rng.uniform(*CORNER_SPEED_RANGE)
        out.append(((float(x), float(y)), (float(speed * math.cos(aim)), float(speed * math.sin(aim)))))
    return out


def slide_starts(episodes: int, seed: int) -> list[Start]:
    """The episodes' pucks sliding along a side rim toward our end (world frame), drawn from ``seed``."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(episodes):
        sign = rng.choice([-1.0, 1.0])
        x, y = rng.uniform(*SLIDE_X_RANGE), sign * rng.uniform(*SLIDE_ABS_Y_RANGE)
        out.append(((float(x), float(y)), (-float(rng.uniform(*SLIDE_SPEED_RANGE)), 0.0)))
    return out


def end_rim_positions(episodes: int, seed: int) -> list[tuple[float, float]]:
    """The episodes' puck positions at our end rim (world frame), drawn from ``seed``."""
    return positions_at_rest(episodes, seed, END_X_RANGE, END_ABS_Y_RANGE)


def starts(kind: str, episodes: int, seed: int) -> list[Start]:
    """The episodes' starts of ``kind`` ("side": at rest against a side rim, "corner": rolling into a corner,
    "slide": sliding along a side rim toward our end, "end": at rest at our end rim)."""
    if kind == "side":
        return [(position, (0.0, 0.0)) for position in rim_positions(episodes, seed)]
    if kind == "corner":
        return corner_starts(episodes, seed)
    if kind == "slide":
        return slide_starts(episodes, seed)
    if kind == "end":
        return [(position, (0.0, 0.0)) for position in end_rim_positions(episodes, seed)]
    raise ValueError(f"unknown start {kind!r}: side, corner, slide or end")


def play_rim_puck(agent: AgentVersion, statue_version: AgentVersion, position: tuple[float, float],
                  velocity: tuple[float, float] = (0.0, 0.0)) -> tuple[str, int]:
    """One episode: (outcome, control steps). A fresh world and fresh agents each time, so episodes are independent."""
    world = AirHockeyWorld("iiwa14", 2, interpolation_orders=(3, 3), seed=1)
    me = build_agent(agent, world.env_info(1))
    statue = build_agent(statue_version, world.env_info(2))
    world.reset(puck_position=position, puck_velocity=(velocity[0], velocity[1], 0.0))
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
    parser.add_argument("--start", choices=("side", "corner", "slide", "end"), default="side",
                        help="side: at rest against a side rim; corner: rolling into a corner; slide: sliding along a "
                             "side rim toward our end; end: at rest at our end rim (default: side)")
    parser.add_argument("--episodes", type=int, default=60, help="rim pucks to play (default: 60)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the puck positions (default: 0)")
    parser.add_argument("--json", default=None, help="also write the figures as JSON to this path")
    args = parser.parse_args(argv)
    outcomes = collections.Counter()
    steps_cleared = []
    agent, statue = resolve_participant(args.agent), resolve_participant("statue")
    for position, velocity in starts(args.start, args.episodes, args.seed):
        outcome, steps = play_rim_puck(agent, statue, position, velocity)
        outcomes[outcome] += 1
        if outcome == "cleared":
            steps_cleared.append(steps)
    faults = outcomes["fault"]
    low, high = wilson_interval(faults, args.episodes)
    figures = {"agent": args.agent, "start": args.start, "episodes": args.episodes, "seed": args.seed,
               "outcomes": dict(outcomes),
               "fault_share": faults / args.episodes, "fault_ci95": [low, high],
               "median_s_to_clear": float(np.median(steps_cleared)) * CONTROL_DT if steps_cleared else None}
    print(f"{args.agent}: {args.episodes} {args.start} pucks (seed {args.seed}): "
          + ", ".join(f"{k} {outcomes[k]}" for k in ("cleared", "goal", "fault", "own_goal", "other"))
          + f"; faults {faults / args.episodes:.3f} [{low:.3f}, {high:.3f}]"
          + (f"; cleared after {figures['median_s_to_clear']:.1f} s (median)" if steps_cleared else ""))
    if args.json:
        Path(args.json).write_text(json.dumps(figures, indent=1))
    return figures


if __name__ == "__main__":
    main()
