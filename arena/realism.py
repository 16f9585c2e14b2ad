"""Realism profiles: what separates the public simulator from the challenge servers (docs/arena.md).

The challenge servers were known to add observation error and a model gap without publishing magnitudes, so
these are our choices, documented in docs/arena.md:

- ``ideal``: the public reference simulator, exact observations, nominal model.
- ``noisy``: puck position noise with the standard deviations the reference baseline's Kalman filter was tuned
  for (R = diag(5.07e-7, 8.40e-7, 1.66e-3) -> 0.71 mm, 0.92 mm, 0.041 rad), puck velocity observed as the finite
  difference of those noisy positions (as a tracking system would give), a one-step (20 ms) observation delay, and
  a model gap drawn per episode: puck damping x U[0.6, 1.4], rim damping ratio x U[0.6, 1.4] (normal restitution
  about 0.67-0.83 instead of 0.76) and every link mass x U[0.95, 1.05]. The controller's robot-only model keeps the
  nominal masses, so the gap is real.

A profile can also be given as a YAML file with the same fields; unknown fields and bad ranges are errors.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from pathlib import Path

from arena.yaml_files import read_yaml


@dataclass(frozen=True)
class RealismProfile:
    """Perturbations of observations and of the simulated model; all random draws come from the world's seed."""

    name: str = "ideal"
    #: standard deviation of the observed puck x, y (m) and yaw (rad)
    puck_position_noise: tuple[float, float, float] = (0.0, 0.0, 0.0)
    #: observe puck velocity as the finite difference of observed positions instead of the simulator's
    puck_velocity_from_positions: bool = False
    #: whole control steps between the state and the observation an agent sees
    observation_delay_steps: int = 0
    #: per-episode uniform scale ranges of the simulated model (lo, hi)
    puck_damping_scale: tuple[float, float] = (1.0, 1.0)
    rim_damping_ratio_scale: tuple[float, float] = (1.0, 1.0)
    link_mass_scale: tuple[float, float] = (1.0, 1.0)

    def __post_init__(self) -> None:
        if len(self.puck_position_noise) != 3 or any(s < 0 for s in self.puck_position_noise):
            raise ValueError(f"realism {self.name!r}: puck_position_noise must be three non-negative numbers")
        if not isinstance(self.observation_delay_steps, int) or self.observation_delay_steps < 0:
            raise ValueError(f"realism {self.name!r}: observation_delay_steps must be a non-negative integer")
        for f in ("puck_damping_scale", "rim_damping_ratio_scale", "link_mass_scale"):
            lo, hi = getattr(self, f)
            if not (0 < lo <= hi):
                raise ValueError(f"realism {self.name!r}: {f} must be a range 0 < lo <= hi, got {(lo, hi)}")

    @property
    def perturbs_model(self) -> bool:
        return any(getattr(self, f) != (1.0, 1.0)
                   for f in ("puck_damping_scale", "rim_damping_ratio_scale", "link_mass_scale"))


PROFILES: dict[str, RealismProfile] = {
    "ideal": RealismProfile(),
    "noisy": RealismProfile(
        name="noisy",
        puck_position_noise=(0.00071, 0.00092, 0.041),
        puck_velocity_from_positions=True,
        observation_delay_steps=1,
        puck_damping_scale=(0.6, 1.4),
        rim_damping_ratio_scale=(0.6, 1.4),
        link_mass_scale=(0.95, 1.05),
    ),
}


def load_realism(profile: str | RealismProfile) -> RealismProfile:
    """A built-in profile by name, a profile object, or a YAML file path."""
    if isinstance(profile, RealismProfile):
        return profile
    if profile in PROFILES:
        return PROFILES[profile]
    path = Path(profile)
    if path.suffix not in (".yaml", ".yml"):
        raise ValueError(f"unknown realism profile {profile!r}; built-in: {sorted(PROFILES)}, or a .yaml file")
    raw = read_yaml(path, "realism profile")
    if not isinstance(raw, dict):
        raise ValueError(f"realism profile {path} must be a mapping of fields")
    known = {f.name for f in fields(RealismProfile)}
    unknown = set(raw) - known
    if unknown:
        raise ValueError(f"realism profile {path}: unknown fields {sorted(unknown)}; known: {sorted(known)}")
    raw.setdefault("name", path.stem)
    try:
        return RealismProfile(**{k: tuple(v) if isinstance(v, list) else v for k, v in raw.items()})
    except TypeError as exc:
        raise ValueError(f"realism profile {path}: {exc}") from None
