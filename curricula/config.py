"""The training config of a skill (RL-Zoo style YAML), validated when loaded.

Keys (docs/training.md has the full table)::

    skill: defend                  # task: hit, defend, prepare, counter_attack
    robot: iiwa14
    algorithm: SAC
    algorithm_kwargs: {batch_size: 256, policy_kwargs: {net_arch: [256, 256]}, ...}   # SAC's keyword arguments
    env: {realism: ideal, observe_weights: false}   # task env kwargs; opponents: [versions] plays robot 2 (a pool)
    observe_command: false         # append the ATACOM controller's command observation (control.atacom.envs)
    action: {interface: atacom}    # atacom: the tangent-space action; ee_velocity: a planar EE velocity up to
                                   # speed_max m/s, mapped through the same controller (control.atacom.envs);
                                   # ee_velocity_posture: that velocity and, in 2 + k more entries, the null-space
                                   # posture target q0 + posture_range * p on the posture_joints (0-based; default
                                   # [1, 3, 5], posture_range 0.6 rad; only with this interface)
    episode: {end_at_hit: false}   # true: a training episode ends at the first hit, judged by playing on for up
                                   # to judge_steps steps with the arm braking (curricula.wrappers.JudgedHit)
    reward_weights: null           # raw weights the reward stages start from (default: the task's defaults)
    machine_state: null            # the skill plays this state of the warm-start agent's machine (e.g. defend)
    atacom: {}                     # overrides of the agent's ATACOM settings (agent.hierarchical.ATACOM_OVERRIDES)
    reward_scale: 0.001            # training reward = task reward x reward_scale
    constraint_weight: 1.0         # raw weight of the constraint feature in reward stage 3
    n_envs: 1
    vec_env: dummy                 # dummy | subproc
    total_steps: 300000
    torch_threads: 1
    schedule: ../schedules/defend-reverse.yaml   # path (relative to this file) or an inline schedule mapping
    curriculum_update_steps: 1000  # how often the schedule's point is sent to the env copies
    evaluation: {episodes: 100, seed: 10000, every_steps: 25000, realism: ideal}
    checkpoint: {every_steps: 25000, replay_buffer: true}
    init_from: null                # a checkpoint .zip of the same learner (a defend run's best model) to start from
                                   # (and, with warm_start, to start the cloning from)
    warm_start: null               # {agent: baseline, episodes: 200, ...}: behaviour cloning (and DAgger) before SAC
    teacher: null                  # the automatic curriculum over reward coefficients (curricula.teacher_callback):
      # {name: lp_ucb, kwargs: {}, features: [ee_progress, puck_progress, ee_speed, goal], target: {goal: 1.0},
      #  assign: episode, smoothing: null}   (smoothing: {episodes: K} and/or {mix: alpha})
    residual: null                 # {agent: baseline, scale: 1.0, initial_std: 1.0}: train a residual on the
                                   # machine_state skill of agent's machine (curricula.residual), from a zero start

With a teacher the reward weights of the features it names come from the teacher, and the schedule keeps the rest:
its initial-state ranges, and through its reward stage the weight of every feature the teacher does not name (the
constraint term: ``constraint_weight`` from stage 3 on, 0 before). Stage 2 is refused then: it adds the
conceded-goal penalty, a weight the teacher sets. The student observes the coefficients (``env.observe_weights``),
and it is evaluated (and exported) observing the target ones beside the final stage's constraint weight.

A residual run (``residual``) trains ``clip(a_scripted + scale * a, -1, 1)`` on the ``machine_state`` skill of the
agent's machine (a hierarchical version): the machine plays in shadow, its state's scripted action is appended to the
observation, and a fresh model's mean layer is zeroed, so the run starts at the script's strength (evaluated at step
0). It needs ``machine_state`` (a residual plays as one state's skill, on that state's script) and refuses
``warm_start`` (a clone would replace the zero start) and ``teacher`` (the shadow machine plays with the schedule's
weights).

Every error is a :class:`ConfigError` that names the key.
"""

from __future__ import annotations

import importlib
import inspect
import math
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import gymnasium as gym

from agent.hierarchical import agent_atacom_overrides
from agent.strategy import STATES
from agent.versions import HIERARCHICAL_FACTORY, AgentVersionError, resolve_participant
from arena.realism import PROFILES
from arena.specs import robot_spec
from arena.tasks import TASK_NAMES
from arena.tasks.rewards import normalise_weights
from arena.yaml_files import read_yaml
from control.atacom import (
    DEFAULT_POSTURE_JOINTS,
    DEFAULT_POSTURE_RANGE,
    AtacomConfig,
    PostureAction,
    load_atacom_config,
)
from control.atacom.envs import DEFAULT_EE_SPEED_MAX
from curricula.opponents import version_opponents
from curricula.rewards import DEFAULT_CONSTRAINT_WEIGHT
from curricula.schedule import Schedule, ScheduleError
from curricula.wrappers import DEFAULT_JUDGE_STEPS
from policies.learned import DEFAULT_RESIDUAL_SCALE, MAX_RESIDUAL_SCALE

