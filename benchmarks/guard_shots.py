"""How fast must a shot be to beat the goal guard? Pucks launched at the guard's goal at given speeds.

    python benchmarks/guard_shots.py [--speeds 1.0 1.5 2.0 3.0 4.0] [--shots 100] [--seed 0] [--json PATH]
    python benchmarks/guard_shots.py --sweep 2 [--speeds 2.0 3.0 4.0] [--guard guard]
    python benchmarks/guard_shots.py --volley -0.6 [--guard baseline] [--speeds 1.1 2.0 3.0 4.0] [--shots 100]
    python benchmarks/guard_shots.py --bank 1.0 --spin 50 [--speeds 2.0 3.0] [--guard guard]

Each shot starts with the puck at rest at a point of our hit zone (world x uniform in [-0.75, -0.2], |y| <= 0.3)
while the guard (agent 2, the ``guard`` version) settles for ``SETTLE_STEPS`` control steps: a puck at rest has no
predicted crossing, so the guard stands at the puck's y, clipped to its reach, as it does while our hit skill
approaches. Then the puck is launched, without a mallet, at the given speed toward a uniform point of the goal
mouth (|y| <= 0.09 on the goal line, where the puck fits in) or, for a share of the shots (``--bank``), off a side
rim. Agent 1 is the statue. The match's referee (arena.match.Referee) says whether it ends in a goal. The figure per
speed is the goal share with its 95 % interval; our strikes send the puck at about 1.1 m/s (docs/agent.md, at most
1.8-1.9 m/s).

``--sweep STEP`` asks instead whether *any* direction scores: from each of ``SWEEP_STARTS`` (the middle and the
edges of the hit zone, and two pucks at the far side rim) it launches one shot every STEP degrees from -80 to +80
(0 = straight at the far end, banks included wherever the direction sends the puck) and prints the directions
that scored.

``--volley X`` asks whether a return beats a defender that has just struck, out of its place: the puck starts at
rest in the defender's own hit zone (world x uniform in ``VOLLEY_X_RANGE``, |y| <= 0.3), the defender strikes it,
and when the puck, coming back, crosses world x = X it is relaunched at once, from where it is, at the given speed
toward the shot's point of the goal mouth (direct) or that point mirrored in the side rim the puck is nearer to
(bank). That is the best case of a volley: no mallet, no delay, any speed. A shot whose puck the defender does
not send across x = X within ``VOLLEY_MAX_STEPS`` is counted apart ("no strike") and left out of the share.

``--spin OMEGA`` gives every launched puck that spin (rad/s, about the vertical axis): with the rims' friction a
spinning puck leaves a bounce at another angle than a sliding one, which a defender's ideal-bounce prediction does
not expect.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

# benchmarks/arena.py would shadow the arena package: put the project root first on the path.
sys.path[0] = str(Path(__file__).resolve().parents[1])

import numpy as np  # noqa: E402

from agent.versions import AgentVersion, build_agent, resolve_participant  # noqa: E402
from arena.match import Referee  # noqa: E402
from arena.specs import BASE_X  # noqa: E402
from arena.tasks.evaluation import wilson_interval  # noqa: E402
from arena.world import AirHockeyWorld  # noqa: E402
from control.puck_filter import Y_RIM  # noqa: E402
from policies.geometry import GOAL  # noqa: E402

SETTLE_STEPS = 40
#: a launched puck reaches the far end within 3 s at 1 m/s (a bank shot's path is at most 2.6 m)
MAX_STEPS = 200
X_RANGE = (-0.75, -0.2)
ABS_Y_MAX = 0.3
MOUTH_Y = 0.09
#: --sweep's start points (world): the hit zone's middle and corners, and pucks at the side rim
SWEEP_STARTS = ((-0.3, -0.3), (-0.3, 0.0), (-0.5, -0.3), (-0.5, 0.2), (-0.7, -0.3), (-0.3, -0.45), (-0.6, -0.45))
SWEEP_MAX_DEG = 80.0
#: --volley: where the defender's serve lies (world x; its hit zone), and how long it may take to strike
VOLLEY_X_RANGE = (0.3, 0.6)
VOLLEY_MAX_STEPS = 500


def launch_directions(shots: int, seed: int, bank_share: float) -> list[tuple[tuple[float, float], np.ndarray, str]]:
    """The shots' start points (world) and unit directions, drawn from ``seed``; a bank shot aims at the goal
    mirrored in the side rim its start is nearer to (an ideal bounce)."""
    rng = np.random.default_rng(seed)
    goal_x = float(GOAL[0] - BASE_X)  # GOAL is in our robot frame
    out = []
    for _ in range(shots):
        start = np.array([rng.uniform(*X_RANGE), rng.uniform(-ABS_Y_MAX, ABS_Y_MAX)])
        aim = np.array([goal_x, rng.uniform(-MOUTH_Y, MOUTH_Y)])
        kind = "direct"
        if rng.uniform() < bank_share:
            side = 1.0 if start[1] >= 0 else -1.0
            aim = np.array([goal_x, 2 * side * Y_RIM - aim[1]])
            kind = "bank"
        d = aim - start
        out.append(((float(start[0]), float(start[1])), d / np.linalg.norm(d), kind))
    return out


def play_shot(guard: AgentVersion, statue: AgentVersion, start: tuple[float, float], velocity: np.ndarray,
              spin: float = 0.0) -> str:
    """One shot in a fresh world: 'goal', 'own_goal', 'blocked' (the puck comes back or stops) or 'miss'."""
    world, me, them = _fresh_game(guard, statue, start)
    for _ in range(SETTLE_STEPS):
        world.step([me.draw_action(world.observe(1)), them.draw_action(world.observe(2))])
    world.set_puck(start, (float(velocity[0]), float(velocity[1]), spin))
    return _follow_shot(world, me, them)


def play_volley(guard: AgentVersion, statue: AgentVersion, serve: tuple[float, float], x_return: float,
                speed: float, aim_y: float, bank: bool, spin: float = 0.0) -> str:
    """The defender strikes a puck served at rest at ``serve``; at world x = ``x_return`` the puck is sent back at
    ``speed`` toward (goal line, ``aim_y``), mirrored in the nearer side rim if ``bank``. 'no_strike' if the
    defender's shot never crosses x_return, else as :func:`play_shot`."""
    world, me, them = _fresh_game(guard, statue, serve)
    goal_x = float(GOAL[0] - BASE_X)
    for _ in range(VOLLEY_MAX_STEPS):
        world.step([me.draw_action(world.observe(1)), them.draw_action(world.observe(2))])
        pos, vel = world.puck_state()
        if pos[0] < x_return and vel[0] < 0.0:
            side = 1.0 if pos[1] >= 0 else -1.0
            aim = np.array([goal_x, 2 * side * Y_RIM - aim_y if bank else aim_y])
            d = aim - pos[:2]
            v = speed * d / np.linalg.norm(d)
            world.set_puck((float(pos[0]), float(pos[1])), (float(v[0]), float(v[1]), spin))
            return _follow_shot(world, me, them)
    return "no_strike"


