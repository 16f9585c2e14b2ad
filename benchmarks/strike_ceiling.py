"""The scripted ceiling: how fast can the scripted hit send the puck, and how accurately? A speed-accuracy curve.

    python benchmarks/strike_ceiling.py [--agent baseline] [--speeds 1.0 1.5 2.0 2.5 3.0 3.5] [--episodes 300]
                                        [--seed 0] [--realism ideal] [--hit '{"backoff": 0.3}'] [--workers 1]
                                        [--json PATH]

For each target speed (m/s, the puck's speed after the strike) the version's scripted hit skill is set to it
(:func:`strike_overrides`): ``shot_speed``, the puck speed the shot's timing assumes, is the target, and
``hit_speed``, the stroke's EE speed, is the target times the version's own ratio of the two (the baseline's 0.8 /
1.1: the stroke speed that sends a still puck off at the speed its timing assumes); for a planned strike (``strike:
planned``, the ``striker`` version) ``planned_speed`` in the same way (the striker's 2.5 / 2.6). ``--hit`` adds other
hit-skill overrides (e.g. a longer run-up, ``backoff``) at every speed. Every speed plays the same seeded hit-task
episodes (iiwa14, the moving opponent, ``--realism``) through ``benchmarks/hit_outcomes.py``'s ``classify``, so the
figures are the ones it prints: the delivered shot speed (the puck's speed 3 control steps after our first contact:
median, p90, max and the share at or above 1.5 m/s), our mallet's median speed over the step of that contact, the
share of those shots on target (they reach the goal mouth if nothing touches them), hit success (scored, with its 95 %
Wilson interval), the outcomes and the penalty points by kind. Where the arm cannot strike that fast (joint-velocity
bounds, ATACOM's constraints), the mallet and the puck stay below the target: the table shows it as it is.
``--workers`` plays the speeds in parallel processes.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

if not __package__:  # run as a script: benchmarks/arena.py would shadow the arena package, so the root goes first
    sys.path[0] = str(Path(__file__).resolve().parents[1])

from agent.hierarchical import validate_params  # noqa: E402
from agent.versions import HIERARCHICAL_FACTORY, resolve_participant  # noqa: E402
from arena.tasks.evaluation import wilson_interval  # noqa: E402
from benchmarks.hit_outcomes import (  # noqa: E402
    HitRun,
    classify,
    parse_overrides,
    penalty_points,
    shot_speed_quantiles,
)
from control.params import ParamError  # noqa: E402

#: the target puck speeds of issue 31's curve (m/s)
DEFAULT_SPEEDS = (1.0, 1.5, 2.0, 2.5, 3.0, 3.5)


def stroke_parameter(agent: str) -> str:
    """The hit-skill parameter that sets the version's stroke speed: ``hit_speed`` for the line stroke,
    ``planned_speed`` for the planned strike (``strike: planned``); the version must be a hierarchical one (its
    scripted hit is what is set)."""
    version = resolve_participant(agent)
    if version.factory != HIERARCHICAL_FACTORY:
        raise ValueError(f"{agent!r} plays {version.factory}, not the hierarchical agent: it has no scripted hit")
    return "planned_speed" if validate_params(version.params).skills["hit"].strike == "planned" else "hit_speed"


def stroke_ratio(agent: str) -> float:
    """The version's stroke speed per assumed puck speed (:func:`stroke_parameter` / ``shot_speed`` of its hit
    skill)."""
    hit = validate_params(resolve_participant(agent).params).skills["hit"]
    return getattr(hit, stroke_parameter(agent)) / hit.shot_speed


def strike_overrides(target: float, ratio: float, stroke: str = "hit_speed") -> dict[str, float]:
    """The hit skill's overrides that set its strike to ``target`` m/s: ``shot_speed`` (what its timing assumes) the
    target, the stroke's EE speed (the parameter ``stroke``) ``ratio`` times it."""
    return {stroke: ratio * target, "shot_speed": target}


def ceiling_row(target: float, hit: dict[str, Any], run: HitRun) -> dict[str, Any]:
    """One target's JSON-ready figures: the overrides played, the delivered shot speeds (``shot_speed``, see
    ``shot_speed_quantiles``), the share on target, success with its interval, outcomes, penalty points by kind (and
    total) and the agent's step times."""
    scored = run.outcomes.get("scored", 0)
    return {
        "target": target,
        "hit": hit,
        "episodes": run.episodes,
        "shot_speed": shot_speed_quantiles(run.speeds),
        "shots_on_target": run.on_target_share,
        "mallet_speed_median": float(np.median(run.mallet_speeds)) if run.mallet_speeds else None,
        "success_rate": scored / run.episodes,
        "success_ci95": list(wilson_interval(scored, run.episodes)),
        "outcomes": dict(sorted(run.outcomes.items())),
        "penalty_points": penalty_points(run.penalties),
        "deployability": run.penalties.deployability,
        "step_ms_p99": float(np.percentile(np.asarray(run.step_seconds) * 1e3, 99)) if run.step_seconds else None,
    }