#: SB3's SAC, and SAC with a delayed, anchored actor (curricula.anchored_sac; for residuals)
ALGORITHMS = ("SAC", "AnchoredSAC", "TQC", "SBX_SAC", "SBX_TQC")
#: the JAX learners of the SBX package (the optional extra jax): their networks are not torch modules
JAX_ALGORITHMS = ("SBX_SAC", "SBX_TQC")
ROBOTS = ("iiwa14", "planar3")
VEC_ENVS = ("dummy", "subproc")
#: SAC arguments the trainer sets itself
RESERVED_ALGORITHM_KWARGS = ("policy", "env", "tensorboard_log", "verbose", "seed", "device", "_init_setup_model")
#: task env kwargs the trainer sets itself
RESERVED_ENV_KWARGS = ("robot", "observation", "task_ranges", "reward_weights", "render_mode")


#: env steps between two curriculum updates sent to the env copies (a move along the sigmoid goes in such steps)
DEFAULT_CURRICULUM_UPDATE_STEPS = 1000


class ConfigError(ValueError):
    """A training config that cannot be used (the message names the key)."""


#: the learner's action interfaces (ActionConfig.interface)
ACTION_INTERFACES = ("atacom", "ee_velocity", "ee_velocity_posture")
#: the action keys of the ee_velocity_posture interface alone
POSTURE_KEYS = ("posture_joints", "posture_range")


@dataclass(frozen=True)
class ActionConfig:
    """What the learner's action is: ``atacom``, the controller's tangent-space action in [-1, 1]^m
    (control.atacom.envs.AtacomAction); ``ee_velocity``, a planar EE velocity in [-1, 1]^2 times ``speed_max`` m/s
    (control.atacom.envs.EeVelocityAction), which the same controller makes safe; ``ee_velocity_posture``, that
    velocity and k = len(``posture_joints``) more entries p in [-1, 1] that set the null-space posture target
    q0 + ``posture_range`` * p of those joints (AtacomController.ee_velocity_posture_action). The exported
    checkpoint records it and every player maps the actor's action the same way."""

    interface: str = "atacom"
    speed_max: float = DEFAULT_EE_SPEED_MAX
    posture_joints: tuple[int, ...] = DEFAULT_POSTURE_JOINTS
    posture_range: float = DEFAULT_POSTURE_RANGE


@dataclass(frozen=True)
class EpisodeConfig:
    """How a training episode ends: the task's own rules (``end_at_hit`` false), or at the learner's first hit,
    judged by up to ``judge_steps`` more steps played with the arm braking (curricula.wrappers.JudgedHit; the
    thesis's episode design, §5.3.1). The evaluation always plays the task's whole episodes."""

    end_at_hit: bool = False
    judge_steps: int = DEFAULT_JUDGE_STEPS


@dataclass(frozen=True)
class EvaluationConfig:
    """Every ``every_steps`` env steps, ``episodes`` episodes of the task's challenge distribution drawn from
    ``seed`` (the same episodes each time) under ``realism``."""

    episodes: int = 100
    seed: int = 10_000
    every_steps: int = 25_000
    realism: str = "ideal"


@dataclass(frozen=True)
class CheckpointConfig:
    """A checkpoint every ``every_steps`` env steps; ``replay_buffer``: save the replay buffer with it (the last one
    only), so that a resumed run continues with the same experience."""

    every_steps: int = 25_000
    replay_buffer: bool = True


@dataclass(frozen=True)
class WarmStartConfig:
    """Behaviour cloning of an agent version before SAC (curricula.warmstart): ``episodes`` episodes of ``agent``
    recorded from ``seed`` on, ``epochs`` passes of the cloning loss in batches of ``batch_size`` at
    ``learning_rate``; the recorded transitions also go into the replay buffer. Then ``dagger_iterations`` rounds of
    DAgger: the clone plays ``dagger_episodes`` episodes, the agent labels the states it visits, and the actor is
    fitted ``dagger_epochs`` more passes on all labels so far (these transitions are the clone's, and also go into
    the replay buffer). Last, ``critic_steps`` gradient steps of the critics alone on the replay buffer (the actor
    held), so that SAC's first actor updates follow a critic of the clone. ``realisms``: the episodes (the
    demonstrations' and each round's) are split evenly over these realism profiles, in turn (empty: the run's
    ``env.realism``), so that one clone learns what it sees in each. ``keep``: which actor SAC starts from, the
    ``last`` one fitted or the ``best`` of the clone and the rounds' actors on episodes none was fitted on (each
    round's own episodes measure the actor before it, one more ``dagger_episodes`` the last; success, then the
    lower |action error| on those episodes' labels)."""

    agent: str = "baseline"
    episodes: int = 200
    seed: int = 20_000
    epochs: int = 30
    batch_size: int = 256
    learning_rate: float = 0.001
    dagger_iterations: int = 0
    dagger_episodes: int = 150
    dagger_epochs: int = 15
    critic_steps: int = 0
    realisms: tuple[str, ...] = ()
    keep: str = "last"


