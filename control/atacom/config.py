"""ATACOM configuration: one frozen dataclass of validated settings and its YAML loader.

The dataclass defaults are the shipped defaults; a user YAML file or keyword overrides change any subset of them.
Every key has one rule (``control.params``) so that a typo fails loudly (a ``ValueError`` naming the key) instead of
silently running with a default. docs/atacom.md explains each setting.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

from arena.specs import CONTROL_DT
from arena.yaml_files import read_yaml
from control.params import check_fields, choice, flag, from_mapping, number, param

LEVELS = ("acceleration", "velocity")
SLACK_TYPES = ("linear", "exp", "soft_corner")
HEIGHT_MODES = ("band", "equality")
DRIFT_COMPENSATION_TYPES = ("vanilla", "enforced")
#: gains bounded by the control rate (lambda dt <= 1)
_RATE = 1.0 / CONTROL_DT


def _gain(high: float = 50.0) -> Any:
    return number(0.0, high, open_low=True)


@dataclass(frozen=True)
class AtacomConfig:
    """Settings of the ATACOM controller (units in brackets; see docs/atacom.md for the meaning of each)."""

    section: ClassVar[str] = "atacom_config"

    level: str = param("acceleration", choice(*LEVELS),
                       "'acceleration' (state q, dq; control ddq) or 'velocity' (state q; control dq)")
    acc_scale: float = param(0.9, number(0.0, 1.0, open_low=True),
                             "fraction of the robot's joint acceleration limit used as the action scale a_bar")
    vel_fraction: float = param(0.9, number(0.0, 1.0, open_low=True),
                                "joint-velocity bound of the controller as a fraction of the evaluator's (0.95 v_max)")
    joint_pos_margin: float = param(0.05, number(0.0, 0.5, open_high=True),
                                    "[rad] inside the evaluator's joint position bound (0.95 of the limit)")
    ee_margin: float = param(0.02, number(0.0, 0.2, open_high=True),
                             "[m] inside the evaluator's EE x lower bound and |y| bound")
    ee_x_upper: float | None = param(1.3, number(0.7, 2.5, nullable=True, open_low=True, open_high=True),
                                     "[m] EE x upper bound (robot frame), keeps the arm off its stretched "
                                     "singularity; null disables the row")
    link_margin: float = param(0.02, number(0.0, 0.3, open_high=True),
                               "[m] above the evaluator's elbow/wrist minimum height (iiwa)")
    height_mode: str = param("band", choice(*HEIGHT_MODES),
                             "'band' (two inequality rows at h +- height_band) or 'equality' (one row z = h; "
                             "removes one action dimension)")
    height_band: float = param(0.005, number(0.0, 0.02, open_low=True, open_high=True),
                               "[m] half width of the EE height band")
    zeta_joint: float = param(3.0, _gain(), "[1/s] viability gain of the joint rows: k_tilde = zeta k + dk/dt")
    zeta_ee: float = param(4.0, _gain(), "[1/s] viability gain of the EE box rows")
    zeta_height: float = param(10.0, _gain(), "[1/s] viability gain of the EE height rows")
    zeta_link: float = param(4.0, _gain(), "[1/s] viability gain of the elbow/wrist height rows")
    slack_type: str = param("exp", choice(*SLACK_TYPES), "slack dynamics mu_dot = alpha(mu) u_mu: the form of alpha")
    slack_beta: float = param(3.0, _gain(100.0), "slack steepness beta")
    slack_vs: float = param(2.0, _gain(1000.0), "scale of the 'exp' slack: alpha = v_s (exp(beta mu) - 1)")
    slack_tol: float = param(1e-6, number(0.0, 1e-2, open_low=True), "slack tolerance: alpha within [tol, 1/tol]")
    error_gain: float = param(25.0, number(0.0, _RATE), "[1/s] error correction gain lambda; lambda * dt <= 1")
    drift_compensation: str = param("vanilla", choice(*DRIFT_COMPENSATION_TYPES),
                                    "'vanilla' (one least-squares solve) or 'enforced' (drift cancelled through the "
                                    "joints first)")
    drift_clipping: bool = param(True, flag(),
                                 "compensate only drift toward violation (psi <- max(psi, 0) on inequality rows)")
    release_receding_rows: bool = param(True, flag(), "decouple satisfied rows that the intended command moves "
                                        "away from (against sticky boundaries)")
    basis_smoothing: bool = param(True, flag(), "align the null-space basis to T0 by the Procrustes step (false: "
                                  "raw QR basis, for comparison only)")
    safety_kp: float = param(5.0, _gain(_RATE),
                             "[1/s] safety net: soft position limit gain (velocity bound toward a joint limit)")
    safety_kv: float = param(20.0, _gain(_RATE), "[1/s] safety net: velocity tracking gain of the acceleration bounds")
    action_smoothing: float = param(1.0, number(0.0, 1.0, open_low=True),
                                    "action low-pass a_f <- (1 - rho) a_f + rho a; 1 disables")
    resync_threshold: float = param(0.1, number(0.0, 1.0, open_low=True), "[rad] re-sync the integrated command "
                                    "to the observation when they differ by more than this (max norm)")
    ee_velocity_time_constant: float = param(0.04, number(CONTROL_DT, 1.0), "[s] time constant with which "
                                             "project_ee_velocity asks for the desired joint velocity")
    posture_gain: float = param(2.0, number(0.0, 50.0), "[1/s] gain of the posture term toward q0 in the EE null "
                                "space (project_ee_velocity)")
    height_gain: float = param(10.0, number(0.0, _RATE),
                               "[1/s] gain that pulls the EE back to the desired height in project_ee_velocity")
    posture_scaling: bool = param(False, flag(),
                                  "project_ee_velocity scales the posture term down where the joints would pass "
                                  "their velocity bound (the EE motion keeps priority); false: the rows clip both")

    def __post_init__(self) -> None:
        check_fields(self)

    @property
    def error_gain_dt(self) -> float:
        return self.error_gain * CONTROL_DT


def validate_config_values(values: dict[str, Any]) -> dict[str, Any]:
    """Check names, types and ranges of some config keys; return them as the config holds them (ints given for
    floats become floats). Raises ValueError naming the key."""
    cfg = from_mapping(AtacomConfig, values)
    return {key: getattr(cfg, key) for key in values}


def _read_yaml(path: Path) -> dict[str, Any]:
    data = read_yaml(path, "ATACOM config")
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise ValueError(f"ATACOM config {path} must be a mapping of keys to values, got {type(data).__name__}")
    return data


def load_atacom_config(path: str | Path | None = None, **overrides: Any) -> AtacomConfig:
    """The shipped defaults, updated by the YAML file at ``path`` (if given) and then by keyword overrides."""
    values = _read_yaml(Path(path)) if path is not None else {}
    values.update(overrides)
    return from_mapping(AtacomConfig, values)
