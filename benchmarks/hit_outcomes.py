"""Why hits fail: outcome counts of a hit-skill agent on the hit task (iiwa14, with the moving opponent).

    python benchmarks/hit_outcomes.py [--agent VERSION | --factory agent.hierarchical:build_agent] [--episodes 200]
                                      [--seed 0] [--realism ideal] [--hit '{"hit_speed": 1.2}'] [--params '{...}']
                                      [--workers 1] [--json PATH]

Each episode is one of the evaluation's hit outcomes (``arena.tasks.evaluation.episode_outcome``, the same rules as
``airhockey evaluate``): scored; no_contact; blocked (the opponent's mallet touched the puck after our hit); wide (the
puck reached the far end rim beside the goal); timed_out (hit, but none of these by the end of the episode); other (it
left the table elsewhere, or turned back without reaching the far end rim).

Also prints the shot speeds: the puck's speed ``SHOT_SPEED_STEPS`` (3) control steps after our first contact of each
episode (whichever skill made it), their p10, median, p90 and max and the share at or above ``FAST_SHOT_SPEED``
(1.5 m/s), with the share of those shots on target (``arena.match.shot_on_target`` of the puck state at that step:
it reaches the goal mouth if nothing touches it), our mallet's median speed over the step of that contact and
the penalty points by kind (``arena.penalties.PenaltyAccount``,
as ``airhockey evaluate`` counts them). Then, for the first strike of each episode (recorded by a subclass of the hit
skill), the share scored by what started it (aligned, a puck closing in, late), by the puck's speed then (rolling:
>= 0.15 m/s) and by shot kind, and what each group's episodes ended as. Last, for the direct shots of the hit
skill that left at >= 0.8 m/s, the strike's physics: the shot speed fitted as a + b * (the puck's velocity along the
shot line just before the contact), and the direction error (degrees, from the shot line at the aimed goal point)
fitted as a + b * (its velocity across the line), with the residual spread.

``--hit`` overrides the hit skill's parameters (a JSON mapping), e.g. to compare strike speeds; ``--params`` any
section. ``--agent`` plays a shipped version (a name or a version YAML; its checkpoints verified) or a
``module:function`` agent instead of the factory's defaults; the overrides apply on top of the version's params. For
a residual hit the launches recorded are those of the script under it (the residual corrects its actions, not when
it strikes).
"""

from __future__ import annotations

import argparse
import collections
import json
import math
import multiprocessing as mp
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

if not __package__:  # run as a script: benchmarks/arena.py would shadow the arena package, so the root goes first
    sys.path[0] = str(Path(__file__).resolve().parents[1])

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402

import arena.tasks  # noqa: E402,F401  (registers the task ids)
from agent.versions import resolve_participant  # noqa: E402
from arena.agents import load_factory  # noqa: E402
from arena.match import shot_on_target  # noqa: E402
from arena.penalties import PenaltyAccount  # noqa: E402
from arena.specs import BASE_X, CONTROL_DT  # noqa: E402
from arena.tasks.evaluation import (  # noqa: E402
    CHUNK,
    TASK_NAMES,
    OutcomeTracker,
    draw_initial_states,
    episode_outcome,
)
from policies.geometry import GOAL  # noqa: E402
from policies.hit import HitSkill, StrikeTrigger  # noqa: E402

#: a shot's speed is the puck's speed this many control steps after our first contact (the stroke has let go of it)
SHOT_SPEED_STEPS = 3
#: the speed of the shots counted apart as fast (m/s): issue 31 found none of ours at or above it
FAST_SHOT_SPEED = 1.5


def shot_speed_quantiles(speeds: Sequence[float], fast: float = FAST_SHOT_SPEED) -> dict[str, float | int | None]:
    """The shot speeds' ``shots`` (their count), ``p10``, ``median``, ``p90`` (numpy's linear percentiles), ``max``
    and ``fast_share`` (the share at or above ``fast`` m/s, also given as ``fast``); the figures are None without
    shots."""
    a = np.asarray(speeds, dtype=float)
    if a.size == 0:
        return {"shots": 0, "p10": None, "median": None, "p90": None, "max": None, "fast": fast, "fast_share": None}
    p10, median, p90 = (float(v) for v in np.percentile(a, [10, 50, 90]))
    return {"shots": int(a.size), "p10": p10, "median": median, "p90": p90, "max": float(a.max()), "fast": fast,
            "fast_share": float(np.mean(a >= fast))}


