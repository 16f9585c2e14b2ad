"""Learned skills: the weights-only skill checkpoint and :class:`LearnedSkill`, which plays one.

An SB3 ``.zip`` unpickles Python objects when it is loaded, so a checkpoint from someone else could run code. A skill
checkpoint here is a directory of two files that hold only data:

- ``actor.safetensors``: the deterministic actor's tensors (safetensors: a JSON header and raw float32 arrays);
- ``manifest.json``: what the actor was trained for and with (skill, robot, kind, observation layout and scaling,
  action dimension, the full ATACOM config, network architecture and squashing, training and evaluation records) and
  the sha256 of the weights file.

A checkpoint's ``kind`` is ``plain`` (the actor's action is the skill's action) or ``residual`` (the actor adds
``residual_scale`` times its action to the state's scripted skill's action, which it observes as the last block of
its observation: ``policies.residual``). A manifest without ``kind`` (written before residual skills) is plain, one
without ``observation.scripted_action_size`` observes no scripted action.

The format is written by :func:`write_checkpoint` (``curricula.export`` turns a trained SB3 SAC model into it) and
read by :func:`read_checkpoint`, which checks everything it can without building a network; every problem is one
:class:`CheckpointError` that names the file. docs/agent.md ("Learned skills") describes each manifest field.

:class:`LearnedSkill` builds the task envs' ``learning`` observation from what an agent sees with the same code as
the envs (:class:`LearningObserver`, on :meth:`arena.tasks.observations.LearningLayout.build`) and runs the actor in
numpy (:class:`LearnedActor`): playing a checkpoint imports neither torch nor SB3.
"""

from __future__ import annotations

import hashlib
import json
import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, fields, replace
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from arena.kinematics import RobotModel
from arena.specs import CONTROL_DT, ROBOTS, robot_spec
from arena.tasks.observations import LearningLayout
from control.atacom import AtacomConfig, AtacomController, PostureAction
from control.atacom.config import validate_config_values
from control.params import REQUIRED, check_fields, choice, flag, number, param, text
from policies.geometry import R_CONTACT
from policies.skill import Skill, SkillContext

FORMAT = "airhockey-skill-checkpoint"
FORMAT_VERSION = 1
MANIFEST_FILE = "manifest.json"
WEIGHTS_FILE = "actor.safetensors"
OBSERVATION_LAYOUT = "learning"
#: hidden-layer activations the loader can rebuild (SB3's activation_fn classes, by their torch names)
ACTIVATIONS = ("relu", "tanh", "elu")
#: SAC's squashing of the Gaussian mean: the deterministic action is tanh(mu)
SQUASHING = "tanh"
#: [m] the observed puck counts as touching the mallet within R_CONTACT plus this. The task env's flag is MuJoCo's
#: puck-mallet contact at any millisecond of the step, which the agent cannot see; the margin's measured agreement
#: with it is in docs/agent.md ("Learned skills").
CONTACT_MARGIN = 0.005
#: when a learned skill is done: after ``done_after`` seconds, when its state's scripted skill would be (a skill
#: cloned inside the machine learned only the steps in which the script's skill was still running), or at its first
#: observed contact (a skill trained on episodes that end at the hit)
DONE_RULES = ("time", "scripted", "hit")
#: what the actor's action is: the skill's action (plain) or a correction added to the scripted skill's (residual)
PLAIN, RESIDUAL = "plain", "residual"
KINDS = (PLAIN, RESIDUAL)
#: a residual's action is clip(a_scripted + residual_scale * a_residual, -1, 1): at 1 it moves each coordinate of
#: the script's action by up to 1; at 2 it can reach every action from any script's
DEFAULT_RESIDUAL_SCALE = 1.0
MAX_RESIDUAL_SCALE = 2.0
#: a manifest is a few kilobytes; anything much larger is not one
MAX_MANIFEST_BYTES = 1 << 20
_SKILL_NAME = re.compile(r"^[a-z][a-z0-9_]*$")
_SHA256 = re.compile(r"^[0-9a-f]{64}$")
#: ATACOM settings added after the manifest format: a manifest without one was trained at its default
LATER_ATACOM_KEYS = ("posture_scaling",)
_MANIFEST_KEYS = ("format", "format_version", "skill", "robot", "observation", "action_dim", "atacom_config",
                  "network", "weights", "training", "evaluation")
_OBSERVATION_KEYS = ("layout", "size", "low", "high", "observe_weights", "weight_names", "weight_values",
                     "command_size")
#: keys a manifest written before residual skills lacks (their defaults: plain, no scripted action observed), and
#: the action interface, written for an EE-velocity actor only (without it the actor's action is the ATACOM action)
_OPTIONAL_MANIFEST_KEYS = ("kind", "residual_scale", "action")
#: the actor's action interfaces: the ATACOM action itself, a planar EE velocity the controller maps
#: (AtacomController.ee_velocity_action), whose fastest speed (m/s) is bounded by this, or that velocity with a
#: null-space posture target (AtacomController.ee_velocity_posture_action)
ACTION_INTERFACES = ("atacom", "ee_velocity", "ee_velocity_posture")
MAX_EE_SPEED = 5.0
#: the action keys of the EE-velocity interfaces (beyond ``interface``), and of the posture one alone
_EE_ACTION_KEYS = ("speed_max", "posture_joints", "posture_range")
_POSTURE_KEYS = ("posture_joints", "posture_range")
_OPTIONAL_OBSERVATION_KEYS = ("scripted_action_size", "puck_relative")
_NETWORK_KEYS = ("hidden_sizes", "activation", "squashing")
_WEIGHTS_KEYS = ("file", "sha256")


