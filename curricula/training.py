"""The trainer: SAC on a skill's ATACOM training env under its curriculum, with logs, checkpoints and resume.

A run folder holds::

    run.json                      config, seed, device and one entry per start (fresh or resumed)
    logs/progress.csv, logs/events.out.tfevents.*   SB3 logger (CSV and TensorBoard)
    evaluations.jsonl             one evaluation result per line
    checkpoints/model_<N>_steps.zip, checkpoints/replay_buffer.pkl, checkpoints/latest.json
    checkpoints/teacher_state.json    with a teacher: its state at the last checkpoint (curricula.teacher_callback)
    teacher.jsonl                 with a teacher: one record per training episode (theta, coefficients, return)
    best/model.zip, best/best.json     the policy of the best evaluation so far
    warm_start/                   with a warm start, while it runs: its progress after the cloning and after each
                                  DAgger round (state.json, the labels of each stage, the actor); removed when the
                                  run ends

``resume=True`` loads ``checkpoints/latest.json``: the model (its step count), the replay buffer if it was saved,
the teacher's state if the config has one, and cuts the CSV, ``evaluations.jsonl`` and ``teacher.jsonl`` back to the
checkpoint's step (the steps after it are trained again);
the schedule, evaluation and checkpoint grids follow from the step count. A run stopped during its warm start
(before its first checkpoint) resumes the warm start after its last finished stage, the cloning or a DAgger
round: a long DAgger warm start survives the end of a session, and the resumed run's clone is the one an
unbroken run makes.
"""

from __future__ import annotations

import copy
import csv
import dataclasses
import functools
import json
import os
import shutil
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch
from stable_baselines3 import SAC
from stable_baselines3.common.callbacks import BaseCallback, CallbackList
from stable_baselines3.common.logger import CSVOutputFormat, Logger, TensorBoardOutputFormat
from stable_baselines3.common.save_util import load_from_zip_file
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecEnv

from agent.versions import resolve_participant
from arena.agents import load_factory
from arena.tasks.rewards import normalise_weights
from curricula.callbacks import (
    EVALUATIONS,
    LATEST,
    CurriculumCallback,
    EvaluationCallback,
    ProgressCallback,
    ReturnEvaluation,
    RunCheckpointCallback,
    write_json_atomic,
)
from curricula.coefficients import CoefficientSpace
from curricula.config import (
    JAX_ALGORITHMS,
    ConfigError,
    TrainConfig,
    WarmStartConfig,
    algorithm_class,
    task_class,
    teacher_kwargs,
)
from curricula.residual import make_residual_training_env, zero_init_actor
from curricula.rewards import stage_weights
from curricula.teacher_callback import TEACHER_LOG, TeacherCallback, cut_teacher_log
from curricula.warmstart import (
    Demonstrations,
    add_to_replay,
    behaviour_clone,
    collect_demonstrations,
    concatenate,
    demonstration_log_likelihood,
    deterministic_policy,
    mean_absolute_error,
    pretrain_critics,
)
from curricula.wrappers import make_training_env

DEVICES = ("cpu", "cuda")
#: episodes between two SB3 log dumps (training return and success rate over the last 100 episodes)
LOG_INTERVAL_EPISODES = 10
#: the CSV column of the env step of each logged row
STEP_COLUMN = "time/total_timesteps"
#: the run folder's record of a warm start in progress
WARM_START_DIR = "warm_start"
_DEMONSTRATION_ARRAYS = ("observations", "actions", "rewards", "next_observations", "dones", "executed_actions")


class RunError(RuntimeError):
    """A run folder that cannot be started or resumed as asked."""


@dataclass(frozen=True)
class TrainResult:
    """What one call of :func:`train` did."""

    out_dir: Path
    start_steps: int
    end_steps: int
    wall_s: float
    last_evaluation: dict[str, Any] | None

    @property
    def steps_per_s(self) -> float:
        return (self.end_steps - self.start_steps) / self.wall_s if self.wall_s > 0 else 0.0