@dataclass
class HitRun:
    """What :func:`classify` measured over its episodes."""

    #: episodes per outcome (``arena.tasks.evaluation.OUTCOMES["hit"]``, only those that happened)
    outcomes: collections.Counter = field(default_factory=collections.Counter)
    #: per episode with a contact: the shot speed (m/s, see SHOT_SPEED_STEPS) and whether it was on target
    speeds: list[float] = field(default_factory=list)
    on_target: list[bool] = field(default_factory=list)
    #: the speeds of those first contacts that were the hit skill's strokes (not a prepare's push or a home's touch):
    #: what the strike itself delivers, beside ``speeds``, which issue 31's bar counts
    strike_speeds: list[float] = field(default_factory=list)
    #: per episode with a contact: our mallet's mean planar speed over the control step of that contact (m/s; what
    #: the stroke reached, against what it was asked)
    mallet_speeds: list[float] = field(default_factory=list)
    #: first strikes by group: group -> [strikes, scored]
    strikes: dict[str, list[int]] = field(default_factory=dict)
    #: the episodes' outcomes by first-strike group: group -> outcome -> episodes (what the strikes that did not
    #: score became)
    strike_outcomes: dict[str, collections.Counter] = field(default_factory=dict)
    #: the hit skill's direct shots: contact records with ``v_after`` (for :func:`strike_physics`)
    contacts: list[dict] = field(default_factory=list)
    #: penalty points of the episodes, step times included
    penalties: PenaltyAccount = field(default_factory=PenaltyAccount)
    step_seconds: list[float] = field(default_factory=list)

    @property
    def episodes(self) -> int:
        return sum(self.outcomes.values())

    def merge(self, other: HitRun) -> None:
        """Add the episodes of ``other`` (a later range of the same run) to these."""
        self.outcomes.update(other.outcomes)
        self.speeds += other.speeds
        self.on_target += other.on_target
        self.strike_speeds += other.strike_speeds
        self.mallet_speeds += other.mallet_speeds
        for group, (n, k) in other.strikes.items():
            mine = self.strikes.setdefault(group, [0, 0])
            mine[0] += n
            mine[1] += k
        for group, counts in other.strike_outcomes.items():
            self.strike_outcomes.setdefault(group, collections.Counter()).update(counts)
        self.contacts += other.contacts
        self.penalties.merge(other.penalties)
        self.step_seconds += other.step_seconds

    @property
    def on_target_share(self) -> float | None:
        """The share of the shots that were on target (None without shots)."""
        return float(np.mean(self.on_target)) if self.on_target else None


class LaunchRecordingHit(HitSkill):
    """The hit skill, keeping what started its last stroke (``launch``: the trigger and the shot kind)."""

    def __init__(self, skill: HitSkill) -> None:
        super().__init__(skill.p)
        self.launch: tuple[StrikeTrigger, str] | None = None

    def _start_strike(self, trigger: StrikeTrigger) -> None:
        self.launch = (trigger, self.shot.kind if self.shot is not None else "direct")
        super()._start_strike(trigger)


def _strike_group(launch: tuple[StrikeTrigger, str], puck_speed: float) -> list[str]:
    trigger, kind = launch
    cause = "aligned" if trigger.aligned else "closing" if trigger.closing else "late"
    return [cause, "rolling" if puck_speed >= 0.15 else "slow", kind]


def _contact_record(env: gym.Env, hit_skill: object, v_before: np.ndarray) -> dict | None:
    """The hit skill's direct shot at the first contact: the shot line (robot frame) and the puck velocity before."""
    shot = getattr(hit_skill, "shot", None)
    if shot is None or shot.kind != "direct" or getattr(hit_skill, "phase", "") not in ("strike", "follow"):
        return None
    pos = env.world.puck_state()[0][:2] + np.array([BASE_X, 0.0])
    d = GOAL + np.array([0.0, shot.aim_y]) - pos
    return {"d": d / np.linalg.norm(d), "v_before": v_before}