def _play(job: tuple[str, float, dict[str, Any], int, int, str, dict[str, Any]]) -> dict[str, Any]:
    agent, target, hit, episodes, seed, realism, params = job
    start = time.perf_counter()
    row = ceiling_row(target, hit, classify(HIERARCHICAL_FACTORY, episodes, seed, realism, hit, params, agent))
    row["wall_s"] = time.perf_counter() - start
    return row


def strike_ceiling(agent: str = "baseline", speeds: Sequence[float] = DEFAULT_SPEEDS, episodes: int = 300,
                   seed: int = 0, realism: str = "ideal", hit: dict[str, Any] | None = None,
                   params: dict[str, Any] | None = None, workers: int = 1) -> list[dict[str, Any]]:
    """The curve: :func:`ceiling_row` per target speed, in the order of ``speeds``, each over the same ``episodes``
    of ``seed``; ``hit`` (other hit-skill overrides) and ``params`` (any section) apply at every speed."""
    ratio, stroke = stroke_ratio(agent), stroke_parameter(agent)
    jobs = []
    for target in speeds:
        overrides = {**(hit or {}), **strike_overrides(target, ratio, stroke)}
        try:  # an out-of-range speed fails here with the parameter's name, not in a worker
            validate_params({"skills": {"hit": overrides}})
        except ParamError as exc:
            raise ValueError(f"target {target} m/s: {exc}") from None
        jobs.append((agent, float(target), overrides, episodes, seed, realism, dict(params or {})))
    if workers <= 1 or len(jobs) == 1:
        return [_play(job) for job in jobs]
    with mp.get_context("spawn").Pool(min(workers, len(jobs))) as pool:
        return pool.map(_play, jobs)


def table(rows: Sequence[dict[str, Any]]) -> str:
    """The curve as a plain-text table, one line per target speed."""
    lines = [f"{'target':>6} {'stroke':>9} {'mallet':>6} {'shots':>5} {'median':>6} {'p90':>5} {'max':>5} "
             f"{'>=1.5':>5} {'on tgt':>6} {'success':>7}  penalty points"]
    for r in rows:
        q = r["shot_speed"]

        def fig(v: float | None, digits: int = 2) -> str:
            return "-" if v is None else f"{v:.{digits}f}"

        points = ", ".join(f"{k} {v:g}" for k, v in r["penalty_points"].items() if v or k == "total")
        stroke = r["hit"].get("hit_speed", r["hit"].get("planned_speed"))  # the line stroke's, or the planned one's
        lines.append(f"{r['target']:>6.2f} {fig(stroke, 3):>9} {fig(r['mallet_speed_median']):>6} "
                     f"{q['shots']:>5d} {fig(q['median']):>6} "
                     f"{fig(q['p90']):>5} {fig(q['max']):>5} {fig(q['fast_share'], 3):>5} "
                     f"{fig(r['shots_on_target'], 3):>6} {r['success_rate']:>7.3f}  {points}")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--agent", default="baseline", help="a hierarchical version: name or version YAML file")
    parser.add_argument("--speeds", type=float, nargs="+", default=list(DEFAULT_SPEEDS),
                        help="target puck speeds after the strike (m/s)")
    parser.add_argument("--episodes", type=int, default=300)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--realism", default="ideal")
    parser.add_argument("--hit", default="{}", help="JSON mapping of other hit-skill overrides, at every speed")
    parser.add_argument("--params", default="{}", help="JSON mapping of agent parameter overrides (any section)")
    parser.add_argument("--workers", type=int, default=1)
    parser.add_argument("--json", default=None)
    args = parser.parse_args()
    hit, params = parse_overrides(args.hit, args.params)
    if args.episodes < 1:
        raise SystemExit("--episodes must be positive")
    start = time.perf_counter()
    try:
        rows = strike_ceiling(args.agent, args.speeds, args.episodes, args.seed, args.realism, hit, params,
                              args.workers)
    except ValueError as exc:
        raise SystemExit(str(exc)) from None
    wall = time.perf_counter() - start
    print(f"{args.agent}: scripted strike ceiling, hit task ({args.episodes} episodes per speed, seed {args.seed}, "
          f"{args.realism}, stroke ratio {stroke_ratio(args.agent):.4f}); {wall:.0f} s")
    if args.json:  # first: a long run's figures are kept whatever the printing does
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        with open(args.json, "w") as fh:
            json.dump({"agent": args.agent, "episodes": args.episodes, "seed": args.seed, "realism": args.realism,
                       "hit": hit, "params": params, "stroke_ratio": stroke_ratio(args.agent), "wall_s": wall,
                       "targets": rows}, fh, indent=2)
            fh.write("\n")
    print(table(rows))


if __name__ == "__main__":
    main()