def _fresh_game(guard: AgentVersion, statue: AgentVersion, puck: tuple[float, float]
                ) -> tuple[AirHockeyWorld, object, object]:
    """A two-robot world with the puck at rest at ``puck``, the statue as agent 1 and ``guard`` as agent 2."""
    world = AirHockeyWorld("iiwa14", 2, interpolation_orders=(3, 3), seed=1)
    me, them = build_agent(statue, world.env_info(1)), build_agent(guard, world.env_info(2))
    world.reset(puck_position=puck)
    me.reset()
    them.reset()
    return world, me, them


def _follow_shot(world: AirHockeyWorld, me: object, them: object) -> str:
    """Play a launched puck out: the match's referee calls a goal; a puck coming back or stopping is blocked."""
    referee = Referee()
    for _ in range(MAX_STEPS):
        world.step([me.draw_action(world.observe(1)), them.draw_action(world.observe(2))])
        pos, vel = world.puck_state()
        event = referee.observe(pos, vel)
        if event is not None and event.kind == "goal":
            return "goal" if event.side == 1 else "own_goal"
        if vel[0] < 0.0 and pos[0] > 0.0:
            return "blocked"
    return "miss"


def volleys(guard: AgentVersion, statue: AgentVersion, speeds: list[float], shots: int, seed: int,
            bank_share: float, x_return: float, spin: float) -> list[dict]:
    """--volley's rows: per speed the goals of the returns whose serve the defender struck across x_return."""
    rng = np.random.default_rng(seed)
    draws = [((float(rng.uniform(*VOLLEY_X_RANGE)), float(rng.uniform(-ABS_Y_MAX, ABS_Y_MAX))),
              float(rng.uniform(-MOUTH_Y, MOUTH_Y)), bool(rng.uniform() < bank_share)) for _ in range(shots)]
    rows = []
    for speed in speeds:
        outcomes = [play_volley(guard, statue, serve, x_return, speed, aim_y, bank, spin)
                    for serve, aim_y, bank in draws]
        returned = len(outcomes) - outcomes.count("no_strike")
        goals = outcomes.count("goal")
        low, high = wilson_interval(goals, returned) if returned else (0.0, 1.0)
        rows.append({"speed": speed, "shots": shots, "returned": returned, "goals": goals,
                     "goal_share": goals / returned if returned else None, "goal_ci95": [low, high],
                     "outcomes": {k: outcomes.count(k) for k in sorted(set(outcomes))}})
        print(f"{speed:.1f} m/s volleys from x = {x_return:+.2f}: {goals}/{returned} goals [{low:.3f}, {high:.3f}] "
              f"({rows[-1]['outcomes']})", flush=True)
    return rows


