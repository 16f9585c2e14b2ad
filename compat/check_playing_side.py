"""CI check: every shipped agent version plays on the reference framework's pins (MuJoCo 3.1.1, numpy 1.26).

    .venv/bin/python compat/check_playing_side.py [--venv .venv-compat] [--steps 300] [--match-steps 500]

The playing side (the versions' agents, the skills, the ATACOM controller, the robot-only model and ``env_info``)
runs in the compatibility venv, in a child process (``compat/agent_server.py``). The world stays in this process
(the main venv): its scene uses MuJoCo features that 3.1.1 lacks (joint ``actuatorgravcomp``, the ``contact``
sensor, actuator and sensor histories), see docs/atacom.md. Each observation of the real world goes to the child
and its command comes back and drives the world, so every version plays closed-loop: ``--steps`` steps of each task
(hit, defend, prepare; episodes restart as they end) and a ``--match-steps`` match against the statue.

It fails (exit 1) when the child raises, a command is not finite or has the wrong shape, the child's ``env_info``
differs from this process's, or a command differs by more than ``--tolerance`` from the one the same version built
here (main venv) computes from the same observation. It prints the largest such difference and the child's
draw_action times, the first step of each episode apart.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402

from agent.versions import AgentVersion, build_agent, registered_versions  # noqa: E402
from arena.agents import HoldAgent  # noqa: E402
from arena.control import expected_shape  # noqa: E402
from arena.env_info import build_env_info, default_env_name  # noqa: E402
from arena.match import LocalPlayer, play_match  # noqa: E402
from arena.specs import robot_spec  # noqa: E402
from arena.tasks import TASK_NAMES  # noqa: E402
from compat.agent_server import plain_summary  # noqa: E402

TASKS = ("hit", "defend", "prepare")
ROBOT = "iiwa14"
#: largest accepted |command on the pins - command in the main venv| (rad, rad/s). Rounding differences of the two
#: stacks grow in a few ill-conditioned moments: measured 9e-8 over this script's default runs and 1.5e-4 over 6000
#: steps per version (aggressive, a hit during prepare); a playing-side bug on the old pins shows as far more
DEFAULT_TOLERANCE = 1e-3
#: a child that answers nothing for this long is stuck (a first draw_action takes ~10 ms)
ANSWER_TIMEOUT_S = 60.0


class CompatError(RuntimeError):
    """The playing side failed on the compatibility pins."""


def _plain(value: Any) -> Any:
    """JSON round trip: the form in which the child's env_info summary arrives (tuples become lists)."""
    return json.loads(json.dumps(value))


class AgentChild:
    """The compatibility venv's ``agent_server.py``, one JSON request and answer per line."""

    def __init__(self, python: Path) -> None:
        if not python.is_file():
            raise CompatError(f"no compatibility venv python at {python}: run `make compat-setup` first")
        env = dict(os.environ, PYTHONPATH=str(ROOT))
        self.process = subprocess.Popen([str(python), str(ROOT / "compat" / "agent_server.py")], cwd=ROOT, env=env,
                                        stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, bufsize=1)

    def request(self, op: str, **fields: Any) -> dict[str, Any]:
        assert self.process.stdin is not None and self.process.stdout is not None
        self.process.stdin.write(json.dumps({"op": op, **fields}) + "\n")
        self.process.stdin.flush()
        line = self.process.stdout.readline()
        if not line:
            raise CompatError(f"the compatibility child exited (code {self.process.wait(ANSWER_TIMEOUT_S)}) on {op!r}")
        answer = json.loads(line)
        if not answer.pop("ok"):
            raise CompatError(f"{op!r} failed on the compatibility pins:\n{answer['error']}")
        return answer

    def close(self) -> None:
        if self.process.poll() is None:
            assert self.process.stdin is not None
            self.process.stdin.write(json.dumps({"op": "close"}) + "\n")
            self.process.stdin.close()
            try:
                self.process.wait(ANSWER_TIMEOUT_S)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()


@dataclass
class Figures:
    """What one version's runs measured."""

    steps: int = 0
    max_difference: float = 0.0
    first_step_ms: list[float] = field(default_factory=list)
    other_step_ms: list[float] = field(default_factory=list)


class ShadowedPlayer:
    """A match player (``reset``/``act``) whose commands come from the child; the same version built here computes
    its command from the same observation, for the comparison."""

    def __init__(self, child: AgentChild, shadow: Any, shape: tuple[int, ...], figures: Figures,
                 tolerance: float, label: str) -> None:
        self.child, self.shadow, self.shape, self.figures = child, shadow, shape, figures
        self.tolerance, self.label = tolerance, label
        self.first = True

    def reset(self) -> None:
        self.child.request("reset")
        self.shadow.reset()
        self.first = True

    def act(self, observation: np.ndarray) -> tuple[np.ndarray, float]:
        answer = self.child.request("act", obs=np.asarray(observation, dtype=float).tolist())
        action = np.asarray(answer["action"], dtype=float)
        if action.shape != self.shape:
            raise CompatError(f"{self.label}: command shape {action.shape}, expected {self.shape}")
        if not np.isfinite(action).all():
            raise CompatError(f"{self.label}: non-finite command {action.tolist()} at step {self.figures.steps}")
        reference = np.asarray(self.shadow.draw_action(np.array(observation, dtype=float)), dtype=float)
        difference = float(np.abs(action - reference).max())
        if difference > self.tolerance:
            raise CompatError(f"{self.label}: command differs from the main venv's by {difference:.3e} at step "
                              f"{self.figures.steps} (tolerance {self.tolerance:g})")
        figures = self.figures
        figures.max_difference = max(figures.max_difference, difference)
        figures.steps += 1
        (figures.first_step_ms if self.first else figures.other_step_ms).append(answer["seconds"] * 1e3)
        self.first = False
        return action, answer["seconds"]


