"""A match between two agents on the two-robot scene, refereed by the challenge's tournament rules (docs/arena.md).

:class:`Referee` holds the rules and nothing else: given the world-frame puck state after each control step it
says what happened (goal, fault, stuck puck, puck off the table) and keeps the score, the faults and the fault
timer. :func:`play_match` runs the game: it steps the world, asks each player for its command (in its own frame),
enforces the 20 ms rule, keeps each agent's penalty points per 500-step block, applies the referee's resets and
writes an event log (the game's log: serves, rally ends, overruns, penalty blocks, MuJoCo's physics warnings).
Players are anything with ``reset()`` and ``act(obs) -> (action, seconds)``; an in-process
challenge-style agent is wrapped by :class:`LocalPlayer`, a process-isolated one comes from
``tournament.isolation``.

An agent that raises, hangs past its hard timeout, dies, or returns a non-finite or wrongly shaped command ends
the game at once: ``forfeit`` names it (1 or 2; 0 if both failed in the same step), the result goes to the
opponent (a draw if both failed), and the score stays as it was; how a league scores a forfeit is
``tournament.results.forfeit_result``'s business.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from arena.control import validate_action
from arena.penalties import MATCH_BLOCK_STEPS, MATCH_PENALTY_LIMIT, PenaltyAccount
from arena.realism import RealismProfile
from arena.render import Recorder
from arena.specs import CONTROL_DT, MALLET, PUCK, TABLE
from arena.world import AirHockeyWorld

DEFAULT_MATCH_STEPS = 45_000
FAULT_TIME_S = 15.0
FAULT_MIN_ABS_X = 0.15
FAULTS_PER_POINT = 3
STUCK_ABS_X = 0.15
STUCK_ABS_VX = 0.025
MAX_PUCK_SPEED = 100.0
STEP_TIME_LIMIT_S = 0.02
#: serve area of the reference (world x on the serving side, |y|)
SERVE_X = (0.2, 0.7)
SERVE_Y = TABLE.half_width - PUCK.radius - 2 * MALLET.radius  # 0.39105


class Player(Protocol):
    """What a match needs from an agent. A player may also offer ``request_action(obs)`` and
    ``collect_action() -> (action, seconds)``: the match then asks both players before waiting for either, so
    agents in separate processes think at the same time."""

    def reset(self) -> None: ...

    def act(self, observation: np.ndarray) -> tuple[np.ndarray, float]: ...


class AgentError(RuntimeError):
    """An agent failed during a match (raised, hung, died or returned a bad command)."""

    def __init__(self, agent: int, kind: str, message: str) -> None:
        super().__init__(f"agent {agent} {kind}: {message}")
        self.agent = agent
        self.kind = kind


class Forfeit(Exception):  # noqa: N818 - a game outcome, not an error of the match
    """One or both agents failed in the same step."""

    def __init__(self, errors: list[AgentError]) -> None:
        super().__init__("; ".join(str(e) for e in errors))
        self.errors = errors

    @property
    def agent(self) -> int:
        """1 or 2, or 0 if both failed."""
        return 0 if len(self.errors) == 2 else self.errors[0].agent


class LocalPlayer:
    """A challenge-style agent (``reset()``, ``draw_action(obs)``) run in this process, timed per step."""

    def __init__(self, agent: object) -> None:
        self.agent = agent

    def reset(self) -> None:
        self.agent.reset()

    def act(self, observation: np.ndarray) -> tuple[np.ndarray, float]:
        start = time.perf_counter()
        action = self.agent.draw_action(observation)
        return np.asarray(action, dtype=float), time.perf_counter() - start


@dataclass
class RefereeEvent:
    kind: str  # 'goal', 'fault', 'fault_point', 'stuck', 'out', 'serve'
    side: int  # the agent concerned (1 or 2): scorer, faulting side, serving side
    detail: str = ""


class Referee:
    """The tournament rules on the world-frame puck state, one control step at a time."""

    def __init__(self) -> None:
        self.score = [0, 0]
        self.faults = [0, 0]
        self.fault_timer = 0.0
        self._side = 0.0

    def serve(self, side: int, rng: np.random.Generator) -> tuple[float, float]:
        """A serve position (world x, y) on agent ``side``'s half; restarts the fault timer."""
        x = rng.uniform(*SERVE_X) * (-1.0 if side == 1 else 1.0)
        y = rng.uniform(-SERVE_Y, SERVE_Y)
        self.fault_timer = 0.0
        self._side = np.sign(x)
        return x, y

    def observe(self, position: np.ndarray, velocity: np.ndarray) -> RefereeEvent | None:
        """Judge one control step; returns the event that ends the rally (the caller re-serves), or None."""
        x, y = position[0], position[1]
        vx = velocity[0]
        if x > TABLE.half_length and abs(y) <= TABLE.goal_half_width:
            self.score[0] += 1
            return RefereeEvent("goal", 1)
        if x < -TABLE.half_length and abs(y) <= TABLE.goal_half_width:
            self.score[1] += 1
            return RefereeEvent("goal", 2)
        if (abs(x) > TABLE.half_length + 0.05 or abs(y) > TABLE.half_width + 0.05
                or np.linalg.norm(velocity[:2]) > MAX_PUCK_SPEED):
            return RefereeEvent("out", 0, f"x={x:.3f} y={y:.3f}")
        side = np.sign(x)
        if side != self._side:
            self._side = side
            self.fault_timer = 0.0
        self.fault_timer += CONTROL_DT
        if self.fault_timer > FAULT_TIME_S + 1e-9 and abs(x) >= FAULT_MIN_ABS_X:
            owner = 1 if x < 0 else 2
            self.faults[owner - 1] += 1
            if self.faults[owner - 1] % FAULTS_PER_POINT == 0:
                self.score[2 - owner] += 1
                return RefereeEvent("fault_point", owner, f"fault {self.faults[owner - 1]}")
            return RefereeEvent("fault", owner, f"fault {self.faults[owner - 1]}")
        if abs(x) < STUCK_ABS_X and abs(vx) < STUCK_ABS_VX:
            return RefereeEvent("stuck", 0)
        return None

    def next_serve_side(self, event: RefereeEvent, current: int) -> int:
        """Who serves after an event: after a goal the conceding side, after a fault the side that did not fault
        (both: the side other than ``event.side``); after a stuck or lost puck the same side again."""
        if event.kind in ("goal", "fault", "fault_point"):
            return 2 if event.side == 1 else 1
        return current

    @property
    def goals(self) -> list[int]:
        """Goals scored on the table, without the points from the opponent's faults."""
        return [self.score[0] - self.faults[1] // FAULTS_PER_POINT, self.score[1] - self.faults[0] // FAULTS_PER_POINT]


def decide_result(score: list[int], penalties: list[float]) -> str:
    """'home' (agent 1), 'away' (agent 2) or 'draw': a win needs the higher score and penalty <= 135."""
    if score[0] > score[1] and penalties[0] <= MATCH_PENALTY_LIMIT:
        return "home"
    if score[1] > score[0] and penalties[1] <= MATCH_PENALTY_LIMIT:
        return "away"
    return "draw"


@dataclass
class MatchResult:
    score: list[int]
    goals: list[int]
    faults: list[int]
    penalty_points: list[float]
    result: str
    steps: int
    #: None, the failing agent (1 or 2), or 0 if both failed in the same step
    forfeit: int | None = None
    forfeit_reason: str = ""
    overruns: list[int] = field(default_factory=lambda: [0, 0])
    violations: list[dict] = field(default_factory=list)
    events: list[dict] = field(default_factory=list)
    wall_s: float = 0.0
    recording: np.ndarray | None = None

    def summary(self) -> dict:
        """JSON-ready form without the recording."""
        return {k: v for k, v in self.__dict__.items() if k != "recording"}


def play_match(players: tuple[Player, Player], steps: int = DEFAULT_MATCH_STEPS, seed: int = 0,
               realism: str | RealismProfile = "ideal", record: bool = False,
               interpolation_orders: tuple[int | None, int | None] = (3, 3)) -> MatchResult:
    """Play one game of ``steps`` control steps between two players (agent 1 at -x, agent 2 at +x)."""
    if steps <= 0:
        raise ValueError(f"steps must be positive, got {steps}")
    rng = np.random.default_rng(seed)
    world = AirHockeyWorld("iiwa14", 2, interpolation_orders=interpolation_orders, realism=realism,
                           seed=int(rng.integers(2**31)))
    referee = Referee()
    accounts = [PenaltyAccount(), PenaltyAccount()]
    events: list[dict] = []
    overruns = [0, 0]
    recorder = Recorder() if record else None
    started = time.perf_counter()
    serve_side = 1 if rng.random() < 0.5 else 2
    last_actions: list[np.ndarray | None] = [None, None]
    step_seconds = [0.0, 0.0]

    def restart(side: int, step: int) -> None:
        x, y = referee.serve(side, rng)
        world.reset(puck_position=(x, y))
        for i, player in enumerate(players):
            try:
                player.reset()
            except Exception as exc:  # noqa: BLE001 - any agent failure is a forfeit
                raise AgentError(i + 1, "exception", f"reset: {exc}") from exc
        last_actions[0] = last_actions[1] = None
        events.append({"step": step, "kind": "serve", "side": side, "puck": [round(x, 4), round(y, 4)]})
        _log_physics_warnings(world, events)

    forfeit: int | None = None
    reason = ""
    step = 0
    split = [i for i, p in enumerate(players) if hasattr(p, "request_action") and hasattr(p, "collect_action")]
    try:
        restart(serve_side, 0)
        for step in range(steps):
            actions = []
            observations = [world.observe(1), world.observe(2)]
            answers = _collect(players, observations, split, world)
            failures = [a for a in answers if isinstance(a, AgentError)]
            if failures:
                raise Forfeit(failures)
            for i, (action, seconds) in enumerate(answers):
                if seconds > STEP_TIME_LIMIT_S and last_actions[i] is not None:
                    # The 20 ms rule: the previous command again, with its velocity row zeroed (still charged).
                    overruns[i] += 1
                    action = last_actions[i].copy()
                    if action.ndim == 2 and action.shape[0] >= 2:
                        action[1:] = 0.0
                    events.append({"step": step, "kind": "overrun", "agent": i + 1, "ms": round(seconds * 1e3, 2)})
                actions.append(action)
                step_seconds[i] = seconds
            world.step(actions, validated=True)  # both commands were validated in _collect
            _log_physics_warnings(world, events)
            last_actions = [np.array(a, dtype=float) for a in actions]
            for i in range(2):
                accounts[i].record_step(world.constraint_worst(i + 1), step_seconds[i])
                if accounts[i].open_steps >= MATCH_BLOCK_STEPS:
                    _close_block(accounts[i], i + 1, step, events)
            if recorder is not None:
                recorder.capture(world.data)
            pos, vel = world.puck_state()
            event = referee.observe(pos, vel)
            if event is not None:
                events.append({"step": step, "kind": event.kind, "side": event.side, "detail": event.detail,
                               "score": list(referee.score)})
                serve_side = referee.next_serve_side(event, serve_side)
                restart(serve_side, step + 1)
        step = steps
    except (Forfeit, AgentError) as exc:
        forfeit, reason = exc.agent, str(exc)
        events.append({"step": step, "kind": "forfeit", "agent": forfeit, "reason": reason})
    for i in range(2):
        if accounts[i].open_steps:
            _close_block(accounts[i], i + 1, step, events)
    penalties = [a.total_points for a in accounts]
    score, goals = list(referee.score), referee.goals
    if forfeit is None:
        result = decide_result(score, penalties)
    else:
        result = {0: "draw", 1: "away", 2: "home"}[forfeit]
    return MatchResult(
        score=score, goals=goals, faults=list(referee.faults), penalty_points=penalties, result=result,
        steps=step, forfeit=forfeit, forfeit_reason=reason, overruns=overruns,
        violations=[a.report()["kinds"] for a in accounts], events=events,
        wall_s=time.perf_counter() - started,
        recording=recorder.as_array() if recorder is not None else None,
    )


def _collect(players: tuple[Player, Player], observations: list[np.ndarray], split: list[int],
             world: AirHockeyWorld) -> list[tuple[np.ndarray, float] | AgentError]:
    """Each player's validated (command, seconds) for its observation, or the AgentError it caused. Players that
    can be asked without waiting are asked first, so that they think at the same time."""
    answers: list[tuple[np.ndarray, float] | AgentError | None] = [None, None]
    for i in split:
        try:
            players[i].request_action(observations[i])
        except Exception as exc:  # noqa: BLE001 - isolation layer faults and in-process errors alike
            answers[i] = _agent_error(i, exc)
    for i, player in enumerate(players):
        if answers[i] is not None:
            continue
        try:
            action, seconds = player.collect_action() if i in split else player.act(observations[i])
        except Exception as exc:  # noqa: BLE001
            answers[i] = _agent_error(i, exc)
            continue
        try:
            order = world.robots[i].controller.order
            answers[i] = (validate_action(action, order, world.spec.n_joints), float(seconds))
        except ValueError as exc:
            answers[i] = AgentError(i + 1, "invalid_action", str(exc))
    return answers  # type: ignore[return-value]


def _log_physics_warnings(world: AirHockeyWorld, events: list[dict]) -> None:
    """MuJoCo's warnings of the last step (or serve) into the game's event log; they are never printed."""
    warnings, dropped = world.take_physics_warnings()
    for world_step, message in warnings:
        events.append({"step": world_step, "kind": "physics_warning", "message": message})
    if dropped:
        events.append({"step": world.steps, "kind": "physics_warning", "message": f"{dropped} more warnings"})


def _agent_error(index: int, exc: Exception) -> AgentError:
    kind = getattr(exc, "kind", "exception")
    return AgentError(index + 1, kind, getattr(exc, "message", str(exc)))


def _close_block(account: PenaltyAccount, agent: int, step: int, events: list[dict]) -> None:
    kinds = account.open_kinds
    points = account.end_episode()
    if points > 0:
        events.append({"step": step, "kind": "penalty", "agent": agent, "points": points, "kinds": kinds})
