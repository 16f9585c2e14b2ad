"""The command path between an agent's 50 Hz action and the motors (docs/arena.md, "Physics and control").

Per 20 ms control step and robot:
1. :func:`interpolate` turns the action into 20 per-millisecond samples of (position, velocity, acceleration),
   starting from the previous segment's end state;
2. :func:`apply_safety_limiter` rate-limits the samples ROS-style (k = 20 1/s, full joint limits);
3. :class:`JointController` adds the inverse-dynamics feed-forward M(q) qdd + c(q, dq) of the robot-only model
   and produces, for each millisecond, the part of the PD law that does not depend on the state:
   ``Kp q_c + Kd dq_c + ff``. The world subtracts ``Kd dq_filtered`` each millisecond and MuJoCo's affine actuator
   subtracts ``Kp q`` and adds the links' gravity compensation; the joint's actuator force range clips the sum to
   the torque limits. The state-independent part is clamped to :func:`command_torque_bound` first, so that a wild
   command (1e6 rad) gives the same saturated torque as the reference but never hands MuJoCo a huge control.

Everything except the millisecond loop itself is vectorised over the 20 samples, which is what makes the arena
fast (see benchmarks/arena.py). Deviation from the reference, measured to be below a millimetre of tracking: M(q)
and the Coriolis term are evaluated once per control step at the observed state, not every millisecond.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from arena.kinematics import RobotModel
from arena.specs import CONTROL_DT, SIM_DT, SUBSTEPS, RobotSpec

#: interpolation orders of the challenge; ``None`` means a full per-millisecond trajectory
INTERPOLATION_ORDERS = (1, 2, 3, 4, 5, -1, None)
SAFETY_LIMITER_GAIN = 20.0
#: the largest command value accepted (rad, rad/s, rad/s^2): far beyond any real command, and small enough that
#: interpolating it cannot overflow float64 (a NaN would follow from inf - inf)
MAX_COMMAND_MAGNITUDE = 1e9
#: joint speed, in multiples of the velocity limit, up to which :func:`command_torque_bound` is exact
_BOUND_SPEED_FACTOR = 10.0

_T = CONTROL_DT
_t = SIM_DT * np.arange(1, SUBSTEPS + 1)  # sample times within the segment: 1 ... 20 ms


def _polynomial_map(conditions: list[tuple[int, float]]) -> np.ndarray:
    """(60, k) matrix taking k boundary values (rows of derivative order d at time t) to stacked per-ms
    [pos; vel; acc] samples of the unique polynomial of degree k-1 that meets them."""
    k = len(conditions)
    A = np.zeros((k, k))
    for row, (deriv, time) in enumerate(conditions):
        for power in range(deriv, k):
            A[row, power] = np.prod(np.arange(power - deriv + 1, power + 1)) * time ** (power - deriv)
    A_inv = np.linalg.inv(A)
    samples = []
    for deriv in range(3):
        T = np.zeros((SUBSTEPS, k))
        for power in range(deriv, k):
            T[:, power] = np.prod(np.arange(power - deriv + 1, power + 1)) * _t ** (power - deriv)
        samples.append(T @ A_inv)
    return np.vstack(samples)


def _linear_map(order: int) -> np.ndarray:
    s = (_t / _T)[:, None]
    one, zero = np.ones_like(s), np.zeros_like(s)
    if order == 1:  # b = [p0, p1]
        return np.vstack([np.hstack([1 - s, s]), np.hstack([-one / _T, one / _T]), np.hstack([zero, zero])])
    # order -1, b = [p0, v0, p1, v1]: position and velocity each linear
    return np.vstack([np.hstack([1 - s, zero, s, zero]), np.hstack([zero, 1 - s, zero, s]),
                      np.hstack([zero, -one / _T, zero, one / _T])])


#: per order: the linear map from the stacked boundary values to the stacked [pos; vel; acc] samples
_SEGMENT_MAPS: dict[int, np.ndarray] = {
    1: _linear_map(1),
    -1: _linear_map(-1),
    2: _polynomial_map([(0, 0.0), (1, 0.0), (0, _T)]),
    3: _polynomial_map([(0, 0.0), (1, 0.0), (0, _T), (1, _T)]),
    4: _polynomial_map([(0, 0.0), (1, 0.0), (2, 0.0), (0, _T), (1, _T)]),
    5: _polynomial_map([(0, 0.0), (1, 0.0), (2, 0.0), (0, _T), (1, _T), (2, _T)]),
}


@dataclass
class SegmentState:
    """End state of the previous segment: where the next one starts."""

    pos: np.ndarray
    vel: np.ndarray
    acc: np.ndarray


def expected_shape(order: int | None, n: int) -> tuple[int, ...]:
    """The action shape that an interpolation order takes for n joints."""
    if order in (1, 2):
        return (n,)
    if order in (3, 4, -1):
        return (2, n)
    if order == 5:
        return (3, n)
    if order is None:
        return (SUBSTEPS, 3, n)
    raise ValueError(f"unknown interpolation order {order!r}; choose one of {INTERPOLATION_ORDERS}")


def _check_values(arr: np.ndarray) -> None:
    # one reduction on the usual path: NaN fails the comparison like a value that is too large
    if arr.size and not np.abs(arr).max() <= MAX_COMMAND_MAGNITUDE:
        if not np.isfinite(arr).all():
            raise ValueError("action contains NaN or infinite values")
        raise ValueError(f"action has values beyond +-{MAX_COMMAND_MAGNITUDE:g} (largest {np.abs(arr).max():.3g})")


def validate_action(action: np.ndarray, order: int | None, n: int) -> np.ndarray:
    """Return the action as a float array, or raise ValueError naming the expected shape or the bad values
    (NaN, infinite, or beyond :data:`MAX_COMMAND_MAGNITUDE`)."""
    shape = expected_shape(order, n)
    if isinstance(action, np.ndarray) and action.dtype == np.float64 and action.shape == shape:
        _check_values(action)
        return action
    try:
        arr = np.asarray(action, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"action is not numeric: {exc}") from None
    if arr.shape != shape:
        raise ValueError(f"interpolation order {order} expects an action of shape {shape}, got {arr.shape}")
    _check_values(arr)
    return arr


def command_torque_bound(spec: RobotSpec) -> np.ndarray:
    """Per joint, the bound at which the state-independent torque part Kp q_c + Kd dq_c + ff may be clamped.

    The state-dependent rest, -Kp q - Kd dq + g(q), is below Kp (2 q_lim) + Kd (10 v_lim) + tau_lim for any state
    inside twice the joint range and ten times the velocity limit (gravity alone stays below the torque limit).
    Beyond the bound the final torque is saturated at the torque limit whether the part is clamped or not, so the
    clamp changes nothing that reaches the joint; it only keeps MuJoCo's control finite and small.
    """
    q_lim = np.abs(spec.joint_pos_limit).max(axis=0)
    v_lim = spec.joint_vel_limit[1]
    return 2.0 * spec.torque_limit + spec.kp * 2.0 * q_lim + spec.kd * _BOUND_SPEED_FACTOR * v_lim


def interpolate(action: np.ndarray, order: int | None, start: SegmentState) -> tuple[np.ndarray, np.ndarray,
                                                                                      np.ndarray]:
    """Per-millisecond (pos, vel, acc), each (20, n), of one control segment. ``action`` must be validated."""
    p0, v0, a0 = start.pos, start.vel, start.acc
    if order is None:
        return action[:, 0].copy(), action[:, 1].copy(), action[:, 2].copy()
    if order == 1:
        rows = (p0, action)
    elif order == 2:
        # The reference drops the start velocity when the target is (almost) where the segment starts.
        v = np.zeros_like(v0) if np.linalg.norm(action - p0) < 1e-3 else v0
        rows = (p0, v, action)
    elif order in (3, -1):
        rows = (p0, v0, action[0], action[1])
    elif order == 4:
        rows = (p0, v0, a0, action[0], action[1])
    elif order == 5:
        rows = (p0, v0, a0, action[0], action[1], action[2])
    else:
        raise ValueError(f"unknown interpolation order {order!r}")
    boundary = np.empty((len(rows), p0.shape[0]))
    for i, row in enumerate(rows):
        boundary[i] = row
    samples = _SEGMENT_MAPS[order] @ boundary
    return samples[:SUBSTEPS], samples[SUBSTEPS:2 * SUBSTEPS], samples[2 * SUBSTEPS:]


_LIMITER_BOUNDS: dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}


def _limiter_bounds(spec: RobotSpec) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Where the limiter cannot act: at least v_lim / k inside the limits the velocity window is the full
    [-v_lim, v_lim], so a sample there is untouched if its velocity and its rate from the previous one are within
    v_lim. Returns (centre, half width of that inner box, per-millisecond rate limit); cached per robot kind."""
    if spec.kind not in _LIMITER_BOUNDS:
        low, high = spec.joint_pos_limit
        vlim = spec.joint_vel_limit[1]
        _LIMITER_BOUNDS[spec.kind] = (0.5 * (low + high), 0.5 * (high - low) - vlim / SAFETY_LIMITER_GAIN,
                                      vlim * SIM_DT)
    return _LIMITER_BOUNDS[spec.kind]