def build_vec_env(config: TrainConfig) -> VecEnv:
    """The VecEnv of ``config.n_envs`` training env copies (DummyVecEnv or SubprocVecEnv); with ``residual`` each
    copy runs the residual agent's machine in shadow (``curricula.residual.make_residual_training_env``)."""
    env_kwargs = {**config.env, "robot": config.robot}
    if config.residual is None:
        make = functools.partial(make_training_env, config.skill, env_kwargs, dict(config.atacom_overrides),
                                 config.reward_scale, observe_command=config.observe_command,
                                 ee_speed_max=config.ee_speed_max, judge_steps=config.judge_steps,
                                 ee_posture=config.ee_posture)
    else:
        make = functools.partial(make_residual_training_env, config.skill, env_kwargs, dict(config.atacom_overrides),
                                 config.reward_scale, config.observe_command, config.residual.agent,
                                 config.machine_state, config.residual.scale)
    fns = [make] * config.n_envs
    return SubprocVecEnv(fns) if config.vec_env == "subproc" else DummyVecEnv(fns)


def observed_coefficients(config: TrainConfig) -> dict[str, float] | None:
    """The coefficients a policy trained with ``observe_weights`` is evaluated and played with, in the task's
    feature order (None without ``observe_weights``): those of the schedule's final reward stage, or with a teacher
    its target beside the final stage's weights of the features the teacher does not set (the constraint term)."""
    if not config.env.get("observe_weights", False):
        return None
    cls = task_class(config.skill)
    final_stage = config.schedule.at(config.schedule.total_steps).reward_stage
    raw = stage_weights(cls.features, config.base_weights, final_stage, config.constraint_weight)
    if config.teacher is not None:
        raw = {**config.teacher.target, **_untaught(raw, config.teacher.features)}
    coefficients = normalise_weights(raw, cls.features)
    return {k: coefficients[k] for k in cls.features}


def _untaught(weights: dict[str, float], taught: tuple[str, ...]) -> dict[str, float]:
    """The weights of the features a teacher does not set."""
    return {k: v for k, v in weights.items() if k not in taught}


def build_teacher_callback(config: TrainConfig, seed: int, out_dir: Path) -> TeacherCallback:
    """The teacher of ``config.teacher`` seeded with the run's seed, in its callback: the schedule's reward stage
    gives the weights of the features the teacher does not set (the constraint term from stage 3 on)."""
    from curricula.teachers import make_teacher

    spec = config.teacher
    if spec is None:
        raise ValueError("the config has no teacher section")
    cls = task_class(config.skill)
    space = CoefficientSpace(spec.features)
    teacher = make_teacher(spec.name, space.dims, seed, **teacher_kwargs(spec))
    smoother = None
    if spec.smoothing is not None:
        from curricula.teachers import CoefficientSmoother

        options = {k: v for k, v in (("episodes", spec.smoothing.episodes), ("mix", spec.smoothing.mix))
                   if v is not None}
        smoother = CoefficientSmoother(space, spec.target, **options)

    def schedule_weights(step: int) -> dict[str, float]:
        stage = config.schedule.at(step).reward_stage
        return _untaught(stage_weights(cls.features, config.base_weights, stage, config.constraint_weight),
                         spec.features)

    return TeacherCallback(teacher, space, cls.features, out_dir / TEACHER_LOG, spec.assign, schedule_weights,
                           smoother)


def return_evaluation(config: TrainConfig) -> ReturnEvaluation | None:
    """With a teacher: the evaluation's return and reward features on the coefficients it is evaluated with."""
    coefficients = observed_coefficients(config)
    if config.teacher is None or coefficients is None:
        return None
    make = functools.partial(make_training_env, config.skill,
                             {**config.env, "robot": config.robot, "realism": config.evaluation.realism},
                             dict(config.atacom_overrides), 1.0, observe_command=config.observe_command,
                             ee_speed_max=config.ee_speed_max, ee_posture=config.ee_posture)
    return ReturnEvaluation(make, coefficients)


def observed_weights(config: TrainConfig) -> np.ndarray | None:
    """:func:`observed_coefficients` as the vector the observation carries."""
    coefficients = observed_coefficients(config)
    return None if coefficients is None else np.array(list(coefficients.values()))


