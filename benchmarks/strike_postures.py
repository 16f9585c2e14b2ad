"""Writes the planned strike's posture table (``policies/data/strike_postures.json``): at each point of a grid of
puck centres over and around the hit zone, a fast strike posture (from benchmarks/strike_reach.py: the LP speed along
the shot toward the goal centre over the redundant postures with the mallet at the contact point; of the postures
within ``FLOOR_SHARE`` of the best one, or reaching ``SPEED_FLOOR``, the one nearest to the controller's settled
posture), its LP speed and the LP's joint velocities there.

    nice -n 19 python benchmarks/strike_postures.py [--out policies/data/strike_postures.json]

The grid covers world x -0.85 ... -0.10 and y 0 ... 0.45 in 0.05 m steps (16 x 10 points, wider than the hit task's
start region: pucks roll); the rows for y < 0 are the mirror images (``MIRROR``), so the table is symmetric. The
search is seeded and deterministic; about two minutes on one core.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from benchmarks.strike_reach import (  # noqa: E402
    MIRROR,
    ArmKinematics,
    _rounded,
    best_postures,
    contact_points,
    max_ee_speed,
    nearest_fast_postures,
    reach_bounds,
)
from policies.strike import STRIKE_TABLE  # noqa: E402

X_RANGE = (-0.85, -0.10)
Y_RANGE = (0.0, 0.45)
STEP = 0.05
#: each row's posture: the one nearest to the script posture (the controller's settled one) whose LP speed is at
#: least the smaller of this (m/s) and FLOOR_SHARE of the best posture's. Nearest, so that the approach changes the
#: posture little and neighbouring rows lie in one family (the best postures jump between families, and the
#: approach then chases a target that jumps by up to 2 rad between neighbouring cells).
SPEED_FLOOR = 2.3
FLOOR_SHARE = 0.97


def strike_postures(starts: int = 6, seed: int = 0, speed_floor: float = SPEED_FLOOR,
                    floor_share: float = FLOOR_SHARE) -> dict[str, Any]:
    """The table (JSON-ready): one row per grid point, both signs of y."""
    b = reach_bounds()
    kin = ArmKinematics()
    nx = round((X_RANGE[1] - X_RANGE[0]) / STEP) + 1
    ny = round((Y_RANGE[1] - Y_RANGE[0]) / STEP) + 1
    points = contact_points(b, nx, ny, X_RANGE, Y_RANGE)
    script_q, best_q, best_speed = best_postures(kin, b, points, starts, np.random.default_rng(seed))
    floors = [min(speed_floor, floor_share * s) for s in best_speed]
    chosen = nearest_fast_postures(kin, b, points, script_q, best_q, best_speed, floors, sweeps=1, mirror=False)
    rows = []
    for i, p in enumerate(points):
        q = chosen[i] if chosen[i] is not None else best_q[i]
        limit = max_ee_speed(kin, b, q, p.direction)
        dq, s = limit.dq, limit.speed
        rows.append({"puck_robot": _rounded(p.puck), "q": _rounded(q), "dq": _rounded(dq), "lp_speed": round(s, 4)})
        if p.puck[1] > 1e-9:
            rows.append({"puck_robot": _rounded(p.puck * [1.0, -1.0]), "q": _rounded(MIRROR * q),
                         "dq": _rounded(MIRROR * dq), "lp_speed": round(s, 4)})
    return {"robot": "iiwa14", "grid": {"world_x": list(X_RANGE), "world_y": list(Y_RANGE), "step": STEP},
            "starts": starts, "seed": seed, "speed_floor": speed_floor, "floor_share": floor_share, "rows": rows}


def main(argv: Sequence[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, default=STRIKE_TABLE, help="the table to write")
    parser.add_argument("--starts", type=int, default=6, help="seeded IK starts per point")
    parser.add_argument("--seed", type=int, default=0, help="seed of the IK starts")
    parser.add_argument("--speed-floor", type=float, default=SPEED_FLOOR, help="[m/s] see SPEED_FLOOR")
    parser.add_argument("--floor-share", type=float, default=FLOOR_SHARE, help="see FLOOR_SHARE")
    args = parser.parse_args(argv)
    t0 = time.perf_counter()
    table = strike_postures(args.starts, args.seed, args.speed_floor, args.floor_share)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(table, indent=0) + "\n")
    speeds = [r["lp_speed"] for r in table["rows"]]
    print(f"{len(speeds)} rows, LP speed min {min(speeds):.2f} median {float(np.median(speeds)):.2f} max "
          f"{max(speeds):.2f} m/s; {time.perf_counter() - t0:.0f} s -> {args.out}")


if __name__ == "__main__":
    main()