#: which warm-start actor SAC starts from (WarmStartConfig.keep)
WARM_START_KEEP = ("last", "best")
#: how a teacher's coefficients reach the env copies: one proposal per copy per episode, or one for all copies at
#: every SB3 rollout start (the seed's way)
TEACHER_ASSIGNMENTS = ("episode", "rollout")
#: the feature the schedule's reward stages keep with a teacher (the stage decides its weight)
STAGE_FEATURE = "constraint"


@dataclass(frozen=True)
class SmoothingConfig:
    """The thesis' remedy for the shift of the task distribution at each new proposal: ``episodes`` K (the copy's
    coefficients move to the proposal over K episodes) and/or ``mix`` alpha (the proposal is mixed with the target);
    at least one is set (curricula.teachers.CoefficientSmoother, which checks them)."""

    episodes: int | None = None
    mix: float | None = None


@dataclass(frozen=True)
class TeacherConfig:
    """An automatic curriculum: the teacher ``name`` (curricula.teachers.TEACHER_NAMES) with ``kwargs`` chooses the
    coefficients of ``features`` (hyperspherical angles, curricula.coefficients); ``target`` holds the raw weights
    the skill is evaluated with; ``assign`` one of :data:`TEACHER_ASSIGNMENTS`; ``smoothing`` None or a
    :class:`SmoothingConfig`."""

    name: str
    features: tuple[str, ...]
    target: dict[str, float]
    kwargs: dict[str, Any] = field(default_factory=dict)
    assign: str = "episode"
    smoothing: SmoothingConfig | None = None


@dataclass(frozen=True)
class ResidualConfig:
    """A residual skill (curricula.residual): the policy's action ``a`` is added to the scripted action of the
    machine of the hierarchical version ``agent`` in the run's ``machine_state`` as ``clip(a_scripted + scale * a,
    -1, 1)``; ``scale`` in (0, MAX_RESIDUAL_SCALE] is recorded in the exported checkpoint. ``initial_std`` in (0, 1]
    is the actor's spread at the zero start, the same in every state (the log-std head zeroed, its bias
    log(initial_std)): SAC's exploration around the script, in units of the policy's pre-scale action."""

    agent: str = "baseline"
    scale: float = DEFAULT_RESIDUAL_SCALE
    initial_std: float = 1.0


@dataclass(frozen=True)
class TrainConfig:
    """A validated training config; :func:`load_config` builds it from YAML."""

    skill: str
    schedule: Schedule
    total_steps: int
    robot: str = "iiwa14"
    algorithm: str = "SAC"
    algorithm_kwargs: dict[str, Any] = field(default_factory=dict)
    env: dict[str, Any] = field(default_factory=dict)
    observe_command: bool = False
    action: ActionConfig = field(default_factory=ActionConfig)
    episode: EpisodeConfig = field(default_factory=EpisodeConfig)
    #: raw reward weights the reward stages start from in place of the task's defaults (None: the defaults)
    reward_weights: dict[str, float] | None = None
    #: the state of the warm-start agent's machine the skill plays (cloned, evaluated); None: whole episodes
    machine_state: str | None = None
    #: the agent's ATACOM settings (agent.hierarchical.ATACOM_OVERRIDES) updated by the config's ``atacom``: what
    #: the env builders and the agents take; :attr:`atacom` is the config they make
    atacom_overrides: dict[str, Any] = field(default_factory=agent_atacom_overrides)
    reward_scale: float = 1.0
    constraint_weight: float = DEFAULT_CONSTRAINT_WEIGHT
    n_envs: int = 1
    vec_env: str = "dummy"
    torch_threads: int = 1
    curriculum_update_steps: int = DEFAULT_CURRICULUM_UPDATE_STEPS
    evaluation: EvaluationConfig = field(default_factory=EvaluationConfig)
    checkpoint: CheckpointConfig = field(default_factory=CheckpointConfig)
    init_from: Path | None = None
    warm_start: WarmStartConfig | None = None
    teacher: TeacherConfig | None = None
    residual: ResidualConfig | None = None
    #: the YAML as read (with the schedule inlined), stored beside the run
    raw: dict[str, Any] = field(default_factory=dict)
    #: the config's name (its file's stem): runs of one config form one group in the plots
    name: str = ""

    @property
    def atacom(self) -> AtacomConfig:
        """The ATACOM config the skill trains and is evaluated under (its checkpoint records it): the shipped
        defaults with :attr:`atacom_overrides`, so a skill trained under it plays in the default agent."""
        return load_atacom_config(None, **self.atacom_overrides)

    @property
    def base_weights(self) -> dict[str, float]:
        """The raw weights the reward stages start from (curricula.rewards.stage_weights): ``reward_weights``, or
        the task's default weights."""
        if self.reward_weights is not None:
            return dict(self.reward_weights)
        return dict(task_class(self.skill).default_weights)

    @property
    def ee_speed_max(self) -> float | None:
        """The EE speed of an ``ee_velocity`` or ``ee_velocity_posture`` action (None for the ATACOM action): what the
        env and players map."""
        return self.action.speed_max if self.action.interface != "atacom" else None

    @property
    def ee_posture(self) -> PostureAction | None:
        """The posture part of an ``ee_velocity_posture`` action (None for the other interfaces)."""
        if self.action.interface != "ee_velocity_posture":
            return None
        return PostureAction(self.action.posture_joints, self.action.posture_range)

    @property
    def puck_relative(self) -> bool:
        """Whether the policy observes the puck relative to the EE (``env.observe_puck_relative``)."""
        return bool(self.env.get("observe_puck_relative", False))

    @property
    def judge_steps(self) -> int | None:
        """The judged-hit steps of a run whose episodes end at the hit (None: the task's own episode ends)."""
        return self.episode.judge_steps if self.episode.end_at_hit else None