class CheckpointError(ValueError):
    """A skill checkpoint that is refused: not this format (an SB3 .zip, a pickle), malformed, altered or made for
    another skill, robot, observation or controller."""


def _file_kind(path: Path) -> str:
    """What a file that is not a checkpoint directory looks like, from its first bytes (for the refusal)."""
    with open(path, "rb") as fh:
        head = fh.read(4)
    if head.startswith(b"PK\x03\x04"):
        return ("a zip archive (an SB3 .zip or a torch.save file, which unpickle objects when loaded; export the "
                "model with curricula.export.export_sac_actor)")
    if head[:1] == b"\x80":
        return "a pickle file (unpickling runs code)"
    return "a file"


@dataclass(frozen=True)
class ObservationSpec:
    """The observation the actor was trained on: the ``learning`` layout, its size and scaling, the importance
    coefficients it observes (``observe_weights``: their names in order and the values fed at play time), with
    ``command_size`` > 0 the ATACOM controller's command observation appended after it (trained with
    ``observe_command``; ``AtacomController.command_observation``) and, with ``scripted_action_size`` > 0 (a
    residual skill), the scripted skill's action of the step appended last (clipped to [-1, 1])."""

    size: int
    low: tuple[float, ...]
    high: tuple[float, ...]
    weight_names: tuple[str, ...] = ()
    weight_values: tuple[float, ...] = ()
    layout: str = OBSERVATION_LAYOUT
    command_size: int = 0
    scripted_action_size: int = 0
    #: the layout holds the puck's position relative to the EE (LearningLayout's ``puck_relative``)
    puck_relative: bool = False

    @property
    def observe_weights(self) -> bool:
        return bool(self.weight_names)

    @classmethod
    def of_layout(cls, robot: str, observed_weights: Mapping[str, float] | None = None,
                  command_size: int = 0, scripted_action_size: int = 0, puck_relative: bool = False
                  ) -> ObservationSpec:
        """The spec of the task envs' learning layout for ``robot`` (with the puck relative to the EE when
        ``puck_relative``, the given coefficients observed, ``command_size`` command entries and then
        ``scripted_action_size`` scripted-action entries appended)."""
        weights = dict(observed_weights or {})
        layout = LearningLayout(robot_spec(robot), len(weights), puck_relative)
        return cls(size=layout.size + command_size + scripted_action_size, low=tuple(float(v) for v in layout.low),
                   high=tuple(float(v) for v in layout.high), weight_names=tuple(weights),
                   weight_values=tuple(float(v) for v in weights.values()), command_size=command_size,
                   scripted_action_size=scripted_action_size, puck_relative=bool(puck_relative))

    def to_json(self) -> dict[str, Any]:
        return {"layout": self.layout, "size": self.size, "low": list(self.low), "high": list(self.high),
                "observe_weights": self.observe_weights, "weight_names": list(self.weight_names),
                "weight_values": list(self.weight_values), "command_size": self.command_size,
                "scripted_action_size": self.scripted_action_size,
                **({"puck_relative": True} if self.puck_relative else {})}


