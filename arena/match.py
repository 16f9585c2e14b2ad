"""A match between two agents on the two-robot scene, refereed by the challenge's tournament rules (docs/arena.md).

:class:`Referee` holds the rules and nothing else: given the world-frame puck state after each control step it
says what happened (goal, fault, stuck puck, puck off the table) and keeps the score, the faults and the fault
timer. :func:`play_match` runs the game: it steps the world, asks each player for its command (in its own frame),
enforces the 20 ms rule, keeps each agent's penalty points per 500-step block, applies the referee's resets and
writes an event log (the game's log: serves, rally ends, overruns, penalty blocks, MuJoCo's physics warnings).
Players are anything with ``reset()`` and ``act(obs) -> (action, seconds)``; an in-process
challenge-style agent is wrapped by :class:`LocalPlayer`, a process-isolated one comes from
``tournament.isolation``.

:class:`MatchStatistics` says how the game went, per side (touches, shots, shots on target, saves, goals by cause,
possession, stuck pucks, shot speeds, step times, a heat map of the puck): a pure class fed the same per-step state
as the referee (the puck state, the two mallets' contact flags, the agents' step times and the referee's event), so
that its rules can be tested on scripted sequences without physics (docs/tournament.md, "Match statistics").

An agent that raises, hangs past its hard timeout, dies, or returns a non-finite or wrongly shaped command ends
the game at once: ``forfeit`` names it (1 or 2; 0 if both failed in the same step), the result goes to the
opponent (a draw if both failed), and the score stays as it was; how a league scores a forfeit is
``tournament.results.forfeit_result``'s business.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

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


#: puck speed decay of free sliding (1/s): the puck's slide damping over its mass (0.005 / 0.01)
PUCK_DECAY = PUCK.linear_damping / PUCK.mass
#: rim bounce of the long (side) rims as measured in the arena: normal and tangential velocity kept (the same
#: figures as control.puck_filter.PuckModel, which this floor cannot import)
RIM_RESTITUTION_NORMAL = 0.76
RIM_RESTITUTION_TANGENT = 0.84
#: the puck centre's reach in y (side rims minus the puck radius)
PUCK_Y_LIMIT = TABLE.half_width - PUCK.radius
#: side-rim bounces the on-target prediction follows before it gives up (a path with more is not a shot on target)
ON_TARGET_MAX_BOUNCES = 4
#: the puck "moves" (for the possession while moving) at or above this speed (m/s)
MOVING_SPEED = 0.1
#: the heat map's cells along x and y (about 10 cm squares on the 1.948 x 1.038 m table)
HEATMAP_BINS = (20, 10)


def shot_on_target(position: tuple[float, float], velocity: tuple[float, float], toward: int) -> bool:
    """Whether a puck at ``position`` (world x, y) moving with ``velocity`` reaches the goal mouth of side
    ``toward`` (1: the goal at -x, 2: at +x) if nothing touches it: free sliding with the arena's exponential speed
    decay, bouncing off the side rims with the measured restitution (at most :data:`ON_TARGET_MAX_BOUNCES`), until
    its centre reaches the goal line |x| = 0.974; on target if it gets there with |y| <= 0.125 before it stops."""
    x, y = float(position[0]), float(position[1])
    vx, vy = float(velocity[0]), float(velocity[1])
    goal_x = TABLE.half_length if toward == 2 else -TABLE.half_length
    if (goal_x - x) * vx <= 0.0:
        return False  # moving away from that goal (or not at all along x)
    c = PUCK_DECAY
    for _ in range(ON_TARGET_MAX_BOUNCES + 1):
        # distance travelled along an axis in time t: v (1 - e^-ct) / c, so reaching a gap g takes
        # t = -ln(1 - c g / v) / c, and is impossible when c g / v >= 1 (the puck stops first)
        reach_x = 1.0 - c * (goal_x - x) / vx
        if reach_x <= 0.0:
            return False
        t_goal = -math.log(reach_x) / c
        t_rim = math.inf
        if vy != 0.0:
            reach_y = 1.0 - c * (math.copysign(PUCK_Y_LIMIT, vy) - y) / vy
            if reach_y > 0.0:
                t_rim = -math.log(reach_y) / c
        if t_goal <= t_rim:
            decay = (1.0 - math.exp(-c * t_goal)) / c
            return abs(y + vy * decay) <= TABLE.goal_half_width
        decay = (1.0 - math.exp(-c * t_rim)) / c
        x, y = x + vx * decay, math.copysign(PUCK_Y_LIMIT, vy)
        kept = math.exp(-c * t_rim)
        vx, vy = RIM_RESTITUTION_TANGENT * vx * kept, -RIM_RESTITUTION_NORMAL * vy * kept
    return False


@dataclass
class SideStatistics:
    """One side's counts in a game (side 1 plays at -x, side 2 at +x); see :class:`MatchStatistics`."""

    touches: int = 0
    shots: int = 0
    shots_on_target: int = 0
    #: the opponent's shots on target this side had to face, and how many of them it touched (saves)
    shots_on_target_faced: int = 0
    saves: int = 0
    goals_from_shots: int = 0
    #: goals this side put into its own goal (its touch was the last before the goal)
    own_goals: int = 0
    #: goals it scored that were neither from a shot nor an own goal of the opponent (e.g. a touch in the opponent's
    #: half, or a puck nobody touched since the serve)
    other_goals: int = 0
    #: points it got from the opponent's faults (every third fault)
    fault_points: int = 0
    faults: int = 0
    #: stuck-puck resets with the puck on this side's half
    stuck_resets: int = 0
    shot_speeds: list[float] = field(default_factory=list)
    own_half_steps: int = 0
    moving_steps_in_opponent_half: int = 0
    step_seconds: list[float] = field(default_factory=list)


