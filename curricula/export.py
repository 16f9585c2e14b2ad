"""Export a trained SB3 SAC model as a weights-only skill checkpoint (the format of :mod:`policies.learned`).

sb3-contrib's TQC has SAC's actor; the SBX learners (SAC and TQC of the optional jax extra) have the same squashed
Gaussian actor as Flax ``Dense`` layers (kernel = the transposed weight), exported alike.

Only the deterministic actor is kept: SB3's ``Actor`` maps the (flattened) observation through the ``latent_pi``
MLP to the Gaussian mean ``mu`` and squashes it with tanh; the log-std head, the critics and the replay buffer are
what training needs, not play. The observations must be the task env's own ``learning`` vectors (no
``VecNormalize`` or other rescaling wrapper): the layout scales them itself, and the checkpoint records its scaling.
A residual skill's model (trained in ``curricula.residual.ResidualAction``) observes the scripted action after them
and is exported with its ``residual_scale``.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from gymnasium import spaces
from stable_baselines3 import SAC
from stable_baselines3.common.torch_layers import FlattenExtractor
from torch import nn

from control.atacom import AtacomConfig, AtacomController, PostureAction
from policies.learned import CheckpointError, ObservationSpec, write_checkpoint

#: the torch activation classes the checkpoint format can name
_ACTIVATION_NAMES: dict[type[nn.Module], str] = {nn.ReLU: "relu", nn.Tanh: "tanh", nn.ELU: "elu"}


def _activation_name(module: nn.Module) -> str:
    name = _ACTIVATION_NAMES.get(type(module))
    if name is None or (isinstance(module, nn.ELU) and module.alpha != 1.0):
        raise CheckpointError(f"the actor's activation {module!r} cannot be exported; use one of "
                              f"{[cls.__name__ for cls in _ACTIVATION_NAMES]} (ELU with alpha 1)")
    return name


def _squashed_gaussian_learners() -> tuple[type, ...]:
    """The learners whose actor is SB3's squashed Gaussian (latent_pi, mu, log_std): SAC, and TQC where installed."""
    try:
        from sb3_contrib import TQC
    except ImportError:
        return (SAC,)
    return (SAC, TQC)


def _sbx_actor_tensors(model: Any) -> tuple[tuple[int, ...], str, dict[str, np.ndarray]]:
    """SBX's SquashedGaussianActor: Dense_0 .. Dense_{k-1} hidden (with the policy's activation), Dense_k the mean,
    Dense_{k+1} the log-std (not exported)."""
    policy = model.policy
    # by name: a loaded model's activation is an unpickled copy of jax.nn's function, not the same object
    activation = getattr(policy.activation_fn, "__name__", None)
    if activation not in ("relu", "tanh", "elu"):
        raise CheckpointError(f"the SBX actor's activation {policy.activation_fn!r} cannot be exported; use relu, tanh "
                              "or elu")
    params = policy.actor_state.params["params"]
    layers = sorted((k for k in params if k.startswith("Dense_")), key=lambda k: int(k.split("_")[1]))
    if set(params) != set(layers) or len(layers) < 2:
        raise CheckpointError(f"the SBX actor has layers {sorted(params)}; only SquashedGaussianActor's Dense layers "
                              "can be exported")
    tensors: dict[str, np.ndarray] = {}
    hidden: list[int] = []
    for i, name in enumerate(layers[:-2]):
        kernel = np.asarray(params[name]["kernel"], dtype=np.float32)
        tensors[f"latent.{i}.weight"] = kernel.T.copy()
        tensors[f"latent.{i}.bias"] = np.asarray(params[name]["bias"], dtype=np.float32)
        hidden.append(kernel.shape[1])
    mean = params[layers[-2]]
    tensors["mu.weight"] = np.asarray(mean["kernel"], dtype=np.float32).T.copy()
    tensors["mu.bias"] = np.asarray(mean["bias"], dtype=np.float32)
    return tuple(hidden), activation, tensors


