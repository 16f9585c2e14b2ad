"""ATACOM: the shared safe low-level controller (acceleration or velocity level) for iiwa14 and planar3."""

from control.atacom.config import AtacomConfig, load_atacom_config
from control.atacom.controller import AtacomController, StepInfo

__all__ = ["AtacomConfig", "AtacomController", "StepInfo", "load_atacom_config"]