class _ResumableCSV(CSVOutputFormat):
    """SB3's CSV writer continuing an existing file: its columns are kept and rows after ``keep_until`` (the
    checkpoint's step) are dropped, because those steps are trained again."""

    def __init__(self, filename: str, keep_until: int | None) -> None:
        path = Path(filename)
        if keep_until is None or not path.exists() or path.stat().st_size == 0:
            super().__init__(filename)
            return
        with path.open(newline="") as f:
            rows = list(csv.reader(f))
        header, body = rows[0], rows[1:]
        col = header.index(STEP_COLUMN) if STEP_COLUMN in header else None
        kept = [r for r in body if col is None or (r[col] != "" and float(r[col]) <= keep_until)]
        with path.open("w", newline="") as f:
            writer = csv.writer(f)
            writer.writerow(header)
            writer.writerows(kept)
        self.file = path.open("r+")
        self.file.seek(0, 2)
        self.keys = list(header)
        self.separator = ","
        self.quotechar = '"'


def _cut_evaluations(path: Path, keep_until: int) -> None:
    """Drop the evaluations after the checkpoint a run resumes from (they are run again)."""
    if not path.exists():
        return
    lines = [line for line in path.read_text().splitlines() if json.loads(line)["num_timesteps"] <= keep_until]
    path.write_text("".join(line + "\n" for line in lines))


def make_logger(log_dir: Path, keep_until: int | None) -> Logger:
    """SB3's logger writing ``progress.csv`` (continued from ``keep_until`` on resume) and TensorBoard events."""
    try:
        from torch.utils.tensorboard import SummaryWriter  # noqa: F401  (SB3 needs it for the TensorBoard format)
    except ImportError:
        raise RunError("the TensorBoard log needs the tensorboard package (a project dependency): pip install "
                       "tensorboard") from None
    log_dir.mkdir(parents=True, exist_ok=True)
    return Logger(str(log_dir), [_ResumableCSV(str(log_dir / "progress.csv"), keep_until),
                                 TensorBoardOutputFormat(str(log_dir))])


def _load_sbx_init_weights(model: Any, path: Path) -> None:
    """An SBX learner's start from another SBX run's checkpoint: the actor's parameters and the critics' (online and
    target), which must match this model's shapes; the optimiser states and the entropy coefficient start fresh, as
    the torch path's do. An SBX checkpoint pickles its policy, so only a run of this lab's should be given."""
    import zipfile

    import jax

    try:
        with zipfile.ZipFile(path) as archive:
            torch_weights = "policy.pth" in archive.namelist()
    except (OSError, zipfile.BadZipFile) as exc:
        raise ConfigError(f"init_from: cannot read {path} as a checkpoint: {exc}") from None
    if torch_weights:  # SBX would load it as a fresh random policy without a word
        raise ConfigError(f"init_from: {path} holds torch weights (an SB3 run's); an SBX learner starts only from an "
                          "SBX run of the same learner")
    try:
        theirs = type(model).load(path, device="cpu").policy
    except Exception as exc:  # another learner's archive or a broken one: say which and why
        raise ConfigError(f"init_from: cannot read {path} as a {type(model).__name__} checkpoint of SBX: "
                          f"{type(exc).__name__}: {exc}") from None
    own = model.policy
    for name in ("actor_state", "qf_state"):
        if not hasattr(theirs, name):
            raise ConfigError(f"init_from: {path} holds no {name} (not an SBX SAC/TQC policy)")
    pairs = [("actor", own.actor_state.params, theirs.actor_state.params),
             ("critics", own.qf_state.params, theirs.qf_state.params)]
    for what, mine, other in pairs:
        mine_shapes = jax.tree_util.tree_map(lambda a: tuple(a.shape), mine)
        other_shapes = jax.tree_util.tree_map(lambda a: tuple(a.shape), other)
        if mine_shapes != other_shapes:
            raise ConfigError(f"init_from: {path} has another {what} network; the observation size, action size and "
                              "net_arch must match")
    own.actor_state = own.actor_state.replace(params=theirs.actor_state.params)
    own.qf_state = own.qf_state.replace(params=theirs.qf_state.params, target_params=theirs.qf_state.target_params)


