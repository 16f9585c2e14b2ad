"""ATACOM configuration: one frozen dataclass of validated settings and its YAML loader.

The shipped defaults live in ``control/atacom/default.yaml``; a user file overrides any subset of its keys. Every key
is checked for name, type and range so that a typo fails loudly (``ValueError`` naming the key) instead of silently
running with a default.
"""

from __future__ import annotations

from dataclasses import dataclass, fields, replace
from pathlib import Path
from typing import Any

import yaml

from arena.specs import CONTROL_DT

DEFAULT_CONFIG_PATH = Path(__file__).resolve().parent / "default.yaml"

LEVELS = ("acceleration", "velocity")
SLACK_TYPES = ("linear", "exp", "soft_corner")
HEIGHT_MODES = ("band", "equality")
DRIFT_COMPENSATION_TYPES = ("vanilla", "enforced")


@dataclass(frozen=True)
class AtacomConfig:
    """Settings of the ATACOM controller (units in brackets; see docs/atacom.md for the meaning of each)."""

    #: 'acceleration' (state q, dq; control ddq) or 'velocity' (state q; control dq)
    level: str = "acceleration"
    #: fraction of the robot's joint acceleration limit used as the action scale a_bar
    acc_scale: float = 0.9
    #: joint-velocity bound of the controller as a fraction of the evaluator's bound (0.95 v_max)
    vel_fraction: float = 0.9
    #: [rad] inside the evaluator's joint position bound (0.95 of the limit)
    joint_pos_margin: float = 0.05
    #: [m] inside the evaluator's EE x lower bound and |y| bound
    ee_margin: float = 0.02
    #: [m] EE x upper bound (robot frame), keeps the arm off its stretched singularity; None disables the row
    ee_x_upper: float | None = 1.3
    #: [m] above the evaluator's elbow/wrist minimum height (iiwa)
    link_margin: float = 0.02
    #: 'band' (two inequality rows at h +- height_band) or 'equality' (one row z = h; removes one action dimension)
    height_mode: str = "band"
    #: [m] half width of the EE height band
    height_band: float = 0.005
    #: [1/s] viability gains: k_tilde = zeta k + dk/dt (position rows at acceleration level)
    zeta_joint: float = 3.0
    zeta_ee: float = 4.0
    zeta_height: float = 10.0
    zeta_link: float = 4.0
    #: slack dynamics mu_dot = alpha(mu) u_mu
    slack_type: str = "exp"
    slack_beta: float = 3.0
    #: scale of the 'exp' slack: alpha = v_s (exp(beta mu) - 1)
    slack_vs: float = 2.0
    slack_tol: float = 1e-6
    #: [1/s] error correction gain lambda; lambda * dt <= 1
    error_gain: float = 25.0
    #: 'vanilla' (one least-squares solve) or 'enforced' (drift cancelled through the joints first)
    drift_compensation: str = "vanilla"
    #: compensate only drift toward violation (psi <- max(psi, 0) on inequality rows)
    drift_clipping: bool = True
    #: decouple satisfied rows that the intended command moves away from (against sticky boundaries)
    release_receding_rows: bool = True
    #: align the null-space basis to T0 by the Procrustes step (False: raw QR basis, for comparison only)
    basis_smoothing: bool = True
    #: [1/s] safety net: soft position limit gain (velocity bound toward a joint limit)
    safety_kp: float = 5.0
    #: [1/s] safety net: velocity tracking gain of the acceleration bounds
    safety_kv: float = 20.0
    #: action low-pass a_f <- (1 - rho) a_f + rho a; 1 disables
    action_smoothing: float = 1.0
    #: [rad] re-sync the integrated command to the observation when they differ by more than this (max norm)
    resync_threshold: float = 0.1
    #: [s] time constant with which project_ee_velocity asks for the desired joint velocity
    ee_velocity_time_constant: float = 0.04
    #: [1/s] gain of the posture term toward q0 in the EE null space (project_ee_velocity)
    posture_gain: float = 2.0
    #: [1/s] gain that pulls the EE back to the desired height in project_ee_velocity
    height_gain: float = 10.0

    @property
    def error_gain_dt(self) -> float:
        return self.error_gain * CONTROL_DT