def strike_physics(records: list[dict]) -> str:
    """The fits of the docstring over (contact record, velocity 3 steps after) pairs."""
    rows = []
    for rec in records:
        d, vb, v = rec["d"], rec["v_before"], rec["v_after"]
        speed = float(np.linalg.norm(v))
        if speed < 0.8:
            continue
        err = np.degrees(np.arctan2(d[0] * v[1] - d[1] * v[0], float(d @ v)))
        rows.append((float(vb @ d), float(d[0] * vb[1] - d[1] * vb[0]), speed, float(err)))
    if len(rows) < 3:
        return "strike physics: too few direct strikes"
    a = np.asarray(rows)
    out = []
    for x, y, what, unit in ((a[:, 0], a[:, 2], "speed after", "m/s"), (a[:, 1], a[:, 3], "direction error", "deg")):
        design = np.c_[np.ones(len(x)), x]
        coef = np.linalg.lstsq(design, y, rcond=None)[0]
        out.append(f"{what} = {coef[0]:.3f} {coef[1]:+.3f} * v_{'along' if unit == 'm/s' else 'across'} "
                   f"(residual std {np.std(y - design @ coef):.3f} {unit})")
    return f"strike physics ({len(a)} direct strikes): " + "; ".join(out)


def step_time_quantiles(seconds: Sequence[float]) -> dict[str, float]:
    """p50, p99 and max of the agent's step times, in ms (nan without steps)."""
    if not seconds:
        return {"p50": math.nan, "p99": math.nan, "max": math.nan}
    ms = 1000.0 * np.asarray(seconds, dtype=float)
    return {"p50": float(np.percentile(ms, 50)), "p99": float(np.percentile(ms, 99)), "max": float(ms.max())}


def merged_params(base: dict, overrides: dict) -> dict:
    """``base`` with ``overrides`` applied section by section (nested mappings merged, other values replaced)."""
    out = dict(base)
    for key, value in overrides.items():
        out[key] = merged_params(out[key], value) if isinstance(value, dict) and isinstance(out.get(key), dict) \
            else value
    return out


def _recording_hit(agent: object) -> HitSkill | None:
    """Swap the agent's scripted hit (under a residual hit: the script it corrects) for one that records its
    launches, with the same params; returns it, or None where no scripted hit plays."""
    skill = getattr(agent, "skills", {}).get("hit")
    if isinstance(skill, HitSkill):
        recording = agent.skills["hit"] = LaunchRecordingHit(skill)
        return recording
    if isinstance(getattr(skill, "scripted", None), HitSkill):
        recording = skill.scripted = LaunchRecordingHit(skill.scripted)
        return recording
    return None


