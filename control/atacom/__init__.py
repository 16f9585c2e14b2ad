"""ATACOM: the shared safe low-level controller (acceleration or velocity level) for iiwa14 and planar3."""

from control.atacom.config import AtacomConfig, load_atacom_config
from control.atacom.controller import (
    DEFAULT_POSTURE_JOINTS,
    DEFAULT_POSTURE_RANGE,
    AtacomController,
    PostureAction,
    StepInfo,
)

__all__ = ["DEFAULT_POSTURE_JOINTS", "DEFAULT_POSTURE_RANGE", "AtacomConfig", "AtacomController", "PostureAction",
           "StepInfo", "load_atacom_config"]