def _load_init_weights(model: SAC, path: Path) -> None:
    """Start the policy (actor and critics) from another run's checkpoint: its tensors only (no pickled objects
    are loaded), which must match this model's network shapes."""
    if not path.exists():
        raise ConfigError(f"init_from: {path} does not exist")
    if type(model).__module__.startswith("sbx."):
        _load_sbx_init_weights(model, path)
        return
    try:
        _, params, _ = load_from_zip_file(path, load_data=False, device=model.device)
    except Exception as exc:  # a file that is not an SB3 zip: say which and why
        raise ConfigError(f"init_from: cannot read {path} as an SB3 checkpoint: {exc}") from None
    if not params or "policy" not in params:
        raise ConfigError(f"init_from: {path} holds no policy parameters")
    own = model.policy.state_dict()
    theirs = params["policy"]
    mismatched = [k for k in own if k not in theirs or theirs[k].shape != own[k].shape]
    if mismatched or set(theirs) - set(own):
        detail = mismatched[0] if mismatched else sorted(set(theirs) - set(own))[0]
        raise ConfigError(f"init_from: {path} has another network (first difference: {detail}); the observation "
                          "size, action size and net_arch must match")
    model.policy.load_state_dict(theirs)


def machine_agent_name(config: TrainConfig) -> str:
    """The agent version whose machine a ``machine_state`` skill plays in: the residual's or the warm start's
    agent, else the baseline."""
    if config.residual is not None:
        return config.residual.agent
    return config.warm_start.agent if config.warm_start is not None else "baseline"


def machine_of(config: TrainConfig) -> tuple[str, str, dict[str, Any]] | None:
    """(state, factory, params) of the machine a ``machine_state`` skill is evaluated in (that of
    :func:`machine_agent_name`); None without ``machine_state``."""
    if config.machine_state is None:
        return None
    version = resolve_participant(machine_agent_name(config))
    return config.machine_state, version.factory, dict(version.params)


def residual_scale(config: TrainConfig) -> float | None:
    """The scale a residual run's policy is exported with; None for a plain skill."""
    return None if config.residual is None else config.residual.scale


class WarmStartProgress:
    """A warm start's finished stages in ``directory`` (the run's ``warm_start/``): after the cloning (stage 0) and
    after each DAgger round k (stage k), the labels that stage collected (``labels_<k>.npz``), the actor as fitted
    then (``actor_<k>.pt``) and ``state.json`` naming the last stage, written last, so a run killed at any moment
    leaves a consistent record of its last finished stage. ``state.json`` also keeps the warm-start config and the
    seed: a record of another warm start is refused."""

    def __init__(self, directory: Path, config: WarmStartConfig, seed: int) -> None:
        # as JSON keeps it (tuples become lists), to compare with a record
        self.directory, self.seed = directory, seed
        self.config = json.loads(json.dumps(dataclasses.asdict(config)))

    @property
    def state_path(self) -> Path:
        return self.directory / "state.json"

    def exists(self) -> bool:
        return self.state_path.exists()

    def save(self, model: SAC, stage: int, labels: Demonstrations, figures: dict[str, Any], rounds: list[dict],
             wall_s: float) -> None:
        """Record stage ``stage`` finished: its labels, the model's actor now, the figures so far."""
        self.directory.mkdir(parents=True, exist_ok=True)
        tmp = self.directory / f"labels_{stage}.tmp.npz"
        np.savez(tmp, episodes=labels.episodes, successes=labels.successes,
                 **{name: getattr(labels, name) for name in _DEMONSTRATION_ARRAYS})
        tmp.replace(self.directory / f"labels_{stage}.npz")
        torch.save(model.actor.state_dict(), self.directory / f"actor_{stage}.tmp.pt")
        (self.directory / f"actor_{stage}.tmp.pt").replace(self.directory / f"actor_{stage}.pt")
        write_json_atomic(self.state_path, {"stage": stage, "config": self.config, "seed": self.seed,
                                            "figures": figures, "rounds": rounds, "wall_s": wall_s})
        if self.config["keep"] == "last":  # keep: best chooses among every stage's actor at the end
            (self.directory / f"actor_{stage - 1}.pt").unlink(missing_ok=True)

    def actor(self, stage: int) -> dict[str, torch.Tensor]:
        """The actor's weights as recorded after ``stage`` (every stage's are kept with ``keep: best``)."""
        return torch.load(self.directory / f"actor_{stage}.pt", weights_only=True)

    def check(self) -> dict[str, Any]:
        """The record's state; RunError if it is another warm start's (config or seed)."""
        state = json.loads(self.state_path.read_text())
        if state["config"] != self.config or state["seed"] != self.seed:
            raise RunError(f"{self.directory} records the warm start of another config or seed (seed "
                           f"{state['seed']}, warm_start {state['config']}); remove it to start afresh")
        return state

    def load(self, model: SAC) -> tuple[int, list[Demonstrations], dict[str, Any], list[dict], float]:
        """The last finished stage, the labels of stages 0 to it, the figures, the rounds' figures and the wall
        time so far; loads that stage's actor into ``model``."""
        state = self.check()
        stage = int(state["stage"])
        labelled = []
        for k in range(stage + 1):
            with np.load(self.directory / f"labels_{k}.npz") as data:
                labelled.append(Demonstrations(**{name: data[name] for name in _DEMONSTRATION_ARRAYS},
                                               episodes=int(data["episodes"]), successes=int(data["successes"])))
        model.actor.load_state_dict(self.actor(stage))
        return stage, labelled, state["figures"], state["rounds"], float(state["wall_s"])