_TOP_KEYS = ("skill", "robot", "algorithm", "algorithm_kwargs", "env", "observe_command", "action", "episode",
             "reward_weights", "machine_state", "atacom",
             "reward_scale", "constraint_weight", "n_envs", "vec_env", "total_steps", "torch_threads", "schedule",
             "curriculum_update_steps", "evaluation", "checkpoint", "init_from", "warm_start", "teacher",
             "residual")


def load_config(path: str | Path) -> TrainConfig:
    """Read and validate a training config; relative paths in it resolve from the file's folder."""
    path = Path(path)
    raw = read_yaml(path, "config", ConfigError)
    return config_from_mapping(raw, base_dir=path.parent, name=path.stem)


def config_from_mapping(raw: Any, base_dir: Path = Path("."), name: str = "") -> TrainConfig:
    """Validate the YAML form (see the module docstring)."""
    if not isinstance(raw, Mapping):
        raise ConfigError(f"a training config must be a mapping, got {type(raw).__name__}")
    unknown = sorted(set(raw) - set(_TOP_KEYS))
    if unknown:
        raise ConfigError(f"unknown config key {unknown[0]!r}; valid: {', '.join(_TOP_KEYS)}")
    for key in ("skill", "total_steps", "schedule"):
        if key not in raw:
            raise ConfigError(f"config key {key!r} is required")
    skill = raw["skill"]
    if skill not in TASK_NAMES:
        raise ConfigError(f"skill must be one of {sorted(TASK_NAMES)}, got {skill!r}")
    robot = raw.get("robot", _default("robot"))
    if robot not in ROBOTS:
        raise ConfigError(f"robot must be one of {ROBOTS}, got {robot!r}")
    algorithm = raw.get("algorithm", _default("algorithm"))
    if algorithm not in ALGORITHMS:
        raise ConfigError(f"algorithm must be one of {ALGORITHMS}, got {algorithm!r}")
    algorithm_kwargs = _algorithm_kwargs(raw.get("algorithm_kwargs") or {}, algorithm)
    env = _mapping("env", raw.get("env") or {})
    reserved = sorted(set(env) & set(RESERVED_ENV_KWARGS))
    if reserved:
        raise ConfigError(f"env.{reserved[0]} is set by the trainer (robot: the top-level key; ranges and weights: "
                          "the schedule)")
    if not isinstance(env.get("observe_puck_relative", False), bool):
        raise ConfigError(f"env.observe_puck_relative must be true or false, got {env['observe_puck_relative']!r}")
    if env.get("opponents") is not None:
        try:
            version_opponents(env["opponents"])
        except ValueError as exc:
            raise ConfigError(f"env.opponents: {exc}") from None
    observe_command = raw.get("observe_command", _default("observe_command"))
    if not isinstance(observe_command, bool):
        raise ConfigError(f"observe_command must be true or false, got {observe_command!r}")
    if raw.get("residual") is not None and raw.get("teacher") is not None:
        # (before the machine_state checks, which would refuse the pair for the teacher's observed weights)
        raise ConfigError("residual with teacher: the shadow machine plays with the schedule's weights, not the "
                          "teacher's; drop one of them")
    machine_state = raw.get("machine_state")
    if machine_state is not None and machine_state not in STATES:
        raise ConfigError(f"machine_state must be null or one of {STATES}, got {machine_state!r}")
    if machine_state is not None and (env.get("observe_weights") or False):
        raise ConfigError("machine_state needs env.observe_weights false (the machine's learned skill feeds no "
                          "weights)")
    atacom_overrides = agent_atacom_overrides(_mapping("atacom", raw.get("atacom") or {}))
    try:
        load_atacom_config(None, **atacom_overrides)
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"atacom: {exc}") from None
    schedule_raw = raw["schedule"]
    try:
        if isinstance(schedule_raw, str):
            schedule_raw = read_yaml((base_dir / schedule_raw).resolve(), "schedule", ScheduleError)
        schedule = Schedule.from_mapping(skill, robot, schedule_raw)
    except ScheduleError as exc:
        raise ConfigError(f"schedule: {exc}") from None
    init_from = raw.get("init_from")
    if init_from is not None:
        if not isinstance(init_from, str):
            raise ConfigError(f"init_from must be a path to a checkpoint .zip, got {init_from!r}")
        init_from = (base_dir / init_from).resolve()
    evaluation = _section("evaluation", raw.get("evaluation") or {}, EvaluationConfig)
    if evaluation.realism not in PROFILES:
        raise ConfigError(f"evaluation.realism must be one of {sorted(PROFILES)}, got {evaluation.realism!r}")
    checkpoint = _section("checkpoint", raw.get("checkpoint") or {}, CheckpointConfig)
    warm_start = None
    if raw.get("warm_start") is not None:
        # with init_from too, the cloning starts from those weights (counter-attack from a defend policy)
        warm_start = _section("warm_start", raw["warm_start"], WarmStartConfig)
        if warm_start.keep not in WARM_START_KEEP:
            raise ConfigError(f"warm_start.keep must be one of {', '.join(WARM_START_KEEP)}, got {warm_start.keep!r}")
    # 0 SAC steps: the warm start (or init_from, or a residual's zero start: the script) alone, evaluated at step 0
    total_steps = _non_negative_int("total_steps", raw["total_steps"])
    if total_steps == 0 and warm_start is None and init_from is None and raw.get("residual") is None:
        raise ConfigError("total_steps 0 trains nothing: give a warm_start, init_from or residual, or steps")
    teacher = None
    if raw.get("teacher") is not None:
        teacher = _teacher_section(raw["teacher"], skill, env, schedule, warm_start)
    residual = None
    if raw.get("residual") is not None:
        residual = _residual_section(raw["residual"], machine_state, warm_start, algorithm_kwargs)
    action = _action_section(raw.get("action") or {}, robot)
    # init_from works for both: a torch run starts from a torch checkpoint, an SBX run from an SBX one
    if algorithm in JAX_ALGORITHMS and (warm_start is not None or residual is not None):
        what = "warm_start" if warm_start is not None else "residual"
        raise ConfigError(f"algorithm {algorithm} with {what}: that start writes torch weights, and an SBX learner's "
                          "networks are JAX ones; use SAC or TQC")
    if action.interface != "atacom" and (warm_start is not None or residual is not None):
        raise ConfigError(f"action.interface {action.interface!r} with {'warm_start' if warm_start else 'residual'}: "
                          "the scripted agent acts in the ATACOM action space; use interface atacom")
    if action.interface != "atacom" and observe_command:
        raise ConfigError(f"action.interface {action.interface} with observe_command: the command observation "
                          "describes the ATACOM action, which an EE-velocity learner does not choose; drop "
                          "observe_command")
    episode = _section("episode", raw.get("episode") or {}, EpisodeConfig)
    reward_weights = None
    if raw.get("reward_weights") is not None:
        if teacher is not None:
            raise ConfigError("reward_weights with teacher: the teacher sets the reward weights; drop one of them")
        reward_weights = dict(_mapping("reward_weights", raw["reward_weights"]))
        try:
            normalise_weights(reward_weights, tuple(task_class(skill).features))
        except ValueError as exc:
            raise ConfigError(f"reward_weights: {exc}") from None
        reward_weights = {k: float(v) for k, v in reward_weights.items()}
    config = TrainConfig(
        skill=skill, schedule=schedule, robot=robot, algorithm=algorithm, algorithm_kwargs=algorithm_kwargs,
        env=env, observe_command=observe_command, action=action, episode=episode, reward_weights=reward_weights,
        machine_state=machine_state,
        atacom_overrides=atacom_overrides, total_steps=total_steps,
        reward_scale=_positive_float("reward_scale", raw.get("reward_scale", _default("reward_scale"))),
        constraint_weight=_non_negative_float("constraint_weight",
                                              raw.get("constraint_weight", _default("constraint_weight"))),
        n_envs=_positive_int("n_envs", raw.get("n_envs", _default("n_envs"))),
        vec_env=_choice("vec_env", raw.get("vec_env", _default("vec_env")), VEC_ENVS),
        torch_threads=_positive_int("torch_threads", raw.get("torch_threads", _default("torch_threads"))),
        curriculum_update_steps=_positive_int(
            "curriculum_update_steps", raw.get("curriculum_update_steps", _default("curriculum_update_steps"))),
        evaluation=evaluation, checkpoint=checkpoint, init_from=init_from, warm_start=warm_start, teacher=teacher,
        residual=residual, raw={**dict(raw), "schedule": schedule_raw}, name=name or skill)
    return config


