"""One tournament game: two agent versions, each in its own process, playing :func:`arena.match.play_match`.

:func:`play_game` is the game function the runner calls (top-level, so worker processes can import it). The
home agent is agent 1 (at -x), the away agent agent 2. Any agent fault (build, exception, hard timeout, death,
invalid command) ends the game as a forfeit scored by :func:`tournament.results.forfeit_result`.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from agent.versions import AgentVersion, AgentVersionError, resolve_participant
from arena.match import MatchResult, play_match
from tournament.isolation import AgentFault, AgentProcess
from tournament.results import GameResult, forfeit_result, result_from_match
from tournament.schedule import GameSpec

#: hard limit for one reset/draw_action answer; beyond it the agent's process is killed and the game forfeited
HARD_TIMEOUT_S = 2.0
BUILD_TIMEOUT_S = 120.0
#: the tournament options a game passes on to :func:`run_match`
MATCH_OPTIONS = ("realism", "timeout_s")


def start_agent(version: AgentVersion, robot_id: int, timeout_s: float = HARD_TIMEOUT_S,
                build_timeout_s: float = BUILD_TIMEOUT_S) -> AgentProcess:
    """Verify the version's checkpoints and spawn its agent process without waiting for the build
    (``wait_ready()`` raises AgentFault('build') if it fails); a bad checkpoint raises AgentFault('build') here."""
    try:
        version.verify_checkpoints()
    except AgentVersionError as exc:
        raise AgentFault("build", str(exc)) from None
    process = AgentProcess(version.factory, version.isolation_request(robot_id), timeout_s=timeout_s,
                           build_timeout_s=build_timeout_s)
    return process.start(wait=False)


class ParticipantError(ValueError):
    """A participant cannot play: it cannot be resolved, imported or built from an ``env_info`` (one line)."""


def check_participants(names: Sequence[str], timeout_s: float = BUILD_TIMEOUT_S) -> None:
    """Build each distinct participant once, the way a game does (resolved, checkpoints verified, built from robot
    1's ``env_info`` in its own process; all at the same time), before any game is played. Raises
    :class:`ParticipantError` naming the first that fails, with the last line of its error."""
    processes: list[tuple[str, AgentProcess]] = []
    try:
        for name in dict.fromkeys(names):
            try:
                version = resolve_participant(name)
            except AgentVersionError as exc:
                raise ParticipantError(str(exc).splitlines()[0]) from None
            try:
                processes.append((name, start_agent(version, 1, build_timeout_s=timeout_s)))
            except AgentFault as exc:
                raise ParticipantError(f"participant {name!r} cannot be built: {_last_line(exc.message)}") from None
        for name, process in processes:
            try:
                process.wait_ready()
            except AgentFault as exc:
                raise ParticipantError(f"participant {name!r} cannot be built: {_last_line(exc.message)}") from None
    finally:
        for _, process in processes:
            process.close()


def _last_line(message: str) -> str:
    """The line that says what went wrong (a traceback's last), for a one-line error."""
    lines = [line.strip() for line in message.strip().splitlines() if line.strip()]
    return lines[-1] if lines else message


def run_match(home: str, away: str, steps: int, seed: int, realism: str = "ideal", record: bool = False,
              timeout_s: float = HARD_TIMEOUT_S) -> tuple[MatchResult | None, str | None, str]:
    """Play home vs away with process isolation. Returns (match result or None, failed side or None, reason).

    A failure to build an agent returns no match result; a fault during play returns the match up to the fault.
    """
    versions = [resolve_participant(home), resolve_participant(away)]
    processes: list[AgentProcess] = []
    try:
        for robot_id, version in enumerate(versions, start=1):  # both agents build at the same time
            try:
                processes.append(start_agent(version, robot_id, timeout_s))
            except AgentFault as exc:
                return None, ("home" if robot_id == 1 else "away"), f"{exc.kind}: {exc.message}"
        for robot_id, process in enumerate(processes, start=1):
            try:
                process.wait_ready()
            except AgentFault as exc:
                return None, ("home" if robot_id == 1 else "away"), f"{exc.kind}: {exc.message}"
        players = (processes[0], processes[1])  # AgentProcess speaks the match's player protocol
        result = play_match(players, steps=steps, seed=seed, realism=realism, record=record,
                            interpolation_orders=(versions[0].interpolation_order, versions[1].interpolation_order))
        failed = None if result.forfeit is None else ("home" if result.forfeit == 1 else "away")
        return result, failed, result.forfeit_reason
    finally:
        for p in processes:
            p.close()


def play_game(spec: GameSpec) -> GameResult:
    """The tournament's game function. ``spec.options`` may set :data:`MATCH_OPTIONS` ('realism', 'timeout_s');
    those it leaves out take :func:`run_match`'s defaults."""
    started = time.perf_counter()
    options: dict[str, Any] = {key: spec.options[key] for key in MATCH_OPTIONS if key in spec.options}
    match, failed, reason = run_match(spec.home, spec.away, spec.steps, spec.seed, **options)
    wall = time.perf_counter() - started
    if match is None:
        name = spec.home if failed == "home" else spec.away
        return forfeit_result(spec.index, spec.home, spec.away, name, reason, wall_s=wall,
                              events=[{"step": 0, "kind": "forfeit", "agent": name, "reason": reason}])
    match.events.append({"kind": "summary", "faults": match.faults, "overruns": match.overruns,
                         "goals": match.goals, "violations": match.violations, "steps": match.steps})
    match.wall_s = wall
    return result_from_match(spec.index, spec.home, spec.away, match)


def save_recording(match: MatchResult, directory: str | Path, meta: dict[str, Any]) -> Path:
    """Write a match's recorded states and its log to ``directory`` (for ``airhockey replay``)."""
    import json

    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    if match.recording is not None:
        np.save(directory / "states.npy", match.recording)
    with open(directory / "match.json", "w") as fh:
        json.dump({**meta, **match.summary()}, fh, indent=1, default=float)
    return directory