@dataclass(frozen=True)
class SkillManifest:
    """The validated contents of ``manifest.json`` (see the module docstring and docs/agent.md)."""

    skill: str
    robot: str
    observation: ObservationSpec
    action_dim: int
    atacom_config: AtacomConfig
    hidden_sizes: tuple[int, ...]
    activation: str
    weights_sha256: str
    training: Mapping[str, Any]
    evaluation: Mapping[str, Any]
    kind: str = PLAIN
    #: the factor of the residual's action (residual checkpoints only)
    residual_scale: float | None = None
    #: the actor's action is a planar EE velocity up to this speed (m/s), mapped by the controller; None: the
    #: actor's action is the ATACOM action
    ee_speed_max: float | None = None
    #: with ``ee_speed_max``: the posture part of an ``ee_velocity_posture`` actor's action (action_dim 2 + k)
    ee_posture: PostureAction | None = None

    def atacom_action(self, action: np.ndarray, controller: AtacomController) -> np.ndarray:
        """The ATACOM action of the actor's ``action``: itself, or for an EE-velocity actor the controller's
        mapping of that EE velocity (and posture target) at its command state
        (:meth:`AtacomController.ee_velocity_action`, :meth:`AtacomController.ee_velocity_posture_action`)."""
        if self.ee_speed_max is None:
            return action
        if self.ee_posture is not None:
            return controller.ee_velocity_posture_action(action, self.ee_speed_max, self.ee_posture.joints,
                                                         self.ee_posture.range)
        return controller.ee_velocity_action(action, self.ee_speed_max)

    @property
    def ends_at_hit(self) -> bool:
        """The skill was trained on episodes that end at its first hit (the training config's
        ``episode.end_at_hit``, curricula.wrappers.JudgedHit): it never acted after a hit, where training braked the
        arm for it."""
        config = self.training.get("config")
        episode = config.get("episode") if isinstance(config, Mapping) else None
        return bool(isinstance(episode, Mapping) and episode.get("end_at_hit"))

    def tensor_shapes(self) -> dict[str, tuple[int, ...]]:
        """Name and shape of every tensor the weights file must hold: ``latent.<i>.weight`` / ``.bias`` of each
        hidden layer, then ``mu.weight`` / ``mu.bias`` (the Gaussian mean, before the tanh)."""
        shapes: dict[str, tuple[int, ...]] = {}
        width = self.observation.size
        for i, hidden in enumerate(self.hidden_sizes):
            shapes[f"latent.{i}.weight"], shapes[f"latent.{i}.bias"] = (hidden, width), (hidden,)
            width = hidden
        shapes["mu.weight"], shapes["mu.bias"] = (self.action_dim, width), (self.action_dim,)
        return shapes

    def to_json(self) -> dict[str, Any]:
        residual = {"residual_scale": self.residual_scale} if self.kind == RESIDUAL else {}
        action = ({} if self.ee_speed_max is None
                  else {"action": {"interface": "ee_velocity", "speed_max": self.ee_speed_max}}
                  if self.ee_posture is None
                  else {"action": {"interface": "ee_velocity_posture", "speed_max": self.ee_speed_max,
                                   "posture_joints": list(self.ee_posture.joints),
                                   "posture_range": self.ee_posture.range}})
        return {"format": FORMAT, "format_version": FORMAT_VERSION, "skill": self.skill, "robot": self.robot,
                "kind": self.kind, **residual, **action, "observation": self.observation.to_json(),
                "action_dim": self.action_dim,
                "atacom_config": asdict(self.atacom_config),
                "network": {"hidden_sizes": list(self.hidden_sizes), "activation": self.activation,
                            "squashing": SQUASHING},
                "weights": {"file": WEIGHTS_FILE, "sha256": self.weights_sha256},
                "training": dict(self.training), "evaluation": dict(self.evaluation)}

    @classmethod
    def from_json(cls, raw: Any, source: str) -> SkillManifest:
        """Validate a parsed manifest; every problem is a CheckpointError naming ``source`` and the field."""
        def bad(message: str) -> CheckpointError:
            return CheckpointError(f"{source}: {message}")

        _exact_keys(raw, _MANIFEST_KEYS, "the manifest", bad, _OPTIONAL_MANIFEST_KEYS)
        if raw["format"] != FORMAT:
            raise bad(f"format must be {FORMAT!r}, got {raw['format']!r}")
        if raw["format_version"] != FORMAT_VERSION or isinstance(raw["format_version"], bool):
            raise bad(f"format_version must be {FORMAT_VERSION}, got {raw['format_version']!r}")
        skill, robot = raw["skill"], raw["robot"]
        if not isinstance(skill, str) or not _SKILL_NAME.match(skill):
            raise bad(f"skill must be a state name matching {_SKILL_NAME.pattern}, got {skill!r}")
        if robot not in ROBOTS:
            raise bad(f"robot must be one of {sorted(ROBOTS)}, got {robot!r}")
        action_dim = _positive_int(raw["action_dim"], "action_dim", bad)
        kind = raw.get("kind", PLAIN)
        if kind not in KINDS:
            raise bad(f"kind must be one of {list(KINDS)}, got {kind!r}")
        residual_scale = raw.get("residual_scale")
        if kind == RESIDUAL:
            if (isinstance(residual_scale, bool) or not isinstance(residual_scale, int | float)
                    or not 0.0 < residual_scale <= MAX_RESIDUAL_SCALE):
                raise bad(f"residual_scale of a residual checkpoint must be a number in (0, {MAX_RESIDUAL_SCALE}], "
                          f"got {residual_scale!r}")
            residual_scale = float(residual_scale)
        elif "residual_scale" in raw:
            raise bad(f"residual_scale belongs to residual checkpoints; this one is {kind!r}")
        ee_speed_max, ee_posture = _ee_action(raw.get("action"), kind, action_dim, robot, bad)

        obs = raw["observation"]
        _exact_keys(obs, _OBSERVATION_KEYS, "observation", bad, _OPTIONAL_OBSERVATION_KEYS)
        if obs["layout"] != OBSERVATION_LAYOUT:
            raise bad(f"observation.layout must be {OBSERVATION_LAYOUT!r}, got {obs['layout']!r}")
        names = obs["weight_names"]
        if not isinstance(names, list) or not all(isinstance(n, str) and n for n in names) or len(set(names)) != len(
                names):
            raise bad(f"observation.weight_names must be a list of distinct names, got {names!r}")
        if obs["observe_weights"] is not bool(names):
            raise bad(f"observation.observe_weights must be {bool(names)} with weight_names {names!r}")
        values = _numbers(obs["weight_values"], len(names), "observation.weight_values", bad)
        puck_relative = obs.get("puck_relative", False)
        if not isinstance(puck_relative, bool):
            raise bad(f"observation.puck_relative must be true or false, got {puck_relative!r}")
        size = _positive_int(obs["size"], "observation.size", bad)
        command_size = obs["command_size"]
        # the command observation is q, dq and the action (AtacomController.command_observation); an EE-velocity
        # actor observes none (its action is not the controller's)
        full = 2 * robot_spec(robot).n_joints + action_dim
        if ee_speed_max is not None and command_size != 0:
            raise bad(f"observation.command_size of an EE-velocity actor must be 0, got {command_size!r}")
        if isinstance(command_size, bool) or command_size not in (0, full):
            raise bad(f"observation.command_size must be 0 or {full} (2 x joints + action dimension), got "
                      f"{command_size!r}")
        # a residual observes the scripted skill's action, a plain actor does not
        scripted_size = obs.get("scripted_action_size", 0)
        expected_scripted = action_dim if kind == RESIDUAL else 0
        if isinstance(scripted_size, bool) or not isinstance(scripted_size, int) or scripted_size != expected_scripted:
            raise bad(f"observation.scripted_action_size of a {kind} checkpoint must be {expected_scripted} (the "
                      f"{'action dimension' if kind == RESIDUAL else 'scripted action is not observed'}), got "
                      f"{scripted_size!r}")
        # the scaled entries; then the weights, the contact flag, the command observation and the scripted action
        n_scaled = size - len(names) - 1 - command_size - scripted_size
        low = _numbers(obs["low"], n_scaled, "observation.low", bad)
        high = _numbers(obs["high"], n_scaled, "observation.high", bad)
        if not all(lo < hi for lo, hi in zip(low, high, strict=True)):
            raise bad("observation.low must be below observation.high everywhere")

        cfg = raw["atacom_config"]
        _exact_keys(cfg, tuple(f.name for f in fields(AtacomConfig) if f.name not in LATER_ATACOM_KEYS),
                    "atacom_config", bad, optional=LATER_ATACOM_KEYS)
        try:
            atacom_config = replace(AtacomConfig(), **validate_config_values(cfg))
        except ValueError as exc:
            raise bad(f"atacom_config: {exc}") from None

        network = raw["network"]
        _exact_keys(network, _NETWORK_KEYS, "network", bad)
        hidden = network["hidden_sizes"]
        if not isinstance(hidden, list):
            raise bad(f"network.hidden_sizes must be a list of positive integers, got {hidden!r}")
        hidden_sizes = tuple(_positive_int(h, "network.hidden_sizes", bad) for h in hidden)
        if network["activation"] not in ACTIVATIONS:
            raise bad(f"network.activation must be one of {list(ACTIVATIONS)}, got {network['activation']!r}")
        if network["squashing"] != SQUASHING:
            raise bad(f"network.squashing must be {SQUASHING!r}, got {network['squashing']!r}")

        weights = raw["weights"]
        _exact_keys(weights, _WEIGHTS_KEYS, "weights", bad)
        if weights["file"] != WEIGHTS_FILE:
            raise bad(f"weights.file must be {WEIGHTS_FILE!r}, got {weights['file']!r}")
        if not isinstance(weights["sha256"], str) or not _SHA256.match(weights["sha256"]):
            raise bad("weights.sha256 must be 64 lowercase hex digits")
        for key in ("training", "evaluation"):
            if not isinstance(raw[key], dict):
                raise bad(f"{key} must be a mapping, got {type(raw[key]).__name__}")
        return cls(skill=skill, robot=robot,
                   observation=ObservationSpec(size=size, low=low, high=high, weight_names=tuple(names),
                                               weight_values=values, command_size=command_size,
                                               scripted_action_size=scripted_size, puck_relative=puck_relative),
                   action_dim=action_dim, atacom_config=atacom_config, hidden_sizes=hidden_sizes,
                   activation=network["activation"], weights_sha256=weights["sha256"], training=raw["training"],
                   evaluation=raw["evaluation"], kind=kind, residual_scale=residual_scale, ee_speed_max=ee_speed_max,
                   ee_posture=ee_posture)

    def check_use(self, skill: str, controller: AtacomController, source: str, kind: str = PLAIN) -> None:
        """Refuse to play this checkpoint as a ``kind`` skill ``skill`` through ``controller``: another kind, skill
        or robot, an action dimension or ATACOM config other than the controller's, an observation other than the
        learning layout's."""
        def bad(message: str) -> CheckpointError:
            return CheckpointError(f"checkpoint {source}: {message}")

        if self.kind != kind:
            player = "policies.residual.ResidualSkill" if self.kind == RESIDUAL else "policies.learned.LearnedSkill"
            raise bad(f"a {self.kind} checkpoint cannot be played as a {kind} skill (its player is {player})")
        if self.skill != skill:
            raise bad(f"trained for the skill {self.skill!r}, asked to play {skill!r}")
        if self.robot != controller.robot:
            raise bad(f"trained for the robot {self.robot!r}, the agent's robot is {controller.robot!r}")
        if self.ee_speed_max is None and self.action_dim != controller.action_dim:
            raise bad(f"action dimension {self.action_dim}, the controller's is {controller.action_dim}")
        theirs, ours = asdict(self.atacom_config), asdict(controller.cfg)
        differing = [f"{key}: {theirs[key]!r} (checkpoint) vs {ours[key]!r} (agent)" for key in theirs
                     if theirs[key] != ours[key]]
        if differing:
            raise bad("trained with another ATACOM config (" + "; ".join(differing) + "); give the version the "
                      "checkpoint's atacom_config")
        expected = ObservationSpec.of_layout(self.robot, dict(zip(self.observation.weight_names,
                                                                  self.observation.weight_values, strict=True)),
                                             self.observation.command_size, self.observation.scripted_action_size,
                                             self.observation.puck_relative)
        if self.observation.size != expected.size:
            raise bad(f"observation size {self.observation.size}, the learning layout's is {expected.size}")
        if (self.observation.low, self.observation.high) != (expected.low, expected.high):
            raise bad("observation scaling (low/high) differs from the learning layout's constants "
                      "(arena.tasks.observations)")