def apply_safety_limiter(pos: np.ndarray, vel: np.ndarray, prev_cmd: np.ndarray, spec: RobotSpec
                         ) -> tuple[np.ndarray, np.ndarray]:
    """ROS-style position/velocity limiter over the 20 samples; returns the commanded (q_c, dq_c).

    v_min = clip(-k (q_prev - q_low), +-v_lim), v_max = clip(-k (q_prev - q_high), +-v_lim); dq_c = clip(dq_d, v_min,
    v_max); q_c = clip(q_d, q_prev + v_min dt, q_prev + v_max dt), with q_prev the previous millisecond's q_c.
    Fast path: if no sample would be clipped (the usual case), q_c = q_d exactly and no Python loop runs.
    """
    low, high = spec.joint_pos_limit
    vlim = spec.joint_vel_limit[1]
    k = SAFETY_LIMITER_GAIN
    centre, inner_half_width, rate_limit = _limiter_bounds(spec)
    q_prev = np.empty_like(pos)
    q_prev[0] = prev_cmd
    q_prev[1:] = pos[:-1]
    if ((np.abs(q_prev - centre) <= inner_half_width).all() and (np.abs(vel) <= vlim).all()
            and (np.abs(pos - q_prev) <= rate_limit).all()):
        return pos, vel
    q_c = np.empty_like(pos)
    dq_c = np.empty_like(vel)
    prev = prev_cmd
    for i in range(pos.shape[0]):
        vmin = np.clip(k * (low - prev), -vlim, vlim)
        vmax = np.clip(k * (high - prev), -vlim, vlim)
        dq_c[i] = np.clip(vel[i], vmin, vmax)
        q_c[i] = np.clip(pos[i], prev + vmin * SIM_DT, prev + vmax * SIM_DT)
        prev = q_c[i]
    return q_c, dq_c


