"""Coefficient spaces of the automatic curriculum: importance coefficients written as hyperspherical angles.

The reward of a task with features ``f_1..f_d`` is ``r = sum_i c_i f_i`` with ``sum_i c_i^2 = 1`` and ``c_i >= 0``
(thesis Eq. 5.7-5.8). A teacher does not choose ``c`` directly: it chooses ``d - 1`` angles
``theta in [0, pi/2]^(d-1)``, the standard hyperspherical coordinates of ``c``::

    c_1 = cos(theta_1)
    c_k = sin(theta_1) ... sin(theta_{k-1}) cos(theta_k)        for 1 < k < d
    c_d = sin(theta_1) ... sin(theta_{d-1})

so every point of the box is a valid coefficient vector (unit norm, non-negative) and every such vector has angles
in the box. ``theta = 0`` is the first feature alone, ``theta = (pi/2, ..., pi/2)`` the last feature alone: a space
lists its target feature (the hit task's ``goal``) last, so that the target coefficients are the far corner.

:func:`mix_coefficients` and :func:`rotate_toward` are the two softer changes of coefficients that
:class:`curricula.teachers.CoefficientSmoother` applies per env copy.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

#: the upper bound of every angle: the box [0, pi/2]^(d-1) maps onto the non-negative part of the unit sphere
ANGLE_MAX = math.pi / 2
#: how far outside [0, pi/2] an angle may lie and still be accepted (and clipped): float round-off, not input error
ANGLE_TOLERANCE = 1e-9
#: values per angle of the teams' discretised teachers (3 values, 3^3 = 27 arms for the hit task's 4 features)
VALUES_PER_ANGLE = 3


def _as_vector(values: np.ndarray, what: str, min_length: int) -> np.ndarray:
    array = np.asarray(values, dtype=float)
    if array.ndim != 1 or array.shape[0] < min_length:
        raise ValueError(f"{what} must be a 1-D array of length >= {min_length}, got shape {array.shape}")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{what} must be finite, got {array.tolist()}")
    return array


def check_angles(theta: np.ndarray, dims: int | None = None) -> np.ndarray:
    """``theta`` as a float array, checked: 1-D (of length ``dims`` when given), finite, in [0, pi/2] up to
    :data:`ANGLE_TOLERANCE` (then clipped into the box). Raises ValueError otherwise."""
    array = _as_vector(theta, "theta", 1)
    if dims is not None and array.shape[0] != dims:
        raise ValueError(f"theta must have {dims} angles, got {array.shape[0]}")
    if np.any(array < -ANGLE_TOLERANCE) or np.any(array > ANGLE_MAX + ANGLE_TOLERANCE):
        raise ValueError(f"every angle must lie in [0, pi/2], got {array.tolist()}")
    return np.clip(array, 0.0, ANGLE_MAX)


def angles_to_coefficients(theta: np.ndarray) -> np.ndarray:
    """The non-negative unit vector (length ``len(theta) + 1``) whose hyperspherical angles are ``theta``."""
    angles = check_angles(theta)
    sines = np.concatenate(([1.0], np.cumprod(np.sin(angles))))
    cosines = np.concatenate((np.cos(angles), [1.0]))
    return sines * cosines


def coefficients_to_angles(coefficients: np.ndarray) -> np.ndarray:
    """The angles in [0, pi/2]^(d-1) of ``coefficients`` (length d >= 2, non-negative, not all zero; normalised here,
    so any positive scale gives the same angles). Where the remaining coefficients are all zero the angle is 0."""
    c = _as_vector(coefficients, "coefficients", 2)
    if np.any(c < 0.0):
        raise ValueError(f"coefficients must be non-negative, got {c.tolist()}")
    norm = float(np.linalg.norm(c))
    if norm == 0.0:
        raise ValueError("coefficients must not be all zero")
    c = c / norm
    # tail[k] = ||c[k:]||: theta_k = atan2(||c[k+1:]||, c_k) is exact at both ends of [0, pi/2], unlike arccos
    tail = np.sqrt(np.cumsum((c * c)[::-1])[::-1])
    return np.arctan2(tail[1:], c[:-1])


def angle_grid(dims: int, values_per_angle: int = VALUES_PER_ANGLE) -> np.ndarray:
    """The arms of the discretised teachers: every combination of ``values_per_angle`` evenly spaced values of each
    of ``dims`` angles, shape ``(values_per_angle ** dims, dims)``, in lexicographic order (the last angle varies
    fastest).

    The values include both ends of [0, pi/2]: with the teams' 3 values per angle they are 0, pi/4 and pi/2, so the
    27 arms of the hit task hold the target corner (all pi/2: the goal feature alone), every other feature alone
    (e.g. theta_1 = 0: the first) and mixes of them. The teams' code discretises each angle into 3 values (27 arms);
    the thesis text says 12 arms, which no grid with the same number of values per angle gives for 3 angles.
    Arms are distinct angles, not always distinct coefficients: where theta_k = 0 the later angles do not matter,
    so of the 27 arms the 9 with theta_1 = 0 give the first feature alone and the 3 with theta_1 = pi/4 (or pi/2)
    and theta_2 = 0 give one vector: 15 distinct coefficient vectors in all.
    """
    if not isinstance(dims, int | np.integer) or isinstance(dims, bool) or dims < 1:
        raise ValueError(f"dims must be an integer >= 1, got {dims!r}")
    if not isinstance(values_per_angle, int | np.integer) or isinstance(values_per_angle, bool) \
            or values_per_angle < 2:
        raise ValueError(f"values_per_angle must be an integer >= 2 (both ends of [0, pi/2]), got {values_per_angle!r}")
    values = np.linspace(0.0, ANGLE_MAX, int(values_per_angle))
    return np.array(list(itertools.product(values, repeat=int(dims))), dtype=float)


@dataclass(frozen=True)
class CoefficientSpace:
    """The importance coefficients of named reward features (target feature last), as angles.

    ``features`` are the names a task's ``set_reward_weights`` takes, in the order of the coefficient vector.
    """

    features: tuple[str, ...]

    def __post_init__(self) -> None:
        if not isinstance(self.features, tuple) or len(self.features) < 2:
            raise ValueError(f"a coefficient space needs a tuple of >= 2 feature names, got {self.features!r}")
        if not all(isinstance(name, str) and name for name in self.features):
            raise ValueError(f"feature names must be non-empty strings, got {self.features!r}")
        if len(set(self.features)) != len(self.features):
            raise ValueError(f"feature names must be unique, got {self.features!r}")

    @property
    def dims(self) -> int:
        """The number of angles (one less than the number of features)."""
        return len(self.features) - 1

    def coefficients(self, theta: np.ndarray) -> dict[str, float]:
        """Feature name -> importance coefficient for the angles ``theta`` (length :attr:`dims`)."""
        vector = angles_to_coefficients(check_angles(theta, self.dims))
        return {name: float(value) for name, value in zip(self.features, vector, strict=True)}

    def angles(self, weights: Mapping[str, float]) -> np.ndarray:
        """The angles of raw weights (any positive scale; features not named get 0, an unknown name is an error)."""
        unknown = sorted(set(weights) - set(self.features))
        if unknown:
            raise ValueError(f"unknown feature(s) {unknown}; this space has {list(self.features)}")
        return coefficients_to_angles(np.array([float(weights.get(name, 0.0)) for name in self.features]))



def unit_coefficients(values: np.ndarray, length: int, what: str = "coefficients") -> np.ndarray:
    """``values`` (length ``length``, non-negative, not all zero) scaled to unit norm; ValueError otherwise."""
    c = _as_vector(values, what, 2)
    if c.shape[0] != length:
        raise ValueError(f"{what} must have {length} entries, got {c.shape[0]}")
    if np.any(c < 0.0):
        raise ValueError(f"{what} must be non-negative, got {c.tolist()}")
    norm = float(np.linalg.norm(c))
    if norm == 0.0:
        raise ValueError(f"{what} must not be all zero")
    return c / norm


def mix_coefficients(proposal: np.ndarray, target: np.ndarray, share: float) -> np.ndarray:
    """``(1 - share) proposal + share target`` renormalised: a proposal that keeps ``share`` of the target task
    (both non-negative unit vectors of one length; ``share`` in [0, 1])."""
    if not 0.0 <= float(share) <= 1.0:
        raise ValueError(f"share must lie in [0, 1], got {share!r}")
    p = unit_coefficients(proposal, np.asarray(proposal).shape[-1], "proposal")
    t = unit_coefficients(target, p.shape[0], "target")
    return unit_coefficients((1.0 - share) * p + share * t, p.shape[0], "mixed coefficients")


def rotate_toward(current: np.ndarray, proposal: np.ndarray, max_angle: float) -> np.ndarray:
    """The unit vector ``max_angle`` radians from ``current`` toward ``proposal`` along the great circle through
    them (the renormalised straight line between them), or ``proposal`` itself when it is at most that far.

    Both are non-negative unit vectors of one length, so every point between them is one too and they are at most
    pi/2 apart: a step of (pi/2) / K reaches any proposal within K steps.
    """
    if not (math.isfinite(max_angle) and max_angle > 0.0):
        raise ValueError(f"max_angle must be finite and > 0, got {max_angle!r}")
    end = unit_coefficients(proposal, np.asarray(proposal).shape[-1], "proposal")
    start = unit_coefficients(current, end.shape[0], "current coefficients")
    cosine = float(start @ end)
    if math.acos(min(1.0, cosine)) <= max_angle:
        return end
    orthogonal = end - cosine * start
    moved = math.cos(max_angle) * start + math.sin(max_angle) * orthogonal / np.linalg.norm(orthogonal)
    # between two non-negative vectors the arc stays non-negative; the clip only drops round-off below zero
    return unit_coefficients(np.clip(moved, 0.0, None), end.shape[0], "moved coefficients")