class MatchStatistics:
    """What happened in a game, per side, from the state the referee sees after every control step.

    Feed :meth:`serve` at every serve and :meth:`observe` after every control step (with the referee's event of
    that step, if any); :meth:`summary` gives the JSON-ready figures. The rules (docs/tournament.md):

    - a **touch** is a step where a side's mallet touches the puck and did not in the step before;
    - a **shot** of side s: the puck crosses the centre line from s's half into the opponent's half, s having
      touched it last, the first crossing since that touch; its speed is the puck's speed at the crossing;
    - **on target**: :func:`shot_on_target` from the puck state at the crossing;
    - a **save**: the defender touches the puck while a shot on target is on its way (no touch since the shot);
    - a goal is **from a shot** when the scorer touched last and shot since; an **own goal** of the conceding side
      when its touch was the last before the goal; otherwise an **other goal** of the scorer;
    - **possession**: the steps with the puck on each half, and of the steps it moves (>= 0.1 m/s) those on the
      opponent's half; a step with x = 0 is on side 2's half.
    """

    def __init__(self, bins: tuple[int, int] = HEATMAP_BINS) -> None:
        self.sides = (SideStatistics(), SideStatistics())
        self.steps = 0
        self.moving_steps = 0
        self.off_table = 0
        self.bins = bins
        self.heatmap = [0] * (bins[0] * bins[1])
        self._touching = [False, False]
        self._last_touch = 0  # the side that touched last in this rally (0: nobody since the serve)
        self._unshot_touch = False  # the last touch has not yet sent the puck across the centre line
        self._shot_by = 0  # the side whose shot is on its way (no touch since); 0 when none
        self._shot_on_target = False
        self._half = 0

    def serve(self) -> None:
        """A new rally: nobody has touched the served puck."""
        self._touching = [False, False]
        self._last_touch = 0
        self._unshot_touch = False
        self._shot_by = 0
        self._half = 0

    def observe(self, position: np.ndarray, velocity: np.ndarray, touched: tuple[bool, bool],
                step_seconds: tuple[float, float], event: RefereeEvent | None = None) -> None:
        """One control step: the world-frame puck state after it, each mallet's contact during it, each agent's
        ``draw_action`` time, and the referee's event of the step (None if the rally goes on)."""
        x, y = float(position[0]), float(position[1])
        vx, vy = float(velocity[0]), float(velocity[1])
        self.steps += 1
        for i in (0, 1):
            self.sides[i].step_seconds.append(float(step_seconds[i]))
            if touched[i] and not self._touching[i]:
                self._touch(i + 1)
            self._touching[i] = bool(touched[i])
        half = 1 if x < 0.0 else 2
        if self._half and half != self._half:
            self._crossed(self._half, (x, y), (vx, vy))
        self._half = half
        self.sides[half - 1].own_half_steps += 1
        if math.hypot(vx, vy) >= MOVING_SPEED:
            self.moving_steps += 1
            self.sides[2 - half].moving_steps_in_opponent_half += 1
        nx, ny = self.bins
        cx = min(nx - 1, max(0, int((x + TABLE.half_length) / TABLE.length * nx)))
        cy = min(ny - 1, max(0, int((y + TABLE.half_width) / TABLE.width * ny)))
        self.heatmap[cy * nx + cx] += 1
        if event is not None:
            self._rally_end(event, half)

    def _touch(self, side: int) -> None:
        if self._shot_by and self._shot_by != side and self._shot_on_target:
            self.sides[side - 1].saves += 1
        self._shot_by = 0
        self._last_touch = side
        self._unshot_touch = True
        self.sides[side - 1].touches += 1

    def _crossed(self, from_half: int, position: tuple[float, float], velocity: tuple[float, float]) -> None:
        if self._last_touch != from_half or not self._unshot_touch:
            return
        shooter, target = self.sides[from_half - 1], 3 - from_half
        self._unshot_touch = False
        self._shot_by = from_half
        self._shot_on_target = shot_on_target(position, velocity, target)
        shooter.shots += 1
        shooter.shot_speeds.append(math.hypot(*velocity))
        if self._shot_on_target:
            shooter.shots_on_target += 1
            self.sides[target - 1].shots_on_target_faced += 1

    def _rally_end(self, event: RefereeEvent, half: int) -> None:
        if event.kind == "goal":
            scorer, conceding = event.side, 3 - event.side
            if self._last_touch == conceding:
                self.sides[conceding - 1].own_goals += 1
            elif self._last_touch == scorer and self._shot_by == scorer:
                self.sides[scorer - 1].goals_from_shots += 1
            else:
                self.sides[scorer - 1].other_goals += 1
        elif event.kind in ("fault", "fault_point"):
            self.sides[event.side - 1].faults += 1
            if event.kind == "fault_point":
                self.sides[2 - event.side].fault_points += 1
        elif event.kind == "stuck":
            self.sides[half - 1].stuck_resets += 1
        elif event.kind == "out":
            self.off_table += 1

    def summary(self, penalty_points_by_kind: Sequence[dict[str, float]] = ({}, {})) -> dict[str, Any]:
        """The JSON-ready statistics: ``sides`` (side 1, side 2) with every count, the shot speeds (m/s, rounded to
        mm/s), the shares, the step times in ms and the penalty points by kind; the game's ``steps``,
        ``moving_steps``, ``off_table`` pucks and ``heatmap`` (``bins`` = [nx, ny]; ``counts`` row by row from
        y = -0.519, each row from x = -0.974: the steps the puck centre spent in each cell)."""
        sides = []
        for i, s in enumerate(self.sides):
            speeds = [round(v, 3) for v in s.shot_speeds]
            ms = np.asarray(s.step_seconds) * 1e3
            sides.append({
                "touches": s.touches, "shots": s.shots, "shots_on_target": s.shots_on_target,
                "shots_on_target_faced": s.shots_on_target_faced, "saves": s.saves,
                "goals_from_shots": s.goals_from_shots, "own_goals": s.own_goals, "other_goals": s.other_goals,
                "fault_points": s.fault_points, "faults": s.faults, "stuck_resets": s.stuck_resets,
                "shot_speeds": speeds, "fastest_shot": max(speeds, default=0.0),
                "median_shot_speed": round(float(np.median(speeds)), 3) if speeds else 0.0,
                "own_half_steps": s.own_half_steps,
                "moving_steps_in_opponent_half": s.moving_steps_in_opponent_half,
                "own_half_share": s.own_half_steps / self.steps if self.steps else 0.0,
                "opponent_half_share_moving": (s.moving_steps_in_opponent_half / self.moving_steps
                                               if self.moving_steps else 0.0),
                "step_ms_median": float(np.median(ms)) if ms.size else 0.0,
                "step_ms_p99": float(np.percentile(ms, 99)) if ms.size else 0.0,
                "step_ms_max": float(ms.max()) if ms.size else 0.0,
                "penalty_points_by_kind": dict(penalty_points_by_kind[i]),
            })
        return {"steps": self.steps, "moving_steps": self.moving_steps, "off_table": self.off_table,
                "sides": sides, "heatmap": {"bins": list(self.bins), "counts": list(self.heatmap)}}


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
    #: :meth:`MatchStatistics.summary` of the game (up to a forfeit, if one ended it)
    statistics: dict[str, Any] = field(default_factory=dict)

    def summary(self) -> dict:
        """JSON-ready form without the recording."""
        return {k: v for k, v in self.__dict__.items() if k != "recording"}