def _ee_action(action: Any, kind: str, action_dim: int, robot: str, bad: Any
               ) -> tuple[float | None, PostureAction | None]:
    """The EE speed and posture part of a manifest's ``action`` entry (None, None: the ATACOM action, also when the
    entry is absent; a speed and None: the ee_velocity interface)."""
    if action is None:
        return None, None
    _exact_keys(action, ("interface",), "action", bad, _EE_ACTION_KEYS)
    interface = action["interface"]
    if interface not in ACTION_INTERFACES:
        raise bad(f"action.interface must be one of {list(ACTION_INTERFACES)}, got {interface!r}")
    if interface == "atacom" and "speed_max" in action:
        raise bad("action.speed_max belongs to the ee_velocity interface")
    if interface != "ee_velocity_posture":
        stray = [key for key in _POSTURE_KEYS if key in action]
        if stray:
            raise bad(f"action.{stray[0]} belongs to the ee_velocity_posture interface, not {interface!r}")
    if interface == "atacom":
        return None, None
    speed = action.get("speed_max")
    if isinstance(speed, bool) or not isinstance(speed, int | float) or not 0.0 < speed <= MAX_EE_SPEED:
        raise bad(f"action.speed_max must be a number in (0, {MAX_EE_SPEED}], got {speed!r}")
    posture = None
    if interface == "ee_velocity_posture":
        missing = [key for key in _POSTURE_KEYS if key not in action]
        if missing:
            raise bad(f"an ee_velocity_posture action lacks action.{missing[0]}")
        n_joints = robot_spec(robot).n_joints
        joints = action["posture_joints"]
        if (not isinstance(joints, list) or not joints
                or not all(isinstance(j, int) and not isinstance(j, bool) and 0 <= j < n_joints for j in joints)
                or len(set(joints)) != len(joints)):
            raise bad(f"action.posture_joints must list distinct joints of the {robot} (0-based, below {n_joints}), "
                      f"got {joints!r}")
        span = action["posture_range"]
        if isinstance(span, bool) or not isinstance(span, int | float) or not (math.isfinite(span) and span > 0.0):
            raise bad(f"action.posture_range must be a finite number > 0, got {span!r}")
        posture = PostureAction(tuple(joints), float(span))
    expected = 2 if posture is None else 2 + posture.size
    if kind != PLAIN or action_dim != expected:
        raise bad(f"an {interface} actor is plain with action_dim {expected}, got {kind} with action_dim "
                  f"{action_dim}")
    return float(speed), posture