def actor_tensors(model: SAC) -> tuple[tuple[int, ...], str, dict[str, np.ndarray]]:
    """The hidden sizes, the activation name and the tensors (named as the checkpoint format names them) of the
    deterministic actor of ``model``; an actor the format cannot express raises CheckpointError."""
    if type(model).__module__.startswith("sbx.") and hasattr(model.policy, "actor_state"):
        return _sbx_actor_tensors(model)
    if not isinstance(model, _squashed_gaussian_learners()):
        raise CheckpointError(f"export_sac_actor takes a stable_baselines3 SAC or sb3-contrib TQC model, got "
                              f"{type(model).__name__}")
    actor = model.policy.actor
    if actor.use_sde:
        raise CheckpointError("the actor uses gSDE (its deterministic action clips the mean); export a model trained "
                              "with use_sde=False")
    if not isinstance(actor.features_extractor, FlattenExtractor):
        raise CheckpointError(f"the actor's features extractor is {type(actor.features_extractor).__name__}; only "
                              "the flat observation (FlattenExtractor) can be exported")
    hidden: list[int] = []
    activations: set[str] = set()
    tensors: dict[str, np.ndarray] = {}
    modules = list(actor.latent_pi)
    for index, module in enumerate(modules):
        if isinstance(module, nn.Linear):
            if index + 1 >= len(modules):
                raise CheckpointError("the actor's latent_pi ends in a Linear layer without an activation")
            activations.add(_activation_name(modules[index + 1]))
            tensors[f"latent.{len(hidden)}.weight"] = module.weight.detach().cpu().numpy()
            tensors[f"latent.{len(hidden)}.bias"] = module.bias.detach().cpu().numpy()
            hidden.append(module.out_features)
        elif index == 0 or not isinstance(modules[index - 1], nn.Linear):
            raise CheckpointError(f"the actor's latent_pi is not Linear/activation pairs: {actor.latent_pi}")
    if len(activations) > 1:
        raise CheckpointError(f"the actor's hidden layers mix activations {sorted(activations)}")
    if not isinstance(actor.mu, nn.Linear):
        raise CheckpointError(f"the actor's mean head is {type(actor.mu).__name__}, not a Linear layer")
    tensors["mu.weight"] = actor.mu.weight.detach().cpu().numpy()
    tensors["mu.bias"] = actor.mu.bias.detach().cpu().numpy()
    # with no hidden layer the activation is never applied; SB3's default names it
    activation = activations.pop() if activations else _activation_name(actor.activation_fn())
    return tuple(hidden), activation, tensors


def export_sac_actor(model: SAC, out_dir: str | Path, skill: str, robot: str, atacom_config: AtacomConfig,
                     training: Mapping[str, Any], evaluation: Mapping[str, Any],
                     observed_weights: Mapping[str, float] | None = None, observe_command: bool = False,
                     residual_scale: float | None = None, ee_speed_max: float | None = None,
                     puck_relative: bool = False, ee_posture: PostureAction | None = None) -> Path:
    """Write the deterministic actor of a trained SAC ``model`` as a skill checkpoint directory ``out_dir``.

    ``skill`` is the agent state it plays (``defend``, ...), ``robot`` and ``atacom_config`` the task env's robot and
    the full config of its ATACOM action wrapper, ``training`` (algorithm, hyper-parameters, steps, seed, command)
    and ``evaluation`` (figures) free-form JSON records, ``observed_weights`` the importance coefficients the actor
    observes (a model trained with ``observe_weights``), in the env's feature order, ``observe_command`` whether it
    observes the controller's command observation (a model trained with ``observe_command``), ``residual_scale``
    None for a plain skill, the scale of a residual one (a model trained in ``ResidualAction`` with that scale: it
    observes the scripted action last), ``ee_speed_max`` None for an actor of ATACOM actions, the speed of a model
    trained with the EE-velocity action (``EeVelocityAction``: 2 actions), ``puck_relative`` whether it observes the
    puck relative to the EE (the env's ``observe_puck_relative``), ``ee_posture`` (with ``ee_speed_max``) the
    posture part of an ``ee_velocity_posture`` action (2 + k actions). Refuses (CheckpointError) a model whose
    spaces do not match the learning layout (with those blocks) and the action dimension.
    """
    if not isinstance(atacom_config, AtacomConfig):
        raise CheckpointError(f"atacom_config must be the AtacomConfig the model was trained with, got "
                              f"{type(atacom_config).__name__}")
    hidden, activation, tensors = actor_tensors(model)
    controller = AtacomController(robot, atacom_config)
    command_size = controller.command_observation_size if observe_command else 0
    scripted_size = 0 if residual_scale is None else controller.action_dim
    expected_obs = ObservationSpec.of_layout(robot, observed_weights, command_size, scripted_size, puck_relative).size
    if not isinstance(model.observation_space, spaces.Box) or model.observation_space.shape != (expected_obs,):
        what = " with the scripted action" if scripted_size else ""
        raise CheckpointError(f"the model observes {model.observation_space}, the learning layout of {robot}{what} "
                              f"has shape ({expected_obs},)")
    if ee_posture is not None and ee_speed_max is None:
        raise CheckpointError("ee_posture is a part of the EE-velocity action: give ee_speed_max too")
    action_dim = (controller.action_dim if ee_speed_max is None
                  else 2 if ee_posture is None else 2 + ee_posture.size)
    space = model.action_space
    if (not isinstance(space, spaces.Box) or space.shape != (action_dim,) or not np.all(space.low == -1.0)
            or not np.all(space.high == 1.0)):
        interface = "ATACOM" if ee_speed_max is None else "EE-velocity" if ee_posture is None \
            else "EE-velocity-posture"
        raise CheckpointError(f"the model acts in {space}, the {interface} action space is Box(-1, 1, "
                              f"({action_dim},))")
    return write_checkpoint(out_dir, skill=skill, robot=robot, atacom_config=atacom_config, hidden_sizes=hidden,
                            activation=activation, tensors=tensors, training=training, evaluation=evaluation,
                            observed_weights=observed_weights, observe_command=observe_command,
                            residual_scale=residual_scale, ee_speed_max=ee_speed_max, puck_relative=puck_relative,
                            ee_posture=ee_posture)