def play_match(players: tuple[Player, Player], steps: int = DEFAULT_MATCH_STEPS, seed: int = 0,
               realism: str | RealismProfile = "ideal", record: bool = False,
               interpolation_orders: tuple[int | None, int | None] = (3, 3),
               step_time_limit: float | None = STEP_TIME_LIMIT_S) -> MatchResult:
    """Play one game of ``steps`` control steps between two players (agent 1 at -x, agent 2 at +x).

    ``step_time_limit`` (s): an action that took longer is replaced by the previous command (the reference's 20 ms
    rule; it is still charged). None turns the replacement off, so that play does not depend on the machine's load
    (tests of behaviour); the step times are charged either way."""
    if steps <= 0:
        raise ValueError(f"steps must be positive, got {steps}")
    rng = np.random.default_rng(seed)
    world = AirHockeyWorld("iiwa14", 2, interpolation_orders=interpolation_orders, realism=realism,
                           seed=int(rng.integers(2**31)))
    referee = Referee()
    statistics = MatchStatistics()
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
        statistics.serve()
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
                if step_time_limit is not None and seconds > step_time_limit and last_actions[i] is not None:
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
            statistics.observe(pos, vel, (world.puck_mallet_contact(1), world.puck_mallet_contact(2)),
                               (step_seconds[0], step_seconds[1]), event)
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
        statistics=statistics.summary([a.points_by_kind() for a in accounts]),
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