def warm_start(model: SAC, config: TrainConfig, seed: int, progress_dir: Path | None = None,
               report: Callable[[str], None] | None = None) -> dict[str, Any]:
    """Behaviour cloning of ``config.warm_start.agent`` into the model's actor, then its DAgger rounds, and every
    transition into the replay buffer (curricula.warmstart), on the training env at the schedule's first point;
    returns the figures. With ``progress_dir`` each finished stage is recorded there (:class:`WarmStartProgress`),
    and a record found there is resumed after its last stage. ``report`` gets one line per finished stage."""
    ws = config.warm_start
    if ws is None:
        raise ValueError("the config has no warm_start section")
    t0 = time.perf_counter()
    progress = None if progress_dir is None else WarmStartProgress(progress_dir, ws, seed)
    version = resolve_participant(ws.agent)
    version.verify_checkpoints()
    factory = load_factory(version.factory)
    cls = task_class(config.skill)
    start = config.schedule.at(0)
    envs = []
    for realism in ws.realisms or (config.env.get("realism", "ideal"),):
        env = make_training_env(config.skill, {**config.env, "robot": config.robot, "realism": realism},
                                dict(config.atacom_overrides), config.reward_scale,
                                observe_command=config.observe_command)
        env.get_wrapper_attr("set_curriculum")(start.ranges.as_dict(), stage_weights(
            cls.features, config.base_weights, start.reward_stage, config.constraint_weight))
        envs.append(env)

    def collect(episodes: int, first_seed: int, policy: Callable[[np.ndarray], np.ndarray] | None = None
                ) -> Demonstrations:
        # the episodes split evenly over the realism profiles, seeds consecutive across them
        parts, offset = [], 0
        for i, env in enumerate(envs):
            count = episodes // len(envs) + (1 if i < episodes % len(envs) else 0)
            if count:
                parts.append(collect_demonstrations(env, factory, version.params, count, first_seed + offset,
                                                    policy=policy, machine_state=config.machine_state))
            offset += count
        return concatenate(parts)

    def record(stage: int) -> None:
        if ws.keep == "best":
            actors.append(copy.deepcopy(model.actor.state_dict()))
        wall = earlier_wall + time.perf_counter() - t0
        if progress is not None:
            progress.save(model, stage, labelled[-1], figures, rounds, wall)
        if report is not None:
            last = rounds[-1] if rounds else figures
            report(f"warm start: {'cloning' if stage == 0 else f'DAgger round {stage} of {ws.dagger_iterations}'} "
                   f"done after {wall:.0f} s; {sum(p.steps for p in labelled)} labels, |action error| "
                   f"{last['mean_abs_error']:.3f}")

    earlier_wall = 0.0
    actors: list[dict[str, torch.Tensor]] = []  # each finished stage's actor, for keep: best
    try:
        if progress is not None and progress.exists():
            done, labelled, figures, rounds, earlier_wall = progress.load(model)
            if ws.keep == "best":
                actors = [progress.actor(k) for k in range(done + 1)]
            if report is not None:
                report(f"warm start: resumed after {'the cloning' if done == 0 else f'DAgger round {done}'}")
        else:
            demos = collect(ws.episodes, ws.seed)
            before = demonstration_log_likelihood(model, demos)
            losses = behaviour_clone(model, demos, ws.epochs, ws.batch_size, ws.learning_rate, seed)
            figures = {"agent": ws.agent, "episodes": demos.episodes, "steps": demos.steps,
                       "demo_success_rate": demos.success_rate, "log_likelihood_before": before,
                       "log_likelihood_after": demonstration_log_likelihood(model, demos), "epoch_loss": losses,
                       "mean_abs_error": mean_absolute_error(model, demos)}
            labelled, rounds, done = [demos], [], 0
            record(0)
        def round_seed(k: int) -> int:
            # each round's episodes are new ones (after the demonstrations' seeds and the earlier rounds')
            return ws.seed + ws.episodes + k * ws.dagger_episodes

        for k in range(done, ws.dagger_iterations):
            visited = collect(ws.dagger_episodes, round_seed(k), deterministic_policy(model))
            # the actor that played, on labels it was not fitted on (keep: best compares these)
            visited_error = mean_absolute_error(model, visited)
            labelled.append(visited)
            everything = concatenate(labelled)
            round_losses = behaviour_clone(model, everything, ws.dagger_epochs, ws.batch_size, ws.learning_rate,
                                           seed + 1 + k)
            rounds.append({"round": k + 1, "steps": visited.steps, "clone_success_rate": visited.success_rate,
                           "visited_abs_error": visited_error, "labels": everything.steps,
                           "epoch_loss": round_losses, "mean_abs_error": mean_absolute_error(model, everything)})
            record(k + 1)
        if ws.keep == "best" and ws.dagger_iterations:
            # the last actor on new episodes too (the seeds a next round would play); they train nothing
            check = collect(ws.dagger_episodes, round_seed(ws.dagger_iterations), deterministic_policy(model))
            scores = [(r["clone_success_rate"], -r["visited_abs_error"]) for r in rounds]
            scores.append((check.success_rate, -mean_absolute_error(model, check)))
            kept = max(range(len(scores)), key=lambda stage: scores[stage])  # the earliest of equal scores
            model.actor.load_state_dict(actors[kept])
            figures["kept"] = {"stage": kept, "success_rate": scores[kept][0], "abs_error": -scores[kept][1],
                               "last_check": {"steps": check.steps, "success_rate": scores[-1][0],
                                              "abs_error": -scores[-1][1]}}
    finally:
        for env in envs:
            env.close()
    for part in labelled:
        add_to_replay(model, part)
    figures["dagger"] = rounds
    if ws.critic_steps:
        figures["critic_loss"] = pretrain_critics(model, ws.critic_steps, ws.batch_size)
    figures["wall_s"] = earlier_wall + time.perf_counter() - t0
    return figures


