"""A tiny SB3 SAC model with random weights on the ATACOM defend env, exported as a skill checkpoint (nothing is
trained): what the learned-skill tests load."""

from __future__ import annotations

from pathlib import Path

from stable_baselines3 import SAC
from torch import nn

from agent.hierarchical import ATACOM_OVERRIDES
from control.atacom import AtacomConfig, load_atacom_config
from control.atacom.envs import AtacomAction, make_atacom_env
from curricula.export import export_sac_actor

TRAINING = {"algorithm": "SAC", "steps": 0, "seed": 0, "policy_kwargs": {"net_arch": [16, 16]}}
EVALUATION = {"defend": {"success": 0.25, "episodes": 0}}


def agent_atacom_config() -> AtacomConfig:
    """The hierarchical agent's default ATACOM config (the shipped defaults with the agent's overrides)."""
    return load_atacom_config(None, **ATACOM_OVERRIDES)


def defend_env(cfg: AtacomConfig) -> AtacomAction:
    return make_atacom_env("defend", atacom_config=cfg, robot="iiwa14")


def tiny_sac(env: AtacomAction, net_arch: tuple[int, ...] = (16, 16), activation: type[nn.Module] = nn.ReLU) -> SAC:
    """A SAC model with seeded random weights (seed 0), never trained."""
    return SAC("MlpPolicy", env, policy_kwargs={"net_arch": list(net_arch), "activation_fn": activation},
               buffer_size=10, learning_starts=0, seed=0, device="cpu")


def export_tiny_defend(out_dir: Path, cfg: AtacomConfig | None = None) -> tuple[SAC, Path]:
    """The tiny model on the defend env with ``cfg`` (default: the agent's), exported to ``out_dir``."""
    cfg = cfg or agent_atacom_config()
    model = tiny_sac(defend_env(cfg))
    return model, export_sac_actor(model, out_dir, "defend", "iiwa14", cfg, TRAINING, EVALUATION)