def _build(child: AgentChild, version: AgentVersion, env: dict[str, Any], env_info_here: dict) -> Any:
    """Build the version in the child and here; check that both env_infos agree on their plain keys."""
    answer = child.request("build", version=version.name, env=env)
    here = _plain(plain_summary(env_info_here))
    if answer["summary"] != here:
        differing = sorted(k for k in set(here) | set(answer["summary"]) if here.get(k) != answer["summary"].get(k))
        raise CompatError(f"{version.name}: env_info on the pins differs from the main venv's in {differing}")
    return build_agent(version, env_info_here)


def play_tasks(child: AgentChild, version: AgentVersion, steps: int, tolerance: float, figures: Figures) -> None:
    shape = expected_shape(version.interpolation_order, robot_spec(ROBOT).n_joints)
    for task in TASKS:
        env = gym.make(TASK_NAMES[task], robot=ROBOT, observation="challenge").unwrapped
        world = env.world
        env_args = {"kind": ROBOT, "n_robots": world.n_robots, "orders": list(world.interpolation_orders),
                    "env_name": env.env_name, "robot_id": 1}
        shadow = _build(child, version, env_args, env.env_info())
        player = ShadowedPlayer(child, shadow, shape, figures, tolerance, f"{version.name} on {task}")
        episode = 0
        env.reset(seed=episode)
        player.reset()
        for _ in range(steps):
            action, _ = player.act(env.last_raw_observation)
            _, _, terminated, truncated, _ = env.step(action.reshape(-1))
            if terminated or truncated:
                episode += 1
                env.reset(seed=episode)
                player.reset()
        env.close()


def play_short_match(child: AgentChild, version: AgentVersion, steps: int, tolerance: float,
                     figures: Figures) -> dict[str, Any]:
    orders = [version.interpolation_order, 3]
    env_args = {"kind": ROBOT, "n_robots": 2, "orders": orders, "env_name": default_env_name(ROBOT, 2),
                "robot_id": 1}
    env_info = build_env_info(robot_spec(ROBOT), 2, orders, env_args["env_name"], 1)
    shadow = _build(child, version, env_args, env_info)
    shape = expected_shape(version.interpolation_order, robot_spec(ROBOT).n_joints)
    player = ShadowedPlayer(child, shadow, shape, figures, tolerance, f"{version.name} in a match")
    statue = LocalPlayer(HoldAgent(build_env_info(robot_spec(ROBOT), 2, orders, env_args["env_name"], 2)))
    result = play_match((player, statue), steps=steps, seed=0, interpolation_orders=tuple(orders))
    if result.forfeit is not None:
        raise CompatError(f"{version.name}: forfeit in the match ({result.forfeit_reason})")
    return {"score": result.score, "penalty_points": result.penalty_points}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--venv", type=Path, default=ROOT / ".venv-compat", help="compatibility venv (.venv-compat)")
    parser.add_argument("--steps", type=int, default=300, help="steps of each task per version (300)")
    parser.add_argument("--match-steps", type=int, default=500, help="steps of the match per version (500)")
    parser.add_argument("--tolerance", type=float, default=DEFAULT_TOLERANCE,
                        help=f"largest accepted command difference to the main venv ({DEFAULT_TOLERANCE:g})")
    args = parser.parse_args(argv)
    if args.steps < 1 or args.match_steps < 1:
        parser.error("--steps and --match-steps must be positive")
    start = time.perf_counter()
    child = AgentChild(args.venv / "bin" / "python")
    try:
        pins = child.request("hello")
        print(f"playing side on mujoco {pins['mujoco']}, numpy {pins['numpy']}, scipy {pins['scipy']} "
              f"(world: this process, mujoco {__import__('mujoco').__version__}, numpy {np.__version__})")
        for name, version in registered_versions().items():
            figures = Figures()
            play_tasks(child, version, args.steps, args.tolerance, figures)
            match = play_short_match(child, version, args.match_steps, args.tolerance, figures)
            other = np.asarray(figures.other_step_ms)
            print(f"  {name}: {figures.steps} steps ({', '.join(TASKS)}, match score {match['score']}, penalties "
                  f"{match['penalty_points']}); commands finite, max |pins - main| {figures.max_difference:.1e}; "
                  f"draw_action first step mean {np.mean(figures.first_step_ms):.2f} ms "
                  f"(max {np.max(figures.first_step_ms):.2f}, {len(figures.first_step_ms)} episodes), "
                  f"others p99 {np.percentile(other, 99):.2f} ms")
    except CompatError as exc:
        print(f"compat: FAILED: {exc}", file=sys.stderr)
        return 1
    finally:
        child.close()
    print(f"compat: all shipped versions play on the pins ({time.perf_counter() - start:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