def _exact_keys(value: Any, keys: tuple[str, ...], where: str, bad: Any, optional: tuple[str, ...] = ()) -> None:
    """``value`` is a mapping with every one of ``keys``, any of ``optional`` and nothing else."""
    if not isinstance(value, dict):
        raise bad(f"{where} must be a mapping, got {type(value).__name__}")
    missing, unknown = [k for k in keys if k not in value], sorted(set(value) - set(keys) - set(optional))
    if missing:
        raise bad(f"{where} lacks {missing}")
    if unknown:
        raise bad(f"{where} has unknown keys {unknown}; allowed: {list(keys + optional)}")


def _positive_int(value: Any, where: str, bad: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise bad(f"{where} must be a positive integer, got {value!r}")
    return value


def _numbers(value: Any, length: int, where: str, bad: Any) -> tuple[float, ...]:
    if not isinstance(value, list) or len(value) != length:
        raise bad(f"{where} must be a list of {length} numbers, got {value!r}")
    if not all(isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v) for v in value):
        raise bad(f"{where} must hold finite numbers, got {value!r}")
    return tuple(float(v) for v in value)


def _json_value(value: Any) -> Any:
    """numpy scalars and arrays in training / evaluation records as plain JSON values."""
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(f"{type(value).__name__} is not JSON-serialisable")