def train(config: TrainConfig, seed: int, out_dir: str | Path, steps: int | None = None, resume: bool = False,
          device: str = "cpu", progress: bool = True) -> TrainResult:
    """Train (or, with ``resume``, continue) the skill of ``config`` into ``out_dir`` until ``steps`` env steps
    (default ``config.total_steps``) in total."""
    out = Path(out_dir)
    total = config.total_steps if steps is None else steps
    # a zero-initialised residual starts at the script: evaluated at step 0 like a warm start
    starts_trained = config.warm_start is not None or config.init_from is not None or config.residual is not None
    if isinstance(total, bool) or not isinstance(total, int) or total < (0 if starts_trained else 1):
        raise ValueError(f"steps must be a positive integer (0 only after a warm start, init_from or a residual's zero "
                         f"start), got {total!r}")
    if device not in DEVICES:
        raise ValueError(f"device must be one of {DEVICES}, got {device!r}")
    if device == "cuda" and not torch.cuda.is_available():
        raise RunError("--device cuda: torch sees no CUDA device here")
    latest_path = out / "checkpoints" / LATEST
    warm_progress = out / WARM_START_DIR
    # a warm start stopped before the run's first checkpoint resumes from its record
    resumes_warm_start = config.warm_start is not None and (warm_progress / "state.json").exists()
    latest = None
    if resume:
        if latest_path.exists():
            latest = json.loads(latest_path.read_text())
            if latest["num_timesteps"] >= total:
                raise RunError(f"--resume: {out} is at step {latest['num_timesteps']}, not below the {total} asked "
                               "for")
        elif not resumes_warm_start:
            raise RunError(f"--resume: {out} has no checkpoint ({latest_path} is missing) and no warm start in "
                           "progress")
        else:  # refused before anything is written
            WarmStartProgress(warm_progress, config.warm_start, seed).check()
    elif latest_path.exists() or resumes_warm_start:
        # a folder whose run died before its first checkpoint (and warm-start stage) holds nothing to resume: a
        # fresh start replaces it
        raise RunError(f"{out} holds a run already; pass --resume to continue it or choose another --out")
    out.mkdir(parents=True, exist_ok=True)
    if latest is None:  # what a run that died before its first checkpoint left is not this run's
        _cut_evaluations(out / EVALUATIONS, -1)
        cut_teacher_log(out / TEACHER_LOG, -1)
        for stale in (out / "best" / "model.zip", out / "best" / "best.json"):
            stale.unlink(missing_ok=True)
    torch.set_num_threads(config.torch_threads)
    if config.algorithm in JAX_ALGORITHMS and config.torch_threads == 1:
        # XLA reads its flags when its CPU backend starts (the model's first computation, below): one thread, as
        # torch's, so that two runs side by side do not fight over the cores
        os.environ.setdefault("XLA_FLAGS", "--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1")

    run_path = out / "run.json"
    run_info = json.loads(run_path.read_text()) if resume and run_path.exists() else {
        "name": config.name, "skill": config.skill, "robot": config.robot, "seed": seed, "config": config.raw,
        "starts": []}
    if run_info["seed"] != seed:
        raise RunError(f"--resume: {out} was started with seed {run_info['seed']}, not {seed}")
    run_info["starts"].append({"time": time.time(), "device": device, "from_steps": 0 if latest is None
                               else latest["num_timesteps"], "target_steps": total,
                               "torch": torch.__version__})
    write_json_atomic(run_path, run_info)

    # the machine's version is read now, once: a version file of the registry edited while a long warm start runs
    # must not fail the run at its first evaluation (it once lost a 40-minute DAgger run)
    machine = machine_of(config)
    vec_env = build_vec_env(config)
    try:
        if latest is None:
            model = algorithm_class(config.algorithm)("MlpPolicy", vec_env, seed=seed, device=device, verbose=0,
                                                      **config.algorithm_kwargs)
            if config.init_from is not None:
                _load_init_weights(model, config.init_from)
            elif config.residual is not None:
                zero_init_actor(model, config.residual.initial_std)
            if config.warm_start is not None:
                run_info["warm_start"] = warm_start(model, config, seed, warm_progress,
                                                    report=functools.partial(print, flush=True) if progress
                                                    else None)
                write_json_atomic(run_path, run_info)
        else:
            model = algorithm_class(config.algorithm).load(out / "checkpoints" / latest["model"], env=vec_env,
                                                           device=device)
            if latest.get("replay_buffer"):
                model.load_replay_buffer(out / "checkpoints" / latest["replay_buffer"])
        model.set_logger(make_logger(out / "logs", None if latest is None else latest["num_timesteps"]))
        if latest is not None:
            _cut_evaluations(out / EVALUATIONS, latest["num_timesteps"])
            cut_teacher_log(out / TEACHER_LOG, latest["num_timesteps"])
        start_steps = model.num_timesteps
        cls = task_class(config.skill)
        curriculum = CurriculumCallback(config.schedule, cls.features, config.base_weights,
                                        config.constraint_weight, config.curriculum_update_steps,
                                        send_weights=config.teacher is None)
        teacher = None
        if config.teacher is not None:
            teacher = build_teacher_callback(config, seed, out)
            if latest is not None:
                teacher.load_state_dict(_teacher_state(out, latest))
        ev = config.evaluation
        evaluation = EvaluationCallback(out, config.skill, config.robot, config.atacom, ev.episodes, ev.seed,
                                        ev.every_steps, ev.realism, observed_weights(config),
                                        evaluate_at_start=starts_trained, observe_command=config.observe_command,
                                        machine=machine, returns=return_evaluation(config),
                                        residual_scale=residual_scale(config), ee_speed_max=config.ee_speed_max,
                                        puck_relative=config.puck_relative,
                                        brake_after_contact=config.episode.end_at_hit,
                                        ee_posture=config.ee_posture)
        checkpoint_dir = out / "checkpoints"
        checkpoint = RunCheckpointCallback(out, config.checkpoint.every_steps, config.checkpoint.replay_buffer,
                                           None if teacher is None else lambda: teacher.save_state(checkpoint_dir))
        # the teacher after the curriculum (its ranges go out with the teacher's first reset) and before the
        # checkpoint (which saves the teacher's state after the step's episode ends)
        callbacks: list[BaseCallback] = [curriculum, *([teacher] if teacher else []), evaluation, checkpoint]
        if progress:
            callbacks.append(ProgressCallback(total, curriculum, evaluation))
        t0 = time.perf_counter()
        model.learn(total_timesteps=total - start_steps, callback=CallbackList(callbacks),
                    log_interval=LOG_INTERVAL_EPISODES, reset_num_timesteps=False)
        wall = time.perf_counter() - t0
        model.dump_logs()  # a last row at the final step (SB3 dumps only every LOG_INTERVAL_EPISODES episodes)
    finally:
        vec_env.close()
    run_info["starts"][-1].update({"end_steps": model.num_timesteps, "wall_s": wall})
    write_json_atomic(run_path, run_info)
    # the run's checkpoints hold what the warm start made (a resume reads those, never the record)
    shutil.rmtree(warm_progress, ignore_errors=True)
    return TrainResult(out, start_steps, model.num_timesteps, wall, evaluation.last_result)