_TEACHER_KEYS = ("name", "kwargs", "features", "target", "assign", "smoothing")


def task_class(task: str) -> type:
    """The task env class of a short task name (its reward features and default weights)."""
    entry_point = gym.spec(TASK_NAMES[task]).entry_point
    if callable(entry_point):
        return entry_point
    module, _, name = entry_point.partition(":")
    return getattr(importlib.import_module(module), name)


def _teacher_section(value: Any, skill: str, env: Mapping[str, Any], schedule: Schedule,
                     warm_start: WarmStartConfig | None) -> TeacherConfig:
    # the teachers import scikit-learn: only a config with a teacher pays for it
    from curricula.teachers import TEACHER_NAMES, make_teacher

    value = _mapping("teacher", value)
    unknown = sorted(set(value) - set(_TEACHER_KEYS))
    if unknown:
        raise ConfigError(f"unknown key teacher.{unknown[0]}; valid: {', '.join(_TEACHER_KEYS)}")
    for key in ("name", "features", "target"):
        if key not in value:
            raise ConfigError(f"teacher.{key} is required")
    name = value["name"]
    if name not in TEACHER_NAMES:
        raise ConfigError(f"teacher.name must be one of {TEACHER_NAMES}, got {name!r}")
    if env.get("observe_weights") is not True:
        raise ConfigError("teacher needs env.observe_weights true (the student observes the coefficients it is "
                          "trained with)")
    if warm_start is not None:
        raise ConfigError("teacher with warm_start: the demonstrations would observe the schedule's weights, not "
                          "the teacher's; drop one of them")
    # the features the task weighs by default, but the stage's (a feature off by default is not the teacher's)
    task = task_class(skill)
    teachable = tuple(f for f in task.features if f != STAGE_FEATURE and task.default_weights.get(f, 0.0) > 0.0)
    features = value["features"]
    if not isinstance(features, list) or not all(isinstance(f, str) for f in features) \
            or len(set(features)) != len(features) or set(features) != set(teachable):
        raise ConfigError(f"teacher.features must list the {skill} task's default-weighted features but "
                          f"{STAGE_FEATURE!r} (the schedule's reward stage sets it) once each: {list(teachable)}, got "
                          f"{features!r}")
    target = dict(_mapping("teacher.target", value["target"]))
    stray = sorted(set(target) - set(features))
    if stray:
        raise ConfigError(f"teacher.target names {stray[0]!r}, not one of teacher.features")
    for key, weight in target.items():
        if isinstance(weight, bool) or not isinstance(weight, int | float) or not weight >= 0 \
                or weight == float("inf"):
            raise ConfigError(f"teacher.target.{key} must be a finite number >= 0, got {weight!r}")
    if not any(target.values()):
        raise ConfigError("teacher.target must give at least one feature a positive weight")
    assign = _choice("teacher.assign", value.get("assign", "episode"), TEACHER_ASSIGNMENTS)
    if any(p.reward_stage == 2 for p in schedule.phases):
        raise ConfigError("teacher with schedule reward_stage 2: stage 2 adds the conceded-goal penalty, a weight "
                          "the teacher sets; use stage 1 (no constraint term) or 3 (with it)")
    kwargs = dict(_mapping("teacher.kwargs", value.get("kwargs") or {}))
    smoothing = _smoothing(value.get("smoothing"), tuple(features), target)
    config = TeacherConfig(name=name, features=tuple(features), target={k: float(v) for k, v in target.items()},
                           kwargs=kwargs, assign=assign, smoothing=smoothing)
    try:  # the teacher's own checks of its kwargs, now rather than at the start of training
        make_teacher(name, len(features) - 1, 0, **teacher_kwargs(config))
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"teacher.kwargs: {exc}") from None
    return config