def write_checkpoint(out_dir: str | Path, *, skill: str, robot: str, atacom_config: AtacomConfig,
                     hidden_sizes: tuple[int, ...], activation: str, tensors: Mapping[str, np.ndarray],
                     training: Mapping[str, Any], evaluation: Mapping[str, Any],
                     observed_weights: Mapping[str, float] | None = None, observe_command: bool = False,
                     residual_scale: float | None = None, ee_speed_max: float | None = None,
                     puck_relative: bool = False, ee_posture: PostureAction | None = None) -> Path:
    """Write a skill checkpoint directory (created if needed; its two files are replaced) and return it.

    ``tensors`` are the actor's arrays named as :meth:`SkillManifest.tensor_shapes` lists them; ``observed_weights``
    are the importance coefficients the actor observes (training with ``observe_weights``), in the env's feature
    order, fed at play time; ``observe_command``: the actor observes the controller's command observation (2 n +
    action dimension entries); ``residual_scale``: None for a plain checkpoint, a number for a residual one (the
    actor observes the scripted action last and its action is added with this factor); ``ee_speed_max``: None for
    an actor of ATACOM actions, the speed of an EE-velocity actor (action_dim 2); ``ee_posture`` (with
    ``ee_speed_max``): the posture part of an ``ee_velocity_posture`` actor (action_dim 2 + k); ``puck_relative``:
    the actor observes the puck relative to the EE. The manifest is validated before anything is written, then read
    back.
    """
    from safetensors.numpy import save

    arrays = {name: np.ascontiguousarray(value, dtype=np.float32) for name, value in tensors.items()}
    if "mu.bias" not in arrays or arrays["mu.bias"].ndim != 1:
        raise CheckpointError(f"the tensors to write need a 1-D mu.bias (the action dimension), got {sorted(arrays)}")
    action_dim = int(arrays["mu.bias"].shape[0])
    if ee_posture is not None and ee_speed_max is None:
        raise CheckpointError("ee_posture is a part of the EE-velocity action: give ee_speed_max too")
    try:
        record = json.loads(json.dumps({"training": dict(training), "evaluation": dict(evaluation)},
                                       default=_json_value, allow_nan=False))
    except (TypeError, ValueError) as exc:
        raise CheckpointError(f"training and evaluation records must be JSON-serialisable: {exc}") from None
    weights = save(dict(sorted(arrays.items())))
    command_size = 2 * robot_spec(robot).n_joints + action_dim if observe_command else 0
    kind = PLAIN if residual_scale is None else RESIDUAL
    manifest = SkillManifest(skill=skill, robot=robot,
                             observation=ObservationSpec.of_layout(robot, observed_weights, command_size,
                                                                   action_dim if kind == RESIDUAL else 0,
                                                                   puck_relative),
                             action_dim=action_dim, atacom_config=atacom_config, hidden_sizes=tuple(hidden_sizes),
                             activation=activation, weights_sha256=hashlib.sha256(weights).hexdigest(),
                             training=record["training"], evaluation=record["evaluation"], kind=kind,
                             residual_scale=residual_scale,
                             ee_speed_max=None if ee_speed_max is None else float(ee_speed_max),
                             ee_posture=ee_posture)
    raw = manifest.to_json()
    SkillManifest.from_json(raw, "the manifest to write")
    _check_tensors(manifest, arrays, "the tensors to write")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    (out / WEIGHTS_FILE).write_bytes(weights)
    (out / MANIFEST_FILE).write_text(json.dumps(raw, indent=1) + "\n")
    read_checkpoint(out)
    return out


def _check_tensors(manifest: SkillManifest, tensors: Mapping[str, np.ndarray], source: str) -> None:
    expected = manifest.tensor_shapes()
    if set(tensors) != set(expected):
        raise CheckpointError(f"{source}: tensors {sorted(tensors)}, the manifest's network needs {sorted(expected)}")
    for name, shape in expected.items():
        array = tensors[name]
        if tuple(array.shape) != shape or array.dtype != np.float32:
            raise CheckpointError(f"{source}: tensor {name} is {array.dtype}{list(array.shape)}, the manifest's "
                                  f"network needs float32{list(shape)}")
        if not np.isfinite(array).all():
            raise CheckpointError(f"{source}: tensor {name} holds non-finite values")