# name -> (allowed python types, check, description of the valid range)
_RULES: dict[str, tuple[tuple[type, ...], Any, str]] = {
    "level": ((str,), lambda v: v in LEVELS, f"one of {LEVELS}"),
    "acc_scale": ((float, int), lambda v: 0 < v <= 1, "in (0, 1]"),
    "vel_fraction": ((float, int), lambda v: 0 < v <= 1, "in (0, 1]"),
    "joint_pos_margin": ((float, int), lambda v: 0 <= v < 0.5, "in [0, 0.5) rad"),
    "ee_margin": ((float, int), lambda v: 0 <= v < 0.2, "in [0, 0.2) m"),
    "ee_x_upper": ((float, int, type(None)), lambda v: v is None or 0.7 < v < 2.5, "None or in (0.7, 2.5) m"),
    "link_margin": ((float, int), lambda v: 0 <= v < 0.3, "in [0, 0.3) m"),
    "height_mode": ((str,), lambda v: v in HEIGHT_MODES, f"one of {HEIGHT_MODES}"),
    "height_band": ((float, int), lambda v: 0 < v < 0.02, "in (0, 0.02) m"),
    "zeta_joint": ((float, int), lambda v: 0 < v <= 50, "in (0, 50] 1/s"),
    "zeta_ee": ((float, int), lambda v: 0 < v <= 50, "in (0, 50] 1/s"),
    "zeta_height": ((float, int), lambda v: 0 < v <= 50, "in (0, 50] 1/s"),
    "zeta_link": ((float, int), lambda v: 0 < v <= 50, "in (0, 50] 1/s"),
    "slack_type": ((str,), lambda v: v in SLACK_TYPES, f"one of {SLACK_TYPES}"),
    "slack_beta": ((float, int), lambda v: 0 < v <= 100, "in (0, 100]"),
    "slack_vs": ((float, int), lambda v: 0 < v <= 1000, "in (0, 1000]"),
    "slack_tol": ((float, int), lambda v: 0 < v <= 1e-2, "in (0, 1e-2]"),
    "error_gain": ((float, int), lambda v: 0 <= v * CONTROL_DT <= 1,
                   f"in [0, {1 / CONTROL_DT:g}] 1/s (lambda dt <= 1)"),
    "drift_compensation": ((str,), lambda v: v in DRIFT_COMPENSATION_TYPES, f"one of {DRIFT_COMPENSATION_TYPES}"),
    "drift_clipping": ((bool,), lambda v: True, "a bool"),
    "release_receding_rows": ((bool,), lambda v: True, "a bool"),
    "basis_smoothing": ((bool,), lambda v: True, "a bool"),
    "safety_kp": ((float, int), lambda v: 0 < v <= 1 / CONTROL_DT, f"in (0, {1 / CONTROL_DT:g}] 1/s"),
    "safety_kv": ((float, int), lambda v: 0 < v <= 1 / CONTROL_DT, f"in (0, {1 / CONTROL_DT:g}] 1/s"),
    "action_smoothing": ((float, int), lambda v: 0 < v <= 1, "in (0, 1]"),
    "resync_threshold": ((float, int), lambda v: 0 < v <= 1, "in (0, 1] rad"),
    "ee_velocity_time_constant": ((float, int), lambda v: CONTROL_DT <= v <= 1, f"in [{CONTROL_DT}, 1] s"),
    "posture_gain": ((float, int), lambda v: 0 <= v <= 50, "in [0, 50] 1/s"),
    "height_gain": ((float, int), lambda v: 0 <= v <= 1 / CONTROL_DT, f"in [0, {1 / CONTROL_DT:g}] 1/s"),
}

assert set(_RULES) == {f.name for f in fields(AtacomConfig)}, "every config field needs a validation rule"


def validate_config_values(values: dict[str, Any]) -> dict[str, Any]:
    """Check names, types and ranges; return the values with ints promoted to float where a float is expected."""
    out: dict[str, Any] = {}
    for key, value in values.items():
        if key not in _RULES:
            raise ValueError(f"unknown ATACOM config key {key!r}; valid keys: {sorted(_RULES)}")
        types, check, valid = _RULES[key]
        # bool is an int subclass: reject it for numeric keys, and accept only bool for bool keys
        if isinstance(value, bool) != (bool in types) or not isinstance(value, types):
            raise ValueError(f"ATACOM config key {key!r} must be {valid}, got {value!r} ({type(value).__name__})")
        if float in types and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        if not check(value):
            raise ValueError(f"ATACOM config key {key!r} must be {valid}, got {value!r}")
        out[key] = value
    return out


def _read_yaml(path: Path) -> dict[str, Any]:
    with open(path) as fh:
        data = yaml.safe_load(fh)
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise ValueError(f"ATACOM config {path} must be a mapping of keys to values, got {type(data).__name__}")
    return data


def load_atacom_config(path: str | Path | None = None, **overrides: Any) -> AtacomConfig:
    """The shipped defaults, updated by the YAML file at ``path`` (if given) and then by keyword overrides."""
    values = validate_config_values(_read_yaml(DEFAULT_CONFIG_PATH))
    if path is not None:
        values.update(validate_config_values(_read_yaml(Path(path))))
    values.update(validate_config_values(overrides))
    return replace(AtacomConfig(), **values)