class JointController:
    """Per-robot command pipeline state: the interpolation segment, the limiter memory, the dynamics model."""

    def __init__(self, spec: RobotSpec, interpolation_order: int | None = 3,
                 dynamics: RobotModel | None = None) -> None:
        expected_shape(interpolation_order, spec.n_joints)  # validates the order
        self.spec = spec
        self.order = interpolation_order
        # Gravity is compensated inside MuJoCo; this model gives M(q) and the Coriolis/centrifugal term only.
        self.dynamics = dynamics if dynamics is not None else RobotModel(spec.kind, gravity=False)
        if self.dynamics.model.opt.gravity.any():
            raise ValueError("the controller's dynamics model must have gravity off (MuJoCo compensates gravity)")
        n = spec.n_joints
        self.segment = SegmentState(np.zeros(n), np.zeros(n), np.zeros(n))
        self.prev_cmd = np.zeros(n)
        self.torque_bound = command_torque_bound(spec)
        self._torque_floor = -self.torque_bound

    def reset(self, q: np.ndarray, dq: np.ndarray | None = None) -> None:
        """Restart the segment and the limiter from the true state."""
        dq = np.zeros_like(q) if dq is None else dq
        self.segment = SegmentState(q.copy(), dq.copy(), np.zeros_like(q))
        self.prev_cmd = q.copy()

    def plan(self, action: np.ndarray, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """The (20, n) state-independent torque part Kp q_c + Kd dq_c + ff for one control step.

        ``action`` must already be validated; q, dq are the observed joint state at the start of the step.
        """
        pos, vel, acc = interpolate(action, self.order, self.segment)
        self.segment = SegmentState(pos[-1].copy(), vel[-1].copy(), acc[-1].copy())
        q_c, dq_c = apply_safety_limiter(pos, vel, self.prev_cmd, self.spec)
        self.prev_cmd = q_c[-1].copy()
        self.dynamics.set_state(q, dq)
        mass, bias = self.dynamics.dynamics_terms()
        # rows: Kp q_c + Kd dq_c + M acc + c (M is symmetric, so acc_i^T M = (M acc_i)^T)
        base = self.spec.kp * q_c + self.spec.kd * dq_c + acc @ mass + bias
        np.minimum(base, self.torque_bound, out=base)
        return np.maximum(base, self._torque_floor, out=base)