def sweep(guard: AgentVersion, statue: AgentVersion, speeds: list[float], step_deg: float,
          spin: float = 0.0) -> list[dict]:
    """Every ``step_deg`` degrees from each of SWEEP_STARTS at each speed: the directions (degrees) that scored."""
    angles = np.arange(-SWEEP_MAX_DEG, SWEEP_MAX_DEG + 1e-9, step_deg)
    rows = []
    for speed in speeds:
        for start in SWEEP_STARTS:
            scored = [float(a) for a in angles
                      if play_shot(guard, statue, start, speed * np.array([np.cos(np.radians(a)),
                                                                           np.sin(np.radians(a))]),
                                        spin) == "goal"]
            rows.append({"speed": speed, "start": list(start), "shots": len(angles), "goal_directions": scored})
            print(f"{speed:.1f} m/s from ({start[0]:+.2f}, {start[1]:+.2f}): {len(scored)}/{len(angles)} directions "
                  f"scored {scored}", flush=True)
    return rows


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--guard", default="guard", help="the defending version (default: guard)")
    parser.add_argument("--speeds", type=float, nargs="+", default=[1.0, 1.5, 2.0, 3.0, 4.0],
                        help="launch speeds in m/s (default: 1.0 1.5 2.0 3.0 4.0)")
    parser.add_argument("--shots", type=int, default=100, help="shots per speed (default: 100)")
    parser.add_argument("--bank", type=float, default=0.5, help="share of bank shots (default: 0.5)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the shots (default: 0)")
    parser.add_argument("--sweep", type=float, default=None, metavar="STEP",
                        help="sweep the directions every STEP degrees from fixed starts instead (default: off)")
    parser.add_argument("--volley", type=float, default=None, metavar="X",
                        help="return the defender's own strike at world x = X instead (default: off)")
    parser.add_argument("--spin", type=float, default=0.0, metavar="OMEGA",
                        help="spin of every launched puck in rad/s (default: 0)")
    parser.add_argument("--json", default=None, help="also write the figures as JSON to this path")
    args = parser.parse_args(argv)
    if args.sweep is not None and args.volley is not None:
        parser.error("--sweep and --volley are two different experiments: give one")
    if args.volley is not None and not -0.9 <= args.volley <= -0.05:
        parser.error(f"--volley must be a world x on our half, in [-0.9, -0.05], got {args.volley}")
    guard, statue = resolve_participant(args.guard), resolve_participant("statue")
    if args.sweep is not None:
        if args.sweep <= 0:
            parser.error(f"--sweep must be a positive step in degrees, got {args.sweep}")
        figures = {"guard": args.guard, "sweep_deg": args.sweep, "spin": args.spin,
                   "rows": sweep(guard, statue, args.speeds, args.sweep, args.spin)}
        if args.json:
            Path(args.json).write_text(json.dumps(figures, indent=1))
        return figures
    if args.volley is not None:
        figures = {"guard": args.guard, "seed": args.seed, "bank_share": args.bank, "volley_x": args.volley,
                   "spin": args.spin, "rows": volleys(guard, statue, args.speeds, args.shots, args.seed, args.bank,
                                                      args.volley, args.spin)}
        if args.json:
            Path(args.json).write_text(json.dumps(figures, indent=1))
        return figures
    shots = launch_directions(args.shots, args.seed, args.bank)
    rows = []
    for speed in args.speeds:
        goals = {"direct": 0, "bank": 0}
        counts = {"direct": 0, "bank": 0}
        for start, direction, kind in shots:
            counts[kind] += 1
            goals[kind] += play_shot(guard, statue, start, speed * direction, args.spin) == "goal"
        total = goals["direct"] + goals["bank"]
        low, high = wilson_interval(total, len(shots))
        rows.append({"speed": speed, "shots": len(shots), "goals": total, "goal_share": total / len(shots),
                     "goal_ci95": [low, high], "direct": [goals["direct"], counts["direct"]],
                     "bank": [goals["bank"], counts["bank"]]})
        print(f"{speed:.1f} m/s: {total}/{len(shots)} goals {total / len(shots):.3f} [{low:.3f}, {high:.3f}] "
              f"(direct {goals['direct']}/{counts['direct']}, bank {goals['bank']}/{counts['bank']})", flush=True)
    figures = {"guard": args.guard, "seed": args.seed, "bank_share": args.bank, "spin": args.spin, "rows": rows}
    if args.json:
        Path(args.json).write_text(json.dumps(figures, indent=1))
    return figures


if __name__ == "__main__":
    main()