def teacher_kwargs(teacher: TeacherConfig) -> dict[str, Any]:
    """The keyword arguments of ``make_teacher`` for ``teacher``: its kwargs, and for ``none`` the target's angles
    (the fixed teacher proposes the target coefficients)."""
    if teacher.name != "none" or "theta" in teacher.kwargs:
        return dict(teacher.kwargs)
    from curricula.coefficients import CoefficientSpace

    return {**teacher.kwargs, "theta": CoefficientSpace(teacher.features).angles(teacher.target).tolist()}


def _smoothing(value: Any, features: tuple[str, ...], target: Mapping[str, float]) -> SmoothingConfig | None:
    if value is None:
        return None
    from curricula.coefficients import CoefficientSpace
    from curricula.teachers import CoefficientSmoother

    value = _mapping("teacher.smoothing", value)
    if not value or not set(value) <= {"episodes", "mix"}:
        raise ConfigError(f"teacher.smoothing must be null or a mapping of episodes: K and/or mix: alpha, got "
                          f"{dict(value)!r}")
    try:  # the smoother's own checks of K and alpha
        CoefficientSmoother(CoefficientSpace(features), target, **value)
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"teacher.smoothing: {exc}") from None
    return SmoothingConfig(episodes=value.get("episodes"), mix=None if value.get("mix") is None
                           else float(value["mix"]))