def read_manifest(path: str | Path) -> SkillManifest:
    """The validated manifest of the checkpoint directory ``path`` (the directory layout and the manifest's fields
    checked, the weights not read: :func:`read_checkpoint` checks them too); refusals are CheckpointError."""
    path = Path(path)
    if not path.exists():
        raise CheckpointError(f"skill checkpoint {path} not found")
    if not path.is_dir():
        raise CheckpointError(f"skill checkpoint {path} is {_file_kind(path)}; a skill checkpoint is a directory with "
                              f"{MANIFEST_FILE} and {WEIGHTS_FILE}")
    manifest_path, weights_path = path / MANIFEST_FILE, path / WEIGHTS_FILE
    for required in (manifest_path, weights_path):
        if not required.is_file():
            raise CheckpointError(f"skill checkpoint {path} lacks {required.name}")
    if manifest_path.stat().st_size > MAX_MANIFEST_BYTES:
        raise CheckpointError(f"{manifest_path}: larger than {MAX_MANIFEST_BYTES} bytes, not a manifest")
    try:
        raw = json.loads(manifest_path.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise CheckpointError(f"{manifest_path}: malformed manifest (not JSON: {exc})") from None
    return SkillManifest.from_json(raw, str(manifest_path))


def read_checkpoint(path: str | Path) -> tuple[SkillManifest, dict[str, np.ndarray]]:
    """The manifest and the actor's arrays of the checkpoint directory ``path``, after every check that needs no
    network: the directory layout, the manifest's fields, the weights file's sha256, the tensors' names, shapes and
    dtype. Nothing in the files is executed (no pickle is ever read); refusals are CheckpointError."""
    from safetensors.numpy import load

    manifest = read_manifest(path)
    weights_path = Path(path) / WEIGHTS_FILE
    data = weights_path.read_bytes()  # hashed and parsed from the same bytes
    digest = hashlib.sha256(data).hexdigest()
    if digest != manifest.weights_sha256:
        raise CheckpointError(f"{weights_path} has sha256 {digest[:12]}..., the manifest expects "
                              f"{manifest.weights_sha256[:12]}...")
    try:
        tensors = load(data)
    except Exception as exc:  # safetensors' own error type lives in its compiled module
        raise CheckpointError(f"{weights_path}: not a safetensors file ({exc})") from None
    _check_tensors(manifest, tensors, str(weights_path))
    return manifest, tensors


def _elu(x: np.ndarray) -> np.ndarray:
    return np.where(x > 0.0, x, np.expm1(np.minimum(x, 0.0)))


def _relu(x: np.ndarray) -> np.ndarray:
    return np.maximum(x, 0.0)


#: the activations as numpy functions on float32 vectors (torch's ReLU, Tanh and ELU with alpha 1)
_ACTIVATION_FUNCTIONS = {"relu": _relu, "tanh": np.tanh, "elu": _elu}


class LearnedActor:
    """The deterministic SAC actor of a checkpoint: hidden layers, the mean layer, then tanh, in float32 numpy.

    Numpy rather than torch at play time: one observation per control step is a matrix-vector product, fast in
    numpy and free of torch's intra-op threads, which compete with the other processes of a game (measured in
    docs/agent.md, "Learned skills"). Neither torch nor SB3 is imported to play a checkpoint.
    """

    def __init__(self, manifest: SkillManifest, tensors: Mapping[str, np.ndarray]) -> None:
        hidden = [(np.array(tensors[f"latent.{i}.weight"], dtype=np.float32),
                   np.array(tensors[f"latent.{i}.bias"], dtype=np.float32)) for i in range(len(manifest.hidden_sizes))]
        self._hidden = hidden
        self._mu = (np.array(tensors["mu.weight"], dtype=np.float32), np.array(tensors["mu.bias"], dtype=np.float32))
        self._activation = _ACTIVATION_FUNCTIONS[manifest.activation]
        self.observation_size = manifest.observation.size

    def __call__(self, observation: np.ndarray) -> np.ndarray:
        """The action in [-1, 1]^m for one observation (the manifest's size), as float64."""
        x = np.asarray(observation, dtype=np.float32)
        if x.shape != (self.observation_size,):
            raise ValueError(f"observation must have shape ({self.observation_size},), got {x.shape}")
        for weight, bias in self._hidden:
            x = self._activation(weight @ x + bias)
        weight, bias = self._mu
        return np.tanh(weight @ x + bias).astype(float)


@dataclass(frozen=True)
class LearnedSkillParams:
    """A state played by a learned actor instead of its scripted skill (``learned.<state>`` of a version file)."""

    section: ClassVar[str] = "learned.<state>"

    checkpoint: str = param(REQUIRED, text(), "skill checkpoint directory (manifest.json + actor.safetensors), "
                                              "relative to the project root")
    done_after: float = param(2.0, number(0.02, 60.0), "[s] the skill reports done after this long")
    done_rule: str = param("time", choice(*DONE_RULES), "time: done after done_after; scripted: done (and mid-stroke) "
                                                        "as the state's scripted skill says, run alongside; hit: done "
                                                        "at the first step that observes the puck on the mallet, or "
                                                        "after done_after (a skill trained on episodes that end at "
                                                        "the hit)")
    hold: bool = param(False, flag(), "the machine stays in the state until the skill is done (its stroke lasts "
                                         "until then): a skill trained on whole episodes or up to its hit keeps "
                                         "the arm until its done rule says")

    def __post_init__(self) -> None:
        check_fields(self)

    def resolve(self, root: Path) -> Path:
        """The checkpoint directory: absolute as given, relative from ``root``."""
        path = Path(self.checkpoint)
        return path if path.is_absolute() else Path(root) / path


class LearningObserver:
    """The task envs' ``learning`` observation built from what a challenge-style agent sees, with the envs' own
    :meth:`LearningLayout.build`.

    From the challenge observation: the observed puck and joints (as the env feeds its learners; not a filtered
    estimate), the EE from forward kinematics of the observed q (the env's ``world.ee_position``), the EE velocity as
    the env's 3-D finite difference of the EE over one control step (after :meth:`reset`, with no previous EE:
    J(q) dq of the observed state, 0 at an episode's start as in the env) and the contact flag as the observed puck
    centre within ``R_CONTACT + CONTACT_MARGIN`` of the EE (xy). ``weights``: the importance coefficients appended
    when the policy observes them (None otherwise).
    """

    def __init__(self, robot: str, weights: Sequence[float] | None = None, puck_relative: bool = False) -> None:
        spec = robot_spec(robot)
        self._weights = None if weights is None or len(weights) == 0 else np.array(weights, dtype=float)
        self.layout = LearningLayout(spec, 0 if self._weights is None else len(self._weights), puck_relative)
        self._n = spec.n_joints
        self._kinematics = RobotModel(robot, gravity=False)
        self._previous_ee: np.ndarray | None = None

    def reset(self) -> None:
        """Forget the previous EE position (a new episode, or a skill taking over mid-episode)."""
        self._previous_ee = None

    def build(self, obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The learning observation of the challenge observation ``obs`` and the EE it was built from; changes
        nothing (:meth:`observe` also records the EE for the next step's velocity)."""
        obs = np.asarray(obs, dtype=float)
        n = self._n
        ee = self._kinematics.ee_position(obs[6:6 + n])
        if self._previous_ee is None:
            velocity = self._kinematics.jacobian() @ obs[6 + n:6 + 2 * n]
        else:
            velocity = (ee - self._previous_ee) / CONTROL_DT
        contact = float(np.hypot(*(obs[0:2] - ee[:2]))) <= R_CONTACT + CONTACT_MARGIN
        return self.layout.build(obs, ee, velocity, contact, self._weights), ee

    def observe(self, obs: np.ndarray) -> np.ndarray:
        """The learning observation of this control step; call once per step."""
        vector, self._previous_ee = self.build(obs)
        return vector


class LearnedSkill(Skill):
    """A skill played by the actor of a weights-only checkpoint (:func:`read_checkpoint`) on the task envs'
    observation (:class:`LearningObserver`, reset when the skill starts).

    Built for the state ``name`` and the agent's shared ``controller``: the checkpoint must be made for that skill,
    the controller's robot and action dimension, and exactly the controller's ATACOM config (one controller serves
    every skill, so a checkpoint trained with other ATACOM settings is refused at build time rather than played
    through a projection it never saw). Relative checkpoint paths are resolved from ``root``.

    With ``done_rule: scripted`` the state's scripted skill ``scripted`` runs alongside on the same context: its
    action is discarded (the controller forgets the projection it left), and its ``done`` and ``stroke_active`` are
    this skill's, so the machine leaves the state when it would have left the script's.

    It plays ``plain`` checkpoints (:attr:`kind`); ``policies.residual.ResidualSkill`` plays residual ones.
    """

    #: the checkpoint kind this class plays
    kind: ClassVar[str] = PLAIN
    #: on taking over mid-episode, the EE velocity is the finite difference from the agent's previous observation
    #: (``ctx.extra["previous_obs"]``), as the training env's is at every step; False: J(q) dq of the first
    #: observation, as the shipped defend checkpoint was measured
    continues_velocity: ClassVar[bool] = False

    def __init__(self, name: str, params: LearnedSkillParams, controller: AtacomController, root: Path,
                 scripted: Skill | None = None) -> None:
        super().__init__()
        if params.done_rule == "scripted" and scripted is None:
            raise ValueError(f"learned.{name}: done_rule 'scripted' needs the state's scripted skill")
        self.scripted = scripted if params.done_rule == "scripted" else None
        manifest, tensors = read_checkpoint(params.resolve(root))
        manifest.check_use(name, controller, str(params.checkpoint), self.kind)
        self.name = name
        self.manifest = manifest
        self.done_after = params.done_after
        self.done_at_hit = params.done_rule == "hit"
        self.hold = params.hold
        self.observer = LearningObserver(controller.robot, manifest.observation.weight_values,
                                         manifest.observation.puck_relative)
        self.actor = LearnedActor(manifest, tensors)

    def start(self, ctx: SkillContext) -> None:
        super().start(ctx)
        self.observer.reset()
        previous = ctx.extra.get("previous_obs") if self.continues_velocity else None
        if previous is not None:
            self.observer.observe(previous)
        if self.scripted is not None:
            self.scripted.start(ctx)

    @property
    def stroke_active(self) -> bool:
        if self.scripted is not None:
            return self.scripted.stroke_active
        return self.hold and not self._done

    def observation(self, ctx: SkillContext) -> np.ndarray:
        """The actor's observation of this step (what :meth:`act` feeds it); changes nothing."""
        return self._with_command(self.observer.build(ctx.obs)[0], ctx)

    def _with_command(self, learning: np.ndarray, ctx: SkillContext) -> np.ndarray:
        if not self.manifest.observation.command_size:
            return learning
        return np.concatenate([learning, ctx.ctrl.command_observation()])

    def act(self, ctx: SkillContext) -> np.ndarray:
        observation = self._with_command(self.observer.observe(ctx.obs), ctx)
        self.steps += 1
        if self.scripted is not None:
            self.scripted.act(ctx)
            ctx.ctrl.discard_pending_projection()
            self._done = self.scripted.done
        elif self.elapsed >= self.done_after or (self.done_at_hit and self.observer.layout.contact(observation)):
            self._done = True
        return self.manifest.atacom_action(self.actor(observation), ctx.ctrl)
