"""Puck state estimation for the scripted agent: a Kalman filter with rim-bounce prediction (robot frame).

The filter tracks [x, y, vx, vy] from the observed puck position only (the observed velocity is a finite
difference in the ``noisy`` profile, so it adds no information). The motion model is the arena's: free sliding
with exponential velocity decay (0.5 1/s) and rim bounces that scale the normal velocity by ``restitution_normal``
and the tangential one by ``restitution_tangent`` (measured in the arena: 0.76 and 0.84 on the long rims).

Prediction is closed-form between bounces (x(t) = x0 + v0 (1 - e^-ct) / c), so ``predict(0.5)`` costs a few
microseconds; ``time_to_line`` and ``intercept`` answer the strategy's questions (when does the puck reach a line,
where, how fast). An innovation gate re-opens the velocity covariance after a hit (a velocity jump the
constant-velocity model cannot explain) so that the estimate follows within two or three steps instead of lagging.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import ClassVar

import numpy as np

from arena.specs import BASE_X, CONTROL_DT, PUCK, TABLE
from control.params import check_fields, flag, integer, number, param

#: robot-frame playing area for the puck centre (rims minus the puck radius)
X_OWN_RIM = BASE_X - TABLE.half_length + PUCK.radius
X_OPP_RIM = BASE_X + TABLE.half_length - PUCK.radius
Y_RIM = TABLE.half_width - PUCK.radius
GOAL_HALF = TABLE.goal_half_width
X_CENTER = BASE_X


@dataclass(frozen=True)
class PuckModel:
    """Motion model constants (robot frame)."""

    damping: float = 0.5
    restitution_normal: float = 0.76
    restitution_tangent: float = 0.84
    y_rim: float = Y_RIM
    x_own_rim: float = X_OWN_RIM
    x_opp_rim: float = X_OPP_RIM


@dataclass
class PuckPrediction:
    """A predicted puck state ``t`` seconds ahead, and the number of rim bounces on the way."""

    t: float
    position: np.ndarray
    velocity: np.ndarray
    bounces: int = 0
    #: True when the puck would leave the table through a goal mouth on the way (prediction stops there)
    in_goal: bool = False


def _free_flight(p: float, v: float, c: float, t: float) -> tuple[float, float]:
    d = math.exp(-c * t)
    return p + v * (1.0 - d) / c, v * d


def _time_to_reach(p: float, v: float, c: float, target: float) -> float | None:
    """Time for a decaying 1-D motion from p with velocity v to reach ``target`` (None if it stops before)."""
    gap = target - p
    if abs(v) < 1e-9 or gap * v <= 0.0:
        return 0.0 if abs(gap) < 1e-12 else None
    arg = 1.0 - c * gap / v
    if arg <= 1e-12:
        return None
    return -math.log(arg) / c


def predict_state(position: np.ndarray, velocity: np.ndarray, t: float, model: PuckModel = PuckModel(),
                  max_bounces: int = 6) -> PuckPrediction:
    """Roll the motion model ``t`` seconds ahead from (position, velocity), reflecting at the rims."""
    x, y = float(position[0]), float(position[1])
    vx, vy = float(velocity[0]), float(velocity[1])
    c = model.damping
    left = max(0.0, float(t))
    bounces = 0
    while left > 0.0 and bounces <= max_bounces:
        # earliest rim reached within the remaining time
        candidates: list[tuple[float, str]] = []
        if vy != 0.0:
            ty = _time_to_reach(y, vy, c, math.copysign(model.y_rim, vy))
            if ty is not None and ty <= left:
                candidates.append((ty, "y"))
        if vx != 0.0:
            tx = _time_to_reach(x, vx, c, model.x_opp_rim if vx > 0 else model.x_own_rim)
            if tx is not None and tx <= left:
                candidates.append((tx, "x"))
        if not candidates:
            x, vx = _free_flight(x, vx, c, left)
            y, vy = _free_flight(y, vy, c, left)
            break
        tb, axis = min(candidates)
        x, vx = _free_flight(x, vx, c, tb)
        y, vy = _free_flight(y, vy, c, tb)
        left -= tb
        bounces += 1
        if axis == "y":
            vy, vx = -model.restitution_normal * vy, model.restitution_tangent * vx
        else:
            if abs(y) < GOAL_HALF:
                return PuckPrediction(t - left, np.array([x, y]), np.array([vx, vy]), bounces, in_goal=True)
            vx, vy = -model.restitution_normal * vx, model.restitution_tangent * vy
    return PuckPrediction(float(t) - left, np.array([x, y]), np.array([vx, vy]), bounces)


def predict_positions(position: np.ndarray, velocity: np.ndarray, times: np.ndarray, model: PuckModel = PuckModel(),
                      max_bounces: int = 6) -> np.ndarray:
    """Positions (k, 2) at each of ``times`` (non-decreasing, s ahead), the same as ``predict_state(..., t).position``
    for each t but walking the bounces once: a path sampled at several times costs about one ``predict_state``."""
    ahead = np.asarray(times, dtype=float).tolist()  # floats: a few samples cost less than array operations
    rows: list[tuple[float, float]] = []
    x, y = float(position[0]), float(position[1])
    vx, vy = float(velocity[0]), float(velocity[1])
    c = model.damping
    now, bounces, i, n = 0.0, 0, 0, len(ahead)
    while i < n:
        tb, axis = math.inf, ""
        if bounces <= max_bounces:
            if vy != 0.0:
                ty = _time_to_reach(y, vy, c, math.copysign(model.y_rim, vy))
                if ty is not None:
                    tb, axis = ty, "y"
            if vx != 0.0:
                tx = _time_to_reach(x, vx, c, model.x_opp_rim if vx > 0 else model.x_own_rim)
                if tx is not None and tx < tb:
                    tb, axis = tx, "x"
        else:
            tb = 0.0  # bounce budget spent: predict_state stops advancing here
        # every sample before the next bounce lies on this free-flight segment (the closed form of _free_flight)
        while i < n and max(0.0, ahead[i]) - now < tb:
            d = math.exp(-c * (max(0.0, ahead[i]) - now))
            rows.append((x + vx * (1.0 - d) / c, y + vy * (1.0 - d) / c))
            i += 1
        if i >= n:
            break
        if tb == 0.0 and bounces > max_bounces:
            rows.extend([(x, y)] * (n - i))
            break
        x, vx = _free_flight(x, vx, c, tb)
        y, vy = _free_flight(y, vy, c, tb)
        now += tb
        bounces += 1
        if axis == "y":
            vy, vx = -model.restitution_normal * vy, model.restitution_tangent * vx
        else:
            if abs(y) < GOAL_HALF:
                rows.extend([(x, y)] * (n - i))  # into the goal: predict_state stops at the mouth
                break
            vx, vy = -model.restitution_normal * vx, model.restitution_tangent * vy
    return np.array(rows, dtype=float).reshape(n, 2)


def time_to_line(position: np.ndarray, velocity: np.ndarray, line_x: float, horizon: float = 2.0,
                 model: PuckModel = PuckModel(), max_bounces: int = 4) -> PuckPrediction | None:
    """When and where the puck centre first reaches x = line_x (side-rim bounces included), within ``horizon``.

    End-rim bounces are not followed (a puck that needs one to reach the line is not coming at it); None when the
    puck does not reach the line in time.
    """
    x, y = float(position[0]), float(position[1])
    vx, vy = float(velocity[0]), float(velocity[1])
    c = model.damping
    tx = _time_to_reach(x, vx, c, line_x)
    if tx is None or tx > horizon:
        return None
    # side bounces only change vy (and scale vx): walk them until the line is reached
    elapsed, bounces = 0.0, 0
    y_rim = model.y_rim
    while True:
        # tx: time from here to the line (None: never)
        if tx is None or elapsed + tx > horizon:
            return None
        ty = _time_to_reach(y, vy, c, math.copysign(y_rim, vy)) if vy != 0.0 else None
        if ty is None or ty >= tx or bounces >= max_bounces:
            y, vy = _free_flight(y, vy, c, tx)
            return PuckPrediction(elapsed + tx, np.array([line_x, y]), np.array([vx * math.exp(-c * tx), vy]),
                                  bounces)
        x, vx = _free_flight(x, vx, c, ty)
        y, vy = _free_flight(y, vy, c, ty)
        vy, vx = -model.restitution_normal * vy, model.restitution_tangent * vx
        elapsed += ty
        bounces += 1
        tx = _time_to_reach(x, vx, c, line_x)


class PuckRollout:
    """Sampled paths of many pucks, computed a few samples at a time so that a planner can spread the work over
    control steps: positions and velocities (T, M, 2) at t = dt, 2 dt, ..., horizon for M start states (M, 2), in
    :attr:`positions` / :attr:`velocities`, filled up to :attr:`filled`. Exact decay per sample; a rim crossed inside
    a sample is mirrored (position and velocity, with the restitutions), which is accurate to a few millimetres at
    dt = 0.04 s. Pucks entering a goal mouth keep going (planners test for it). The result does not depend on how
    the samples are split over :meth:`advance` calls.

    ``buffer``: a float array (1-D, contiguous, at least :meth:`buffer_size` elements) that holds the samples, for
    a planner that rolls out again and again (fresh memory costs a page fault per 4 KiB at first touch: about a
    fifth of the rollout's time at 2400 pucks); the next rollout into the same buffer overwrites this one's samples."""

    def __init__(self, position: np.ndarray, velocity: np.ndarray, horizon: float, dt: float = 0.04,
                 model: PuckModel = PuckModel(), buffer: np.ndarray | None = None) -> None:
        p = np.array(position, dtype=float).reshape(-1, 2)
        v = np.array(velocity, dtype=float).reshape(-1, 2)
        if p.shape != v.shape:
            raise ValueError(f"position {p.shape} and velocity {v.shape} must hold as many pucks")
        if not (math.isfinite(horizon) and horizon > 0.0 and math.isfinite(dt) and dt > 0.0):
            raise ValueError(f"horizon ({horizon}) and dt ({dt}) must be positive and finite")
        self.model = model
        self.decay = math.exp(-model.damping * dt)
        self.travel = (1.0 - self.decay) / model.damping if model.damping > 0.0 else dt
        #: number of samples of a full path (T)
        self.steps = max(1, int(round(horizon / dt)))
        size = self.buffer_size(len(p), horizon, dt)
        if buffer is None:
            buffer = np.empty(size)
        elif buffer.dtype != np.float64 or buffer.ndim != 1 or not buffer.flags.c_contiguous or len(buffer) < size:
            raise ValueError(f"the buffer must be a contiguous 1-D float64 array of at least {size} elements, got "
                             f"{buffer.dtype} {buffer.shape}")
        half = size // 2
        self.positions = buffer[:half].reshape(self.steps, len(p), 2)
        self.velocities = buffer[half:size].reshape(self.steps, len(p), 2)
        #: samples computed so far
        self.filled = 0
        self._p, self._v = p, v

    @staticmethod
    def buffer_size(pucks: int, horizon: float, dt: float = 0.04) -> int:
        """Elements of a buffer for the samples of ``pucks`` paths."""
        return 4 * max(1, int(round(horizon / dt))) * pucks

    @property
    def count(self) -> int:
        """Number of pucks (M)."""
        return self.positions.shape[1]

    @property
    def finished(self) -> bool:
        """All samples are computed."""
        return self.filled == self.steps

    def advance(self, samples: int) -> range:
        """Compute up to ``samples`` more samples of every path; returns the sample indices filled by this call."""
        if samples < 1:
            raise ValueError(f"samples must be at least 1, got {samples}")
        m = self.model
        e_n, e_t = m.restitution_normal, m.restitution_tangent
        p, v = self._p, self._v
        step = np.empty_like(p)
        start = self.filled
        for k in range(start, min(self.steps, start + samples)):
            # written in place into the sample's slot; the few pucks that crossed a rim are then mirrored by index
            # (boolean-mask indexing of every puck would cost more than the rest of the sample)
            pk, vk = self.positions[k], self.velocities[k]
            np.multiply(v, self.travel, out=step)
            np.add(p, step, out=pk)
            np.multiply(v, self.decay, out=vk)
            y = pk[:, 1]
            rows = np.flatnonzero(np.abs(y) > m.y_rim)
            if len(rows):
                y_hit = y[rows]
                pk[rows, 1] = 2.0 * np.copysign(m.y_rim, y_hit) - y_hit
                vk[rows, 1] *= -e_n
                vk[rows, 0] *= e_t
            x = pk[:, 0]
            rows = np.flatnonzero(((x < m.x_own_rim) | (x > m.x_opp_rim)) & (np.abs(y) > GOAL_HALF))
            if len(rows):
                x_hit = x[rows]
                pk[rows, 0] = 2.0 * np.where(x_hit < m.x_own_rim, m.x_own_rim, m.x_opp_rim) - x_hit
                vk[rows, 0] *= -e_n
                vk[rows, 1] *= e_t
            p, v = pk, vk
            self.filled = k + 1
        self._p, self._v = p, v
        return range(start, self.filled)


def rollout_many(position: np.ndarray, velocity: np.ndarray, horizon: float, dt: float = 0.04,
                 model: PuckModel = PuckModel()) -> tuple[np.ndarray, np.ndarray]:
    """Sampled paths of many pucks at once (planning over candidate shots): positions and velocities (T, M, 2) at
    t = dt, 2 dt, ..., horizon for M start states (M, 2); see :class:`PuckRollout`."""
    rollout = PuckRollout(position, velocity, horizon, dt, model)
    rollout.advance(rollout.steps)
    return rollout.positions, rollout.velocities


@dataclass(frozen=True)
class PuckFilterParams:
    """Settings of the agent's puck estimation: the Kalman filter, its motion model and the online estimators of the
    observation delay and the puck's damping (the ``filter`` section of a version file)."""

    section: ClassVar[str] = "filter"

    position_std: float = param(0.002, number(1e-5, 0.05), "[m] measurement noise the filter assumes")
    accel_std: float = param(2.0, number(0.0, 50.0), "[m/s^2] white-acceleration process noise")
    latency_steps: int = param(0, integer(0, 5), "observation delay compensated (until it is measured)")
    gate_sigma: float = param(4.0, number(1.0, 100.0), "innovation gate (a velocity jump: hit, teleport)")
    damping: float = param(PuckModel.damping, number(0.0, 5.0), "[1/s] puck speed decay rate of the model")
    restitution_normal: float = param(PuckModel.restitution_normal, number(0.0, 1.0),
                                      "rim restitution of the normal velocity")
    restitution_tangent: float = param(PuckModel.restitution_tangent, number(0.0, 1.0),
                                       "rim restitution of the tangential velocity")
    estimate_damping: bool = param(True, flag(), "fit the puck's decay rate online (the noisy profile scales it "
                                                 "by U[0.6, 1.4] per episode)")
    estimate_latency: bool = param(True, flag(), "measure the observation delay from the agent's own joints; it "
                                                 "then replaces latency_steps")

    def __post_init__(self) -> None:
        check_fields(self)

    @property
    def model(self) -> PuckModel:
        """The motion model these settings describe."""
        return PuckModel(damping=self.damping, restitution_normal=self.restitution_normal,
                         restitution_tangent=self.restitution_tangent)


class PuckFilter:
    """Kalman filter on [x, y, vx, vy] (robot frame) fed with the observed puck position every control step.

    ``latency_steps``: observation delay to compensate (the ``noisy`` profile delays by one step): the reported
    state is the estimate rolled that many steps forward.

    The motion model, the noise and the measurement do not couple the x and y axes (F, Q, H, R and every covariance
    reset are block diagonal in (x, vx) and (y, vy), and a rim bounce only adds to the velocity variances), so the
    4 x 4 covariance stays block diagonal: the filter runs as two 2 x 2 filters in plain floats, the same arithmetic
    as the 4 x 4 matrix products without their zero terms. ``P`` gives the 4 x 4 matrix.
    """

    def __init__(self, params: PuckFilterParams | None = None, dt: float = CONTROL_DT) -> None:
        params = params or PuckFilterParams()
        self.model = params.model
        self.dt = dt
        self.latency_steps = params.latency_steps
        self.gate_sigma = params.gate_sigma
        self.R = np.eye(2) * params.position_std**2
        self.set_damping(self.model.damping)
        # white acceleration noise (discretised)
        q = params.accel_std**2
        g = np.array([0.5 * dt * dt, dt])
        block = q * np.outer(g, g)
        self.Q = np.zeros((4, 4))
        self.Q[np.ix_([0, 2], [0, 2])] = block
        self.Q[np.ix_([1, 3], [1, 3])] = block
        self.H = np.array([[1.0, 0, 0, 0], [0, 1.0, 0, 0]])
        self._q = tuple(float(v) for v in block.ravel())
        self._r = (float(self.R[0, 0]), float(self.R[1, 1]))
        self._gate2 = params.gate_sigma**2
        self.x = np.zeros(4)
        #: per axis (x, y) the covariance block of (position, velocity) as (p00, p01, p10, p11)
        self._cov = [(1.0, 0.0, 0.0, 1.0), (1.0, 0.0, 0.0, 1.0)]
        self.initialised = False
        self.jumps = 0
        self._prev_meas: np.ndarray | None = None

    def set_damping(self, damping: float) -> None:
        """Use the velocity decay rate ``damping`` (1/s) from now on (e.g. a :class:`DampingEstimator`'s estimate)."""
        if damping != self.model.damping:
            self.model = replace(self.model, damping=float(damping))
        dt = self.dt
        d = math.exp(-self.model.damping * dt)
        a = (1.0 - d) / self.model.damping
        self.F = np.array([[1, 0, a, 0], [0, 1, 0, a], [0, 0, d, 0], [0, 0, 0, d]], dtype=float)
        self._a, self._d = float(a), float(d)

    @property
    def P(self) -> np.ndarray:  # noqa: N802 - the Kalman filter's name for it
        """The 4 x 4 state covariance."""
        P = np.zeros((4, 4))
        for axis, (p00, p01, p10, p11) in enumerate(self._cov):
            P[axis, axis], P[axis, axis + 2], P[axis + 2, axis], P[axis + 2, axis + 2] = p00, p01, p10, p11
        return P

    @P.setter
    def P(self, value: np.ndarray) -> None:  # noqa: N802
        P = np.asarray(value, dtype=float)
        self._cov = [(float(P[i, i]), float(P[i, i + 2]), float(P[i + 2, i]), float(P[i + 2, i + 2])) for i in (0, 1)]

    def _reset_cov(self, velocity_var: float) -> None:
        self._cov = [(self._r[0], 0.0, 0.0, velocity_var), (self._r[1], 0.0, 0.0, velocity_var)]

    def reset(self) -> None:
        """Forget the track (a new episode or a re-serve)."""
        self.initialised = False
        self._prev_meas = None

    def _predict_values(self) -> tuple[float, float, float, float]:
        """One motion-model step of the state and the covariance (F x, F P F^T + Q, rim bounces); returns the state."""
        a, d = self._a, self._d
        q00, q01, q10, q11 = self._q
        x0, x1, x2, x3 = self.x.tolist()
        x, y, vx, vy = x0 + a * x2, x1 + a * x3, d * x2, d * x3
        cov = []
        for p00, p01, p10, p11 in self._cov:
            # A = F P, then A F^T, per axis with F = [[1, a], [0, d]]
            a00, a01, a10, a11 = p00 + a * p10, p01 + a * p11, d * p10, d * p11
            cov.append([a00 + a * a01 + q00, d * a01 + q01, a10 + a * a11 + q10, d * a11 + q11])
        m = self.model
        # a rim crossed inside the step: mirror the position and apply the impact map (with extra uncertainty)
        if abs(y) > m.y_rim:
            s = math.copysign(1.0, y)
            y = 2 * s * m.y_rim - y
            if vy * s > 0:
                vy, vx = -m.restitution_normal * vy, m.restitution_tangent * vx
            cov[0][3] += 0.05
            cov[1][3] += 0.05
        for rim in (m.x_own_rim, m.x_opp_rim):
            s = 1.0 if rim > X_CENTER else -1.0
            if (x - rim) * s > 0 and abs(y) > GOAL_HALF:
                x = 2 * rim - x
                if vx * s > 0:
                    vx, vy = -m.restitution_normal * vx, m.restitution_tangent * vy
                cov[0][3] += 0.05
                cov[1][3] += 0.05
        self._cov = [tuple(c) for c in cov]
        return x, y, vx, vy

    def _predict(self) -> None:
        self.x = np.array(self._predict_values())

    def update(self, measured_xy: np.ndarray) -> None:
        """One control step: predict, then correct with the measured position (non-finite input is skipped)."""
        z = np.asarray(measured_xy, dtype=float)[:2]
        zx, zy = z.tolist()
        if not (math.isfinite(zx) and math.isfinite(zy)):
            if self.initialised:
                self._predict()
            return
        if not self.initialised:
            self.x = np.array([zx, zy, 0.0, 0.0])
            self._reset_cov(1.0)
            self.initialised = True
            self._prev_meas = z
            return
        x, y, vx, vy = self._predict_values()
        ix, iy = zx - x, zy - y
        (px, cx, dx, wx), (py, cy, dy, wy) = self._cov
        sx, sy = px + self._r[0], py + self._r[1]
        d2 = ix * (ix / sx) + iy * (iy / sy)
        if d2 > self._gate2:
            # a velocity jump (mallet hit, teleport): re-open the velocity uncertainty and restart from the
            # finite difference of the last two measurements
            self.jumps += 1
            if math.hypot(ix, iy) > 0.2:
                self.x = np.array([zx, zy, 0.0, 0.0])
            elif self._prev_meas is not None:
                self.x = np.concatenate([z, (z - self._prev_meas) / self.dt])
            else:
                self.x = np.array([x, y, vx, vy])
            self._reset_cov(4.0)
            self._prev_meas = z
            return
        # gain K = P H^T S^-1 (S diagonal), state and covariance correction (I - K H) P, per axis
        inv_x, inv_y = 1.0 / sx, 1.0 / sy
        kx0, kx1, ky0, ky1 = px * inv_x, dx * inv_x, py * inv_y, dy * inv_y
        self.x = np.array([x + kx0 * ix, y + ky0 * iy, vx + kx1 * ix, vy + ky1 * iy])
        self._cov = [((1.0 - kx0) * px, (1.0 - kx0) * cx, dx - kx1 * px, wx - kx1 * cx),
                     ((1.0 - ky0) * py, (1.0 - ky0) * cy, dy - ky1 * py, wy - ky1 * cy)]
        self._prev_meas = z

    # ------------------------------------------------------------------------------------------------ queries
    @property
    def position(self) -> np.ndarray:
        """Filtered position now (latency compensated)."""
        return self.state()[0]

    @property
    def velocity(self) -> np.ndarray:
        return self.state()[1]

    def state(self) -> tuple[np.ndarray, np.ndarray]:
        """(position, velocity) now: the filter estimate rolled forward by the observation latency."""
        if self.latency_steps <= 0:
            return self.x[:2].copy(), self.x[2:].copy()
        p = predict_state(self.x[:2], self.x[2:], self.latency_steps * self.dt, self.model)
        return p.position, p.velocity

    def predict(self, t: float) -> PuckPrediction:
        """The puck ``t`` seconds from now, through rim bounces."""
        pos, vel = self.state()
        return predict_state(pos, vel, t, self.model)

    def time_to_line(self, line_x: float, horizon: float = 2.0) -> PuckPrediction | None:
        """When and where the puck reaches x = line_x (None if not within ``horizon``)."""
        pos, vel = self.state()
        return time_to_line(pos, vel, line_x, horizon, self.model)


class DampingEstimator:
    """Online estimate of the puck's velocity decay rate c (1/s) from its observed free flight.

    The model gap of the ``noisy`` profile scales the puck's damping by U[0.6, 1.4] per episode, which moves a
    1.1 m/s shot by up to 10 cm along its path by the time it reaches the opponent. Between contacts the puck
    follows p(t) = p0 + v0 (1 - e^-ct) / c, linear in (p0, v0) for a given c: for every c on a grid the estimator
    fits p0 and v0 to blocks of up to ``block`` observed positions per axis by least squares and adds up the
    residual sums of squares over the blocks of the episode. The estimate minimises that sum over
    (2 ``position_std``^2) plus a Gaussian prior around the nominal rate (``prior_std``): with little free flight
    (a puck at rest) it stays at the nominal rate. A block ends at any contact (a rim, a mallet, or a measurement
    the caller flags), and samples within ``contact_margin`` of a rim or a mallet are left out.
    """

    GRID = np.linspace(0.1, 1.2, 45)

    def __init__(self, nominal: float = PuckModel.damping, position_std: float = PuckFilterParams.position_std,
                 prior_std: float = 0.15, block: int = 50, min_block: int = 15, contact_margin: float = 0.02,
                 dt: float = CONTROL_DT,
                 y_rim: float = Y_RIM, x_rims: tuple[float, float] = (X_OWN_RIM, X_OPP_RIM)) -> None:
        self.nominal = nominal
        self.position_std = position_std
        self.prior_std = prior_std
        self.block = block
        self.min_block = min_block
        self.contact_margin = contact_margin
        self.dt = dt
        self.y_rim = y_rim
        self.x_rims = x_rims
        #: least-squares operators (designs (K, n, 2), pseudo-inverses (K, 2, n)) by block length
        self._operators: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        self._prior = ((self.GRID - nominal) / prior_std) ** 2
        self.reset()

    def reset(self) -> None:
        """Forget the episode's evidence (a new episode: the model gap is drawn per episode)."""
        self._sse = np.zeros(len(self.GRID))
        self._samples: list[tuple[float, float]] = []
        self.blocks = 0
        self.estimate = self.nominal

    def _ops(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        ops = self._operators.get(n)
        if ops is None:
            t = np.arange(n) * self.dt
            c = self.GRID[:, None]
            phi = (1.0 - np.exp(-c * t[None, :])) / c
            A = np.stack([np.ones_like(phi), phi], axis=2)  # (K, n, 2)
            ops = (A, np.linalg.pinv(A))
            self._operators[n] = ops
        return ops

    def _near_contact(self, z: np.ndarray, mallets: tuple[np.ndarray | None, ...], contact_distance: float) -> bool:
        m = self.contact_margin
        if abs(z[1]) > self.y_rim - m or z[0] < self.x_rims[0] + m or z[0] > self.x_rims[1] - m:
            return True
        return any(p is not None and math.hypot(z[0] - p[0], z[1] - p[1]) < contact_distance + m for p in mallets)

    def _close_block(self) -> None:
        n = len(self._samples)
        if n >= self.min_block:
            z = np.asarray(self._samples)  # (n, 2)
            A, pinv = self._ops(n)
            resid = z[None, :, :] - A @ (pinv @ z)  # (K, n, 2)
            sse = (resid**2).sum(axis=(1, 2))
            self._sse += sse - sse.min()  # only differences between rates matter
            self.blocks += 1
            self._update_estimate()
        self._samples = []

    def _update_estimate(self) -> None:
        cost = self._sse / (2.0 * self.position_std**2) + 0.5 * self._prior
        k = int(np.argmin(cost))
        c = float(self.GRID[k])
        if 0 < k < len(self.GRID) - 1:
            # parabola through the three grid points around the minimum
            y0, y1, y2 = cost[k - 1], cost[k], cost[k + 1]
            den = y0 - 2.0 * y1 + y2
            if den > 0.0:
                c += 0.5 * (y0 - y2) / den * float(self.GRID[1] - self.GRID[0])
        self.estimate = float(c)

    def update(self, z: np.ndarray | None, mallets: tuple[np.ndarray | None, ...] = (),
               contact_distance: float = 0.0, contact: bool = False) -> float:
        """One observed position (robot frame; None or non-finite: skipped), the mallet centres it could touch and
        their contact distance, and ``contact`` for a contact the caller knows of; returns the estimate."""
        if z is None or not np.isfinite(z[:2]).all():
            self._close_block()
            return self.estimate
        z = np.asarray(z, dtype=float)[:2]
        if contact or self._near_contact(z, mallets, contact_distance):
            self._close_block()
            return self.estimate
        self._samples.append((float(z[0]), float(z[1])))
        if len(self._samples) >= self.block:
            self._close_block()
        return self.estimate