def _residual_section(value: Any, machine_state: str | None, warm_start: WarmStartConfig | None,
                      algorithm_kwargs: Mapping[str, Any]) -> ResidualConfig:
    residual = _section("residual", value, ResidualConfig)
    if residual.initial_std > 1.0:
        raise ConfigError(f"residual.initial_std must be a number in (0, 1], got {residual.initial_std!r}")
    if residual.scale > MAX_RESIDUAL_SCALE:
        raise ConfigError(f"residual.scale must be a number in (0, {MAX_RESIDUAL_SCALE}], got {residual.scale!r}")
    if machine_state is None:
        raise ConfigError("residual needs machine_state: a residual plays as one state's skill, on that state's "
                          "scripted skill")
    if warm_start is not None:
        raise ConfigError("residual with warm_start: a residual starts at the script (its mean layer zeroed), a clone "
                          "would replace that start; drop one of them")
    if algorithm_kwargs.get("use_sde"):
        raise ConfigError("residual with algorithm_kwargs.use_sde: the zero start and the export need an actor "
                          "without gSDE")
    try:  # the machine plays in every env copy: an unknown version fails here, not in a worker
        version = resolve_participant(residual.agent)
    except AgentVersionError as exc:
        raise ConfigError(f"residual.agent: {exc}") from None
    if version.factory != HIERARCHICAL_FACTORY:
        raise ConfigError(f"residual.agent {residual.agent!r} is built by {version.factory}; a residual corrects a "
                          f"state of a machine, which only {HIERARCHICAL_FACTORY} plays")
    return residual


def _default(name: str) -> Any:
    """The default of a TrainConfig field (one place for each default)."""
    return TrainConfig.__dataclass_fields__[name].default


def algorithm_class(name: str) -> type:
    """The SB3 algorithm class of a config's ``algorithm`` name (TQC: sb3-contrib's, a project dependency)."""
    from stable_baselines3 import SAC

    from curricula.anchored_sac import AnchoredSAC

    if name == "TQC":
        try:
            from sb3_contrib import TQC
        except ImportError:
            raise ConfigError("algorithm TQC needs the sb3-contrib package (a project dependency): pip install "
                              "sb3-contrib") from None
        return TQC
    if name in JAX_ALGORITHMS:
        try:
            import sbx
        except ImportError:
            raise ConfigError(f"algorithm {name} needs the SBX package (the optional extra): pip install -e "
                              "'.[jax]'") from None
        return {"SBX_SAC": sbx.SAC, "SBX_TQC": sbx.TQC}[name]
    classes = {"SAC": SAC, "AnchoredSAC": AnchoredSAC}
    if name not in classes:
        raise ConfigError(f"algorithm must be one of {ALGORITHMS}, got {name!r}")
    return classes[name]


def _algorithm_kwargs(value: Any, algorithm: str) -> dict[str, Any]:
    from stable_baselines3 import SAC

    kwargs = dict(_mapping("algorithm_kwargs", value))
    own = set(inspect.signature(algorithm_class(algorithm).__init__).parameters) - {"args", "kwargs"}
    valid = (set(inspect.signature(SAC.__init__).parameters) | own) - {"self", *RESERVED_ALGORITHM_KWARGS}
    for key in kwargs:
        if key in RESERVED_ALGORITHM_KWARGS:
            raise ConfigError(f"algorithm_kwargs.{key} is set by the trainer (seed and device: command-line options)")
        if key not in valid:
            raise ConfigError(f"unknown algorithm_kwargs key {key!r} for {algorithm}; valid: "
                              f"{', '.join(sorted(valid))}")
    if isinstance(kwargs.get("train_freq"), list):  # YAML has no tuples: [4, step] -> (4, "step")
        kwargs["train_freq"] = tuple(kwargs["train_freq"])
    policy_kwargs = kwargs.get("policy_kwargs")
    if policy_kwargs is not None:
        policy_kwargs = dict(_mapping("algorithm_kwargs.policy_kwargs", policy_kwargs))
        arch = policy_kwargs.get("net_arch")
        if arch is not None and not (isinstance(arch, list) and arch and all(
                isinstance(n, int) and not isinstance(n, bool) and n > 0 for n in arch)):
            raise ConfigError(f"algorithm_kwargs.policy_kwargs.net_arch must be a list of positive layer sizes, got "
                              f"{arch!r}")
        kwargs["policy_kwargs"] = policy_kwargs
    return kwargs