def _teacher_state(out: Path, latest: dict[str, Any]) -> dict[str, Any]:
    """The teacher state saved with the checkpoint ``latest`` names."""
    name = latest.get("teacher_state")
    if name is None:
        raise RunError(f"--resume: the checkpoint of {out} holds no teacher state, but the config has a teacher")
    return json.loads((out / "checkpoints" / name).read_text())


#: which model of a run folder :func:`export_run` exports
EXPORT_MODELS = ("best", "latest")


def export_run(run_dir: str | Path, out_dir: str | Path, which: str = "best") -> Path:
    """Export a run's best (or latest) policy as a weights-only skill checkpoint (``curricula.export``), with the
    run's config, seed and steps as the training record and that model's evaluation as its figures."""
    from curricula.config import config_from_mapping
    from curricula.export import export_sac_actor

    run = Path(run_dir)
    if which not in EXPORT_MODELS:
        raise ValueError(f"which must be one of {EXPORT_MODELS}, got {which!r}")
    info_path = run / "run.json"
    if not info_path.exists():
        raise RunError(f"{run} is not a training run folder (no run.json)")
    info = json.loads(info_path.read_text())
    config = config_from_mapping(info["config"], name=info.get("name", ""))
    if which == "best":
        model_path, evaluation_path = run / "best" / "model.zip", run / "best" / "best.json"
        if not model_path.exists():
            raise RunError(f"{run} has no best model yet (no evaluation has run)")
        evaluation = json.loads(evaluation_path.read_text())
    else:
        latest_path = run / "checkpoints" / LATEST
        if not latest_path.exists():
            raise RunError(f"{run} has no checkpoint")
        latest = json.loads(latest_path.read_text())
        model_path = run / "checkpoints" / latest["model"]
        evaluations = (run / "evaluations.jsonl").read_text().splitlines() if (run / "evaluations.jsonl").exists() \
            else []
        matching = [e for e in map(json.loads, evaluations) if e["num_timesteps"] == latest["num_timesteps"]]
        evaluation = matching[-1] if matching else {}
    model = algorithm_class(config.algorithm).load(model_path, device="cpu")
    training = {"run": str(run), "model": which, "steps": int(model.num_timesteps), "seed": info["seed"],
                "config_name": info.get("name"), "config": info["config"], "starts": info["starts"]}
    # a skill of the machine is named after its state (counter-attack trained in its task plays counter_attack)
    skill = config.machine_state or config.skill
    return export_sac_actor(model, out_dir, skill, config.robot, config.atacom, training, evaluation,
                            observed_coefficients(config), config.observe_command, residual_scale(config),
                            config.ee_speed_max, config.puck_relative, ee_posture=config.ee_posture)
