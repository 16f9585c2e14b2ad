"""Initial-state distributions of the tasks (docs/tasks.md) as ranges a curriculum can move between episodes.

A :class:`TaskRanges` describes uniform ranges of the puck's initial world-frame position, speed, launch angle and
spin. The velocity is ``(-cos(angle), sin(angle)) * speed`` (the reference's convention: angle 0 = straight toward
robot 1's goal). The prepare task draws from two position regions, the first with probability ``p_first``; its y
ranges are ranges of ``|y|`` with a random sign (``y_abs``).

Ranges are immutable and validated when built; :meth:`TaskRanges.with_changes` returns a validated copy.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from arena.specs import PUCK, TABLE

Range = tuple[float, float]

#: the puck centre must start on the table, clear of the rims
X_LIMIT = TABLE.half_length - PUCK.radius
Y_LIMIT = TABLE.half_width - PUCK.radius
#: 0.519 - r_puck - 2 r_mallet: the hit/prepare y bound of the reference
Y_HIT = 0.39105
#: 0.519 - r_puck - 0.002: the prepare task's outer |y| bound
Y_PREPARE = 0.48535


@dataclass(frozen=True)
class InitialState:
    """One drawn initial puck state, world frame."""

    position: tuple[float, float]
    velocity: tuple[float, float, float]  # vx, vy, omega

    def as_dict(self) -> dict:
        return {"position": list(self.position), "velocity": list(self.velocity)}


def _check_range(name: str, value: object, lo_bound: float = -math.inf, hi_bound: float = math.inf) -> Range:
    try:
        lo, hi = (float(v) for v in value)  # type: ignore[union-attr]
    except (TypeError, ValueError):
        raise ValueError(f"range {name!r} must be a pair (low, high), got {value!r}") from None
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise ValueError(f"range {name!r} must be finite, got ({lo}, {hi})")
    if lo > hi:
        raise ValueError(f"range {name!r} is inverted or empty: low {lo} > high {hi}")
    if lo < lo_bound - 1e-12 or hi > hi_bound + 1e-12:
        raise ValueError(f"range {name!r} = ({lo}, {hi}) leaves the allowed interval [{lo_bound}, {hi_bound}]")
    return (lo, hi)


@dataclass(frozen=True)
class TaskRanges:
    """Uniform ranges of the initial puck state (world frame, metres, m/s, rad, rad/s).

    ``x``, ``y``: position; ``speed``: |v|; ``angle``: launch angle phi, v = (-cos phi, sin phi) * speed; ``spin``:
    omega. ``y_abs``: the y ranges are ranges of |y| and the sign is drawn at random. ``x_alt``/``y_alt``: an
    optional second position region, used with probability ``1 - p_first``.
    """

    x: Range
    y: Range
    speed: Range = (0.0, 0.0)
    angle: Range = (0.0, 0.0)
    spin: Range = (0.0, 0.0)
    y_abs: bool = False
    x_alt: Range | None = None
    y_alt: Range | None = None
    p_first: float = 1.0

    def __post_init__(self) -> None:
        y_lo = 0.0 if self.y_abs else -Y_LIMIT
        fix = object.__setattr__
        fix(self, "x", _check_range("x", self.x, -X_LIMIT, X_LIMIT))
        fix(self, "y", _check_range("y", self.y, y_lo, Y_LIMIT))
        fix(self, "speed", _check_range("speed", self.speed, 0.0, 100.0))
        fix(self, "angle", _check_range("angle", self.angle, -math.pi, math.pi))
        fix(self, "spin", _check_range("spin", self.spin))
        if (self.x_alt is None) != (self.y_alt is None):
            raise ValueError("x_alt and y_alt must be given together")
        if self.x_alt is not None:
            fix(self, "x_alt", _check_range("x_alt", self.x_alt, -X_LIMIT, X_LIMIT))
            fix(self, "y_alt", _check_range("y_alt", self.y_alt, y_lo, Y_LIMIT))
        p = float(self.p_first)
        if not 0.0 <= p <= 1.0:
            raise ValueError(f"p_first must be in [0, 1], got {self.p_first!r}")
        fix(self, "p_first", p)

    def with_changes(self, **changes: object) -> TaskRanges:
        """A validated copy with some fields replaced (unknown names raise ValueError)."""
        names = {f.name for f in dataclasses.fields(self)}
        unknown = sorted(set(changes) - names)
        if unknown:
            raise ValueError(f"unknown task range(s) {unknown}; known: {sorted(names)}")
        return dataclasses.replace(self, **changes)  # type: ignore[arg-type]

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)

    def draw(self, rng: np.random.Generator) -> InitialState:
        """Draw one initial state (a fixed number of random numbers per draw, so seeds give stable sequences)."""
        u = rng.random(7)
        first = self.x_alt is None or u[0] < self.p_first
        xr, yr = (self.x, self.y) if first else (self.x_alt, self.y_alt)
        x = xr[0] + u[1] * (xr[1] - xr[0])
        y = yr[0] + u[2] * (yr[1] - yr[0])
        if self.y_abs and u[3] < 0.5:
            y = -y
        speed = self.speed[0] + u[4] * (self.speed[1] - self.speed[0])
        angle = self.angle[0] + u[5] * (self.angle[1] - self.angle[0])
        spin = self.spin[0] + u[6] * (self.spin[1] - self.spin[0])
        return InitialState((float(x), float(y)),
                            (float(-math.cos(angle) * speed), float(math.sin(angle) * speed), float(spin)))

    def contains(self, state: InitialState, tol: float = 1e-9) -> bool:
        """Whether a state could have been drawn from these ranges (used by tests and curricula)."""
        x, y = state.position
        vx, vy, w = state.velocity
        speed = math.hypot(vx, vy)

        def inside(v: float, r: Range) -> bool:
            return r[0] - tol <= v <= r[1] + tol

        yy = abs(y) if self.y_abs else y
        pos_ok = inside(x, self.x) and inside(yy, self.y)
        if self.x_alt is not None:
            pos_ok = pos_ok or (inside(x, self.x_alt) and inside(yy, self.y_alt))
        angle_ok = True
        if speed > 1e-9:
            angle_ok = inside(math.atan2(vy, -vx), self.angle)
        return pos_ok and inside(speed, self.speed) and angle_ok and inside(w, self.spin)


#: the reference's distributions (docs/tasks.md), by task and robot
HIT_PLANAR = TaskRanges(x=(-0.7, -0.2), y=(-Y_HIT, Y_HIT))
HIT_IIWA = TaskRanges(x=(-0.7, -0.2), y=(-Y_HIT, Y_HIT), speed=(0.0, 0.5),
                      angle=(-math.pi / 2 - 0.1, math.pi / 2 + 0.1), spin=(-2.0, 2.0))
DEFEND = TaskRanges(x=(0.29, 0.65), y=(-0.4, 0.4), speed=(1.0, 3.0), angle=(-0.5, 0.5), spin=(-10.0, 10.0))
PREPARE = TaskRanges(x=(-0.8, -0.2), y=(Y_HIT, Y_PREPARE), y_abs=True,
                     x_alt=(-0.94, -0.8), y_alt=(TABLE.goal_half_width, Y_PREPARE), p_first=0.5287)


def default_ranges(task: str, robot: str) -> TaskRanges:
    """The challenge's initial distribution of a task ('hit', 'defend', 'prepare', 'counter_attack')."""
    if task == "hit":
        return HIT_IIWA if robot == "iiwa14" else HIT_PLANAR
    if task in ("defend", "counter_attack"):
        return DEFEND
    if task == "prepare":
        return PREPARE
    raise ValueError(f"unknown task {task!r}")