def _action_section(value: Any, robot: str) -> ActionConfig:
    """The ``action`` section: its interface, speed and (``ee_velocity_posture`` only) the posture joints of
    ``robot`` and range."""
    value = dict(_mapping("action", value))
    posture = {key: value.pop(key) for key in POSTURE_KEYS if key in value}
    action = _section("action", value, ActionConfig)
    if action.interface not in ACTION_INTERFACES:
        raise ConfigError(f"action.interface must be one of {ACTION_INTERFACES}, got {action.interface!r}")
    if action.interface != "ee_velocity_posture":
        if posture:
            raise ConfigError(f"action.{next(iter(posture))} belongs to the ee_velocity_posture interface, not "
                              f"{action.interface!r}")
        return action
    n_joints = robot_spec(robot).n_joints
    joints = posture.get("posture_joints", list(DEFAULT_POSTURE_JOINTS))
    if not isinstance(joints, list | tuple) or not joints:
        raise ConfigError(f"action.posture_joints must be a non-empty list of 0-based joint indices, got {joints!r}")
    for joint in joints:
        if isinstance(joint, bool) or not isinstance(joint, int) or not 0 <= joint < n_joints:
            raise ConfigError(f"action.posture_joints: {joint!r} is not a joint of the {robot} (0-based indices 0 to "
                              f"{n_joints - 1})")
    if len(set(joints)) != len(joints):
        raise ConfigError(f"action.posture_joints must name each joint once, got {list(joints)!r}")
    posture_range = _positive_float("action.posture_range", posture.get("posture_range", DEFAULT_POSTURE_RANGE))
    if not math.isfinite(posture_range):
        raise ConfigError(f"action.posture_range must be a finite number > 0 (rad), got {posture_range!r}")
    return replace(action, posture_joints=tuple(joints), posture_range=posture_range)


def _section(name: str, value: Any, cls: type) -> Any:
    value = _mapping(name, value)
    defaults = cls()
    known = set(defaults.__dataclass_fields__)
    unknown = sorted(set(value) - known)
    if unknown:
        raise ConfigError(f"unknown key {name}.{unknown[0]}; valid: {', '.join(sorted(known))}")
    checked: dict[str, Any] = {}
    for key, item in value.items():
        default = getattr(defaults, key)
        label = f"{name}.{key}"
        if isinstance(default, bool):
            if not isinstance(item, bool):
                raise ConfigError(f"{label} must be true or false, got {item!r}")
            checked[key] = item
        elif isinstance(default, int):
            # a seed and a count of optional rounds may be 0
            zero_ok = key in ("seed", "dagger_iterations", "critic_steps")
            checked[key] = _non_negative_int(label, item) if zero_ok else _positive_int(label, item)
        elif isinstance(default, float):
            checked[key] = _positive_float(label, item)
        elif isinstance(default, tuple):  # realism profile names
            if not isinstance(item, list) or not all(isinstance(v, str) and v in PROFILES for v in item):
                raise ConfigError(f"{label} must be a list of realism profiles ({sorted(PROFILES)}), got {item!r}")
            checked[key] = tuple(item)
        else:
            if not isinstance(item, str) or not item:
                raise ConfigError(f"{label} must be a non-empty string, got {item!r}")
            checked[key] = item
    return cls(**checked)


def _mapping(name: str, value: Any) -> Mapping[str, Any]:
    if not isinstance(value, Mapping):
        raise ConfigError(f"{name} must be a mapping, got {value!r}")
    return value


def _positive_int(name: str, value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise ConfigError(f"{name} must be a positive integer, got {value!r}")
    return value


def _non_negative_int(name: str, value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        raise ConfigError(f"{name} must be an integer >= 0, got {value!r}")
    return value


def _positive_float(name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not value > 0:
        raise ConfigError(f"{name} must be a number > 0, got {value!r}")
    return float(value)


def _non_negative_float(name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not value >= 0:
        raise ConfigError(f"{name} must be a number >= 0, got {value!r}")
    return float(value)


def _choice(name: str, value: Any, choices: tuple[str, ...]) -> str:
    if value not in choices:
        raise ConfigError(f"{name} must be one of {choices}, got {value!r}")
    return value