def classify(factory: str, episodes: int, seed: int, realism: str, hit: dict,
             params: dict | None = None, agent_spec: str | None = None, workers: int = 1) -> HitRun:
    """Play the hit task's evaluation episodes of ``seed`` (iiwa14, the moving opponent) with the factory's agent
    (or ``agent_spec``'s: a version name, version YAML or ``module:function``), ``params`` and then ``hit`` (the
    hit skill's section) applied on top of its params. ``workers`` > 1 plays ranges of the episodes in that many
    spawned processes, each with its own agent (every episode starts from the agent's reset, so the figures are
    those of one process; only the step times share the cores)."""
    if not isinstance(workers, int) or workers < 1:
        raise ValueError(f"workers must be a positive int, got {workers!r}")
    states = draw_initial_states("hit", "iiwa14", episodes, seed)
    if workers == 1 or episodes == 1:
        return _classify_range(factory, seed, realism, hit, params, agent_spec, states, 0)
    if agent_spec is not None:
        resolve_participant(agent_spec).verify_checkpoints()  # fail early in the parent
    size = min(CHUNK, -(-episodes // workers))
    jobs = [(factory, seed, realism, hit, params, agent_spec, states[start:start + size], start)
            for start in range(0, episodes, size)]
    with mp.get_context("spawn").Pool(min(workers, len(jobs))) as pool:
        parts = pool.starmap(_classify_range, jobs)
    run = parts[0]
    for part in parts[1:]:
        run.merge(part)
    return run


def _classify_range(factory: str, seed: int, realism: str, hit: dict, params: dict | None, agent_spec: str | None,
                    states: Sequence, first: int) -> HitRun:
    """:func:`classify` of the episodes ``first``, ``first`` + 1, ... of ``seed``, from their initial ``states``."""
    env = gym.make(TASK_NAMES["hit"], robot="iiwa14", observation="challenge",
                   realism=realism).unwrapped
    overrides = dict(params or {})
    if hit:
        overrides = merged_params(overrides, {"skills": {"hit": hit}})
    if agent_spec is not None:
        version = resolve_participant(agent_spec)
        version.verify_checkpoints()
        factory, overrides = version.factory, merged_params(version.params, overrides)
    agent = load_factory(factory)(env.env_info(), **overrides)
    run = HitRun()
    strikes: dict[str, list[int]] = collections.defaultdict(lambda: [0, 0])  # group -> [strikes, scored]
    strike_outcomes: dict[str, collections.Counter] = collections.defaultdict(collections.Counter)
    recording = _recording_hit(agent)
    # the skill whose contact is the hit skill's own (a residual hit's contact is the residual's stroke)
    hit_skill = getattr(agent, "skills", {}).get("hit")
    tracker = OutcomeTracker(env)
    for i, state in enumerate(states, start=first):
        env.reset(seed=seed + i, options={"initial_state": state})
        obs = env.last_raw_observation
        agent.reset()
        tracker.reset()
        hit_step, steps, first_strike, contact, struck = None, 0, None, None, False
        if recording is not None:
            recording.launch = None
        while True:
            t0 = time.perf_counter()
            action = agent.draw_action(obs.copy())
            dt = time.perf_counter() - t0
            if first_strike is None and recording is not None and recording.launch is not None:
                first_strike = _strike_group(recording.launch, float(np.linalg.norm(env.world.puck_state()[1][:2])))
            v_before = env.world.puck_state()[1][:2].copy()
            mallet_before = env.world.mallet_position(1)[:2]
            _, _, terminated, truncated, info = env.step(np.asarray(action, dtype=float).reshape(-1))
            obs = env.last_raw_observation
            run.penalties.record_step(info["constraint_worst"], dt)
            run.step_seconds.append(dt)
            tracker.step(info)
            steps += 1
            if info["hit"] and hit_step is None:
                hit_step = steps
                run.mallet_speeds.append(float(np.linalg.norm(env.world.mallet_position(1)[:2] - mallet_before))
                                         / CONTROL_DT)
                if getattr(agent, "active", None) is hit_skill:
                    contact = _contact_record(env, recording, v_before)
                    struck = bool(getattr(hit_skill, "stroke_active", False)) or \
                        getattr(recording, "phase", "") in ("strike", "follow")
            if hit_step is not None and steps == hit_step + SHOT_SPEED_STEPS:
                position, velocity = env.world.puck_state()
                v_after = velocity[:2].copy()
                run.speeds.append(float(np.linalg.norm(v_after)))
                if struck:
                    run.strike_speeds.append(run.speeds[-1])
                run.on_target.append(shot_on_target((float(position[0]), float(position[1])),
                                                    (float(v_after[0]), float(v_after[1])), toward=2))
                if contact is not None:
                    run.contacts.append({**contact, "v_after": v_after})
            if terminated or truncated:
                break
        run.penalties.end_episode()
        kind = episode_outcome("hit", tracker.end(info, truncated))
        run.outcomes[kind] += 1
        for group in first_strike or ():
            strikes[group][0] += 1
            strikes[group][1] += kind == "scored"
            strike_outcomes[group][kind] += 1
    env.close()
    run.strikes = dict(strikes)
    run.strike_outcomes = dict(strike_outcomes)
    return run


def penalty_points(account: PenaltyAccount) -> dict[str, float]:
    """The account's points by kind and their ``total`` (as ``arena.tasks.evaluation.evaluate`` reports them)."""
    return {**account.points_by_kind(), "total": account.total_points}


def _rounded(figures: dict, digits: int = 3) -> dict:
    return {k: round(v, digits) if isinstance(v, float) else v for k, v in figures.items()}


def parse_overrides(hit: str, params: str) -> tuple[dict, dict]:
    """The ``--hit`` and ``--params`` options (JSON mappings of hit-skill and agent parameter overrides); a bad one
    exits with its reason."""
    try:
        hit_overrides, param_overrides = json.loads(hit), json.loads(params)
    except json.JSONDecodeError as exc:
        raise SystemExit(f"--hit / --params is not JSON: {exc}") from None
    if not isinstance(hit_overrides, dict) or not isinstance(param_overrides, dict):
        raise SystemExit("--hit and --params must be JSON mappings")
    return hit_overrides, param_overrides


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--factory", default="agent.hierarchical:build_agent")
    parser.add_argument("--agent", default=None,
                        help="a version name, version YAML file or module:function agent (instead of --factory)")
    parser.add_argument("--episodes", type=int, default=200)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--realism", default="ideal")
    parser.add_argument("--hit", default="{}", help="JSON mapping of hit-skill parameter overrides")
    parser.add_argument("--params", default="{}", help="JSON mapping of agent parameter overrides (any section)")
    parser.add_argument("--workers", type=int, default=1, help="processes playing ranges of the episodes")
    parser.add_argument("--json", default=None)
    args = parser.parse_args()
    hit, params = parse_overrides(args.hit, args.params)
    start = time.perf_counter()
    try:
        run = classify(args.factory, args.episodes, args.seed, args.realism, hit, params, args.agent, args.workers)
    except ValueError as exc:
        raise SystemExit(f"hit_outcomes: {exc}") from None
    shares = {k: round(v / args.episodes, 3) for k, v in sorted(run.outcomes.items())}
    median = round(float(np.median(run.speeds)), 2) if run.speeds else None
    quantiles = _rounded(shot_speed_quantiles(run.speeds))
    strike_quantiles = _rounded(shot_speed_quantiles(run.strike_speeds))
    on_target = None if run.on_target_share is None else round(run.on_target_share, 3)
    points = penalty_points(run.penalties)
    charged = {k: v for k, v in points.items() if v or k == "total"}
    who = args.agent or args.factory
    mallet = round(float(np.median(run.mallet_speeds)), 2) if run.mallet_speeds else None
    print(f"{who}: hit outcomes ({args.episodes} episodes, seed {args.seed}, {args.realism}): {shares}; "
          f"puck speed after our hit, median {median} m/s (our mallet at the contact {mallet} m/s); "
          f"{time.perf_counter() - start:.0f} s")
    if run.speeds:
        print(f"shot speeds ({quantiles['shots']} shots): p10 {quantiles['p10']:.2f}, median {quantiles['median']:.2f},"
              f" p90 {quantiles['p90']:.2f}, max {quantiles['max']:.2f} m/s; >= {FAST_SHOT_SPEED} m/s "
              f"{quantiles['fast_share']:.3f}; on target {on_target:.3f}; penalty points {charged}")
    else:
        print(f"shot speeds: no shots; penalty points {charged}")
    if run.strike_speeds:
        print(f"of them the hit skill's strokes ({strike_quantiles['shots']}): p10 {strike_quantiles['p10']:.2f}, "
              f"median {strike_quantiles['median']:.2f}, p90 {strike_quantiles['p90']:.2f}, max "
              f"{strike_quantiles['max']:.2f} m/s (the other first contacts are other skills' pushes and touches)")
    print("first strikes, scored/struck: " + ", ".join(f"{g} {k}/{n}" for g, (n, k) in sorted(run.strikes.items())))
    print("first strikes, outcomes: " + "; ".join(
        f"{g} " + " ".join(f"{kind} {n}" for kind, n in sorted(counts.items()))
        for g, counts in sorted(run.strike_outcomes.items())))
    print(strike_physics(run.contacts))
    step_ms = step_time_quantiles(run.step_seconds)
    print(f"agent step time (draw_action, {len(run.step_seconds)} steps): p50 {step_ms['p50']:.3f}, p99 "
          f"{step_ms['p99']:.3f}, max {step_ms['max']:.2f} ms (a property of this machine and its load)")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"agent": who, "episodes": args.episodes, "seed": args.seed, "realism": args.realism,
                       "workers": args.workers, "hit": hit,
                       "params": params, "outcomes": dict(run.outcomes), "puck_speed_median": median,
                       "first_strikes": run.strikes,
                       "first_strike_outcomes": {g: dict(c) for g, c in run.strike_outcomes.items()},
                       "shot_speed": quantiles, "strike_speed": strike_quantiles, "shots_on_target": on_target,
                       "mallet_speed_median": mallet, "step_time_ms": step_ms,
                       "penalty_points": points}, fh, indent=2)

if __name__ == "__main__":
    main()
