"""Why hits fail: outcome counts of a hit-skill agent on the hit task (iiwa14, with the moving opponent).

    python benchmarks/hit_outcomes.py [--agent VERSION | --factory agent.hierarchical:build_agent] [--episodes 200]
                                      [--seed 0] [--realism ideal] [--hit '{"hit_speed": 1.2}'] [--params '{...}']
                                      [--json PATH]

Each episode is one of the evaluation's hit outcomes (``arena.tasks.evaluation.episode_outcome``, the same rules as
``airhockey evaluate``): scored; no_contact; blocked (the opponent's mallet touched the puck after our hit); wide (the
puck reached the far end rim beside the goal); timed_out (hit, but none of these by the end of the episode); other (it
left the table elsewhere, or turned back without reaching the far end rim). Also prints the median puck speed 3 steps
after our first contact, and for the first strike of each episode (recorded by a subclass of the hit skill) the share
scored by what started it (aligned, a puck closing in, late), by the puck's speed then (rolling: >= 0.15 m/s) and by
shot kind. Last, for the direct shots of the hit skill that left at >= 0.8 m/s, the strike's physics: the puck speed 3
steps after the contact fitted as a + b * (the puck's velocity along the shot line just before it), and the direction
error (degrees, from the shot line at the aimed goal point) fitted as a + b * (its velocity across the line), with the
residual spread. ``--hit`` overrides the hit skill's parameters (a JSON mapping), e.g. to compare strike speeds;
``--params`` any section. ``--agent`` plays a shipped version (a name or a version YAML; its checkpoints verified)
instead of the factory's defaults; the overrides apply on top of the version's params. For a residual hit the launches
recorded are those of the script under it (the residual corrects its actions, not when it strikes).
"""

from __future__ import annotations

import argparse
import collections
import json
import sys
import time
from pathlib import Path

# benchmarks/arena.py would shadow the arena package: put the project root first on the path.
sys.path[0] = str(Path(__file__).resolve().parents[1])

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402

import arena.tasks  # noqa: E402,F401  (registers the task ids)
from agent.versions import resolve_participant  # noqa: E402
from arena.agents import load_factory  # noqa: E402
from arena.specs import BASE_X  # noqa: E402
from arena.tasks.evaluation import TASK_NAMES, OutcomeTracker, draw_initial_states, episode_outcome  # noqa: E402
from policies.geometry import GOAL  # noqa: E402
from policies.hit import HitSkill, StrikeTrigger  # noqa: E402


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
             params: dict | None = None, agent_spec: str | None = None) -> tuple[collections.Counter, list, dict, list]:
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
    outcomes: collections.Counter = collections.Counter()
    speeds = []
    strikes: dict[str, list[int]] = collections.defaultdict(lambda: [0, 0])  # group -> [strikes, scored]
    recording = _recording_hit(agent)
    # the skill whose contact is the hit skill's own (a residual hit's contact is the residual's stroke)
    hit_skill = getattr(agent, "skills", {}).get("hit")
    contacts: list[dict] = []
    tracker = OutcomeTracker(env)
    for i, state in enumerate(draw_initial_states("hit", "iiwa14", episodes, seed)):
        env.reset(seed=seed + i, options={"initial_state": state})
        obs = env.last_raw_observation
        agent.reset()
        tracker.reset()
        hit_step, steps, first_strike, contact = None, 0, None, None
        if recording is not None:
            recording.launch = None
        while True:
            action = agent.draw_action(obs.copy())
            if first_strike is None and recording is not None and recording.launch is not None:
                first_strike = _strike_group(recording.launch, float(np.linalg.norm(env.world.puck_state()[1][:2])))
            v_before = env.world.puck_state()[1][:2].copy()
            _, _, terminated, truncated, info = env.step(np.asarray(action, dtype=float).reshape(-1))
            obs = env.last_raw_observation
            tracker.step(info)
            steps += 1
            if info["hit"] and hit_step is None:
                hit_step = steps
                if getattr(agent, "active", None) is hit_skill:
                    contact = _contact_record(env, recording, v_before)
            if hit_step is not None and steps == hit_step + 3:
                v_after = env.world.puck_state()[1][:2].copy()
                speeds.append(float(np.linalg.norm(v_after)))
                if contact is not None:
                    contacts.append({**contact, "v_after": v_after})
            if terminated or truncated:
                break
        kind = episode_outcome("hit", tracker.end(info, truncated))
        outcomes[kind] += 1
        for group in first_strike or ():
            strikes[group][0] += 1
            strikes[group][1] += kind == "scored"
    return outcomes, speeds, dict(strikes), contacts


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--factory", default="agent.hierarchical:build_agent")
    parser.add_argument("--agent", default=None, help="a version name or version YAML file (instead of --factory)")
    parser.add_argument("--episodes", type=int, default=200)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--realism", default="ideal")
    parser.add_argument("--hit", default="{}", help="JSON mapping of hit-skill parameter overrides")
    parser.add_argument("--params", default="{}", help="JSON mapping of agent parameter overrides (any section)")
    parser.add_argument("--json", default=None)
    args = parser.parse_args()
    try:
        hit, params = json.loads(args.hit), json.loads(args.params)
    except json.JSONDecodeError as exc:
        raise SystemExit(f"--hit / --params is not JSON: {exc}") from None
    if not isinstance(hit, dict) or not isinstance(params, dict):
        raise SystemExit("--hit and --params must be JSON mappings")
    start = time.perf_counter()
    outcomes, speeds, strikes, contacts = classify(args.factory, args.episodes, args.seed, args.realism, hit, params,
                                                   args.agent)
    shares = {k: round(v / args.episodes, 3) for k, v in sorted(outcomes.items())}
    median = round(float(np.median(speeds)), 2) if speeds else None
    who = args.agent or args.factory
    print(f"{who}: hit outcomes ({args.episodes} episodes, seed {args.seed}, {args.realism}): {shares}; "
          f"puck speed after our hit, median {median} m/s; {time.perf_counter() - start:.0f} s")
    print("first strikes, scored/struck: " + ", ".join(f"{g} {k}/{n}" for g, (n, k) in sorted(strikes.items())))
    print(strike_physics(contacts))
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"agent": who, "episodes": args.episodes, "seed": args.seed, "realism": args.realism, "hit": hit,
                       "params": params, "outcomes": dict(outcomes), "puck_speed_median": median,
                       "first_strikes": strikes}, fh, indent=2)


if __name__ == "__main__":
    main()
