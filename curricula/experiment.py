"""Comparisons of arms from one command: ``airhockey experiment FILE [--ray ADDRESS] [--jobs 2] [--steps N]``.

An experiment file (YAML; relative paths resolve from its folder) names a base training config and either arms or
teachers::

    config: ../configs/scratch/defend.yaml  # the base training config
    steps: 600000                           # env steps of every run (equal budget)
    seeds: [0, 1, 2]
    out: ../../runs/defend-schedule         # the experiment's folder (run folders; outside git)
    changes: {}                             # optional: merged into the base config of every arm first
    control: flat                           # optional: the arm the others are compared with (default: the first)
    arms:                                   # each: a label and the changes that make its training config
      - {label: flat, changes: {}}
      - {label: reverse, changes: {schedule: schedules/defend-reverse-600k.yaml}}

``changes`` merge into the config one level deep: each key replaces the base's value, except that a mapping given
for a key whose base value is a mapping replaces that mapping's keys one by one (``env: {realism: noisy}`` keeps the
other env keys; ``teacher: {name: random}`` the other teacher keys; anything deeper, e.g. ``teacher.kwargs``, is
replaced whole). ``null`` sets a key to null (``init_from: null``: from scratch). A ``schedule`` path is read and
inlined, an ``init_from`` path made absolute, both from the experiment file's folder. ``skill`` and
``total_steps`` cannot change (one skill per experiment; ``steps`` is the budget).

The teacher form (issue 14's, kept): ``teachers:`` in place of ``arms:``, each entry ``{name, kwargs, label,
assign, smoothing}`` (label: default name), is the arm ``{label, changes: {teacher: {kwargs: {}, ...entry}}}``:
it replaces the base config's teacher name and kwargs (and assign / smoothing when given). The base config (after
``changes``) must then have a teacher section.

Every (arm, seed) is one ``airhockey train`` subprocess (``python -m curricula.cli train``) on the config
``OUT/LABEL.yaml`` written from the base one, into ``OUT/LABEL/s<SEED>`` (its output in ``OUT/LABEL/s<SEED>.log``);
``jobs`` of them at a time, each with one torch thread. It is resumable: a run whose checkpoint has reached the
steps is skipped, one with an earlier checkpoint continues with ``--resume``, others start fresh. With
``ray_address`` every run is a Ray task of one CPU on that cluster (``pip install 'airhockey[ray]'``); the
experiment's folder must then be on a filesystem every node shares.

Afterwards (:func:`write_report`, or ``--report-only`` without training) the results JSON
``results/<experiment name>.json`` beside the experiment file holds per arm and seed the evaluation steps and
success rates, the sha256 of the arm's written config, each run's wall time, and the statistics of
:mod:`curricula.experiment_stats` (final success with its Wilson interval, area under the success curve, the
differences to the control with bootstrap intervals, a verdict per arm). :func:`report_from_results` rebuilds
from that JSON alone the experiment folder's ``results.md`` and ``success.png``; teacher arms add
``evaluation.png`` (the seed's Fig. 6.3: return, success and the target feature on the evaluation coefficients)
and ``choices.png`` (the coefficients and arm pulls over time), drawn from the run folders.
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import datetime
import hashlib
import json
import math
import os
import socket
import subprocess
import sys
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from arena.yaml_files import read_yaml
from curricula.config import ConfigError, TrainConfig, config_from_mapping, load_config
from curricula.experiment_stats import (
    DEFAULT_BOOTSTRAP_SEED,
    DEFAULT_RESAMPLES,
    RunCurve,
    StatisticsError,
    compute_statistics,
    read_run_curve,
)

#: local runs at a time (the lab's machine has two cores)
DEFAULT_JOBS = 2
#: how long a Ray address may take to accept a connection before the experiment gives up
RAY_CONNECT_TIMEOUT_S = 5.0
#: the keys of an experiment file (one of teachers / arms), of one teacher entry and of one arm
_REQUIRED_KEYS = ("config", "steps", "seeds", "out")
_KEYS = (*_REQUIRED_KEYS, "changes", "control", "arms", "teachers")
_TEACHER_KEYS = ("name", "kwargs", "label", "assign", "smoothing")
_ARM_KEYS = ("label", "changes")
#: config keys an arm cannot change: one skill per experiment, and ``steps`` is every run's budget
_FIXED_CONFIG_KEYS = ("skill", "total_steps")
#: a run's status before the experiment runs it
FINISHED, RESUME, FRESH = "finished", "resume", "fresh"
#: the report's files in the experiment folder
EVALUATION_FIGURE, CHOICES_FIGURE, RESULTS_TABLE, SUCCESS_FIGURE = ("evaluation.png", "choices.png", "results.md",
                                                                    "success.png")
#: the results JSON's folder, beside the experiment file
RESULTS_DIR = "results"
#: where a run's wall time comes from (recorded in the results JSON)
WALL_SOURCE = ("run.json: the sum of starts[].wall_s, each start's model.learn time (its evaluations included); a "
               "start without one (killed, or still running) is not counted and marks the run wall_complete false")


class ExperimentError(ValueError):
    """An experiment file or folder that cannot be used (the message names the key or the run)."""


@dataclass(frozen=True)
class Arm:
    """One arm of the comparison: its label (the run group) and the changes merged into the base config (paths
    already resolved, a schedule path inlined); ``given``: the changes as the file wrote them."""

    label: str
    changes: dict[str, Any]
    given: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class Experiment:
    """A validated experiment file."""

    path: Path
    base: TrainConfig
    steps: int
    seeds: tuple[int, ...]
    out: Path
    arms: tuple[Arm, ...]
    control: str
    #: the file's top-level ``changes`` (resolved), merged before each arm's
    common_changes: dict[str, Any] = field(default_factory=dict)
    #: each arm's validated training config
    arm_configs: dict[str, TrainConfig] = field(default_factory=dict)

    @property
    def name(self) -> str:
        """The experiment's name: its file's stem (the results JSON is ``results/<name>.json``)."""
        return self.path.stem

    @property
    def teachers(self) -> tuple[Arm, ...]:
        """The arms (the name of the teacher-only form, where each arm is one teacher)."""
        return self.arms

    @property
    def results_path(self) -> Path:
        """The results JSON: ``results/<name>.json`` beside the experiment file (in the repository)."""
        return self.path.parent / RESULTS_DIR / f"{self.name}.json"

    def run_config(self, arm: Arm) -> dict[str, Any]:
        """The training config (YAML mapping) of ``arm``'s runs: the base one (its schedule inlined, its
        ``init_from`` absolute), the file's ``changes`` and then the arm's merged in, ``total_steps`` the
        experiment's steps."""
        raw = dict(self.base.raw)
        if self.base.init_from is not None:
            raw["init_from"] = str(self.base.init_from)
        raw = merge_changes(merge_changes(raw, self.common_changes), arm.changes)
        raw["total_steps"] = self.steps
        return raw

    def run_config_text(self, arm: Arm) -> str:
        """The YAML text of ``arm``'s config, as written to ``OUT/LABEL.yaml`` (its sha256 is in the results)."""
        return yaml.safe_dump(self.run_config(arm), sort_keys=False)

    @property
    def steps_after_last_evaluation(self) -> int:
        """Env steps the runs train after their last evaluation (the arms' ``evaluation.every_steps``; the largest
        over the arms): a slice that ends between two evaluations adds no point to the comparison, whose last
        step is the last evaluation every run has; 0 when ``steps`` is a multiple of the interval."""
        configs = self.arm_configs.values() or [self.base]
        return max(self.steps % config.evaluation.every_steps for config in configs)


def merge_changes(base: Mapping[str, Any], changes: Mapping[str, Any]) -> dict[str, Any]:
    """``base`` with ``changes`` merged one level deep: each key of ``changes`` replaces the base's value, but a
    mapping for a key whose base value is a mapping replaces that mapping's keys one by one."""
    merged = dict(base)
    for key, value in changes.items():
        if isinstance(value, Mapping) and isinstance(merged.get(key), Mapping):
            merged[key] = {**merged[key], **value}
        else:
            merged[key] = value
    return merged


@dataclass(frozen=True)
class RunSpec:
    """One (arm, seed) run of an experiment."""

    label: str
    seed: int
    config_path: Path
    out_dir: Path

    @property
    def log_path(self) -> Path:
        return self.out_dir.with_name(self.out_dir.name + ".log")


def load_experiment(path: str | Path, steps: int | None = None) -> Experiment:
    """Read and validate an experiment file (``steps`` replaces its steps); every arm's training config is
    validated too, so that a bad entry fails before any run starts."""
    path = Path(path)
    raw = read_yaml(path, "experiment", ExperimentError)
    if not isinstance(raw, Mapping):
        raise ExperimentError(f"an experiment must be a mapping, got {type(raw).__name__}")
    unknown = sorted(set(raw) - set(_KEYS))
    if unknown:
        raise ExperimentError(f"unknown experiment key {unknown[0]!r}; valid: {', '.join(_KEYS)}")
    missing = [k for k in _REQUIRED_KEYS if k not in raw]
    if missing:
        raise ExperimentError(f"experiment key {missing[0]!r} is required")
    if ("arms" in raw) == ("teachers" in raw):
        raise ExperimentError("an experiment needs exactly one of the keys 'arms' and 'teachers'")
    base_dir = path.parent
    try:
        base = load_config((base_dir / str(raw["config"])).resolve())
    except ConfigError as exc:
        raise ExperimentError(f"config: {exc}") from None
    total = raw["steps"] if steps is None else steps
    if isinstance(total, bool) or not isinstance(total, int) or total < 1:
        raise ExperimentError(f"steps must be a positive integer, got {total!r}")
    seeds = raw["seeds"]
    if not isinstance(seeds, list) or not seeds or not all(
            isinstance(s, int) and not isinstance(s, bool) and s >= 0 for s in seeds) or len(set(seeds)) != len(seeds):
        raise ExperimentError(f"seeds must be a non-empty list of distinct integers >= 0, got {seeds!r}")
    if not isinstance(raw["out"], str) or not raw["out"]:
        raise ExperimentError(f"out must be a folder path, got {raw['out']!r}")
    common = _resolved_changes("changes", raw.get("changes") or {}, base_dir)
    if "teachers" in raw:
        section = "teachers"
        merged_teacher = merge_changes(base.raw, common).get("teacher")
        if merged_teacher is None:
            raise ExperimentError(f"config: {raw['config']} has no teacher section (its features and target are the "
                                  "experiment's; give one in the experiment's changes)")
        teachers = raw["teachers"]
        if not isinstance(teachers, list) or not teachers:
            raise ExperimentError("teachers must be a non-empty list of {name: ..., kwargs: {...}} entries")
        arms = tuple(_teacher_arm(k, t) for k, t in enumerate(teachers))
    else:
        section = "arms"
        entries = raw["arms"]
        if not isinstance(entries, list) or not entries:
            raise ExperimentError("arms must be a non-empty list of {label: ..., changes: {...}} entries")
        arms = tuple(_arm(k, entry, base_dir) for k, entry in enumerate(entries))
    labels = [arm.label for arm in arms]
    if len(set(labels)) != len(labels):
        raise ExperimentError(f"{section}: labels must be distinct (give a label to repeated names), got {labels}")
    control = raw.get("control", labels[0])
    if control not in labels:
        raise ExperimentError(f"control must be the label of one of the {section} {labels}, got {control!r}")
    experiment = Experiment(path, base, total, tuple(seeds), (base_dir / raw["out"]).resolve(), arms, control,
                            common)
    for arm in arms:
        try:
            experiment.arm_configs[arm.label] = config_from_mapping(experiment.run_config(arm), name=arm.label)
        except ConfigError as exc:
            raise ExperimentError(f"{section}: {arm.label}: {exc}") from None
    return experiment


def _resolved_changes(where: str, value: Any, base_dir: Path) -> dict[str, Any]:
    """Validated ``changes`` with their paths resolved from ``base_dir``: ``init_from`` absolute, a ``schedule``
    path read and inlined (so the written run config stands alone, as the base config's inlined schedule does)."""
    if not isinstance(value, Mapping):
        raise ExperimentError(f"{where} must be a mapping of training config keys, got {value!r}")
    fixed = sorted(set(value) & set(_FIXED_CONFIG_KEYS))
    if fixed:
        raise ExperimentError(f"{where}.{fixed[0]} cannot change (one skill per experiment; the experiment's steps "
                              "are every run's total_steps)")
    changes = dict(value)
    if isinstance(changes.get("init_from"), str):
        changes["init_from"] = str((base_dir / changes["init_from"]).resolve())
    if isinstance(changes.get("schedule"), str):
        changes["schedule"] = read_yaml((base_dir / changes["schedule"]).resolve(), "schedule", ExperimentError)
    return changes


def _label(where: str, label: Any) -> str:
    if not isinstance(label, str) or not label or not all(c.isalnum() or c in "-_" for c in label):
        raise ExperimentError(f"{where}.label must be letters, digits, '-' and '_', got {label!r}")
    return label


def _teacher_arm(index: int, value: Any) -> Arm:
    if not isinstance(value, Mapping) or "name" not in value:
        raise ExperimentError(f"teachers[{index}] must be a mapping with a name, got {value!r}")
    unknown = sorted(set(value) - set(_TEACHER_KEYS))
    if unknown:
        raise ExperimentError(f"unknown key teachers[{index}].{unknown[0]}; valid: {', '.join(_TEACHER_KEYS)}")
    label = _label(f"teachers[{index}]", value.get("label", value["name"]))
    # kwargs default to none: the base teacher's kwargs belong to the base teacher
    teacher = {"kwargs": {}, **{k: v for k, v in value.items() if k != "label"}}
    return Arm(label, {"teacher": teacher}, {"teacher": teacher})


def _arm(index: int, value: Any, base_dir: Path) -> Arm:
    if not isinstance(value, Mapping) or "label" not in value:
        raise ExperimentError(f"arms[{index}] must be a mapping with a label, got {value!r}")
    unknown = sorted(set(value) - set(_ARM_KEYS))
    if unknown:
        raise ExperimentError(f"unknown key arms[{index}].{unknown[0]}; valid: {', '.join(_ARM_KEYS)}")
    label = _label(f"arms[{index}]", value["label"])
    given = value.get("changes") or {}
    return Arm(label, _resolved_changes(f"arms[{index}].changes", given, base_dir),
               dict(given) if isinstance(given, Mapping) else {})


def plan_runs(experiment: Experiment) -> list[tuple[RunSpec, str]]:
    """Every (arm, seed) run with its status (:data:`FINISHED`, :data:`RESUME` or :data:`FRESH`), arms in the
    file's order, seeds inside."""
    planned = []
    for arm in experiment.arms:
        for seed in experiment.seeds:
            spec = RunSpec(arm.label, seed, experiment.out / f"{arm.label}.yaml",
                           experiment.out / arm.label / f"s{seed}")
            planned.append((spec, _status(spec.out_dir, experiment.steps)))
    return planned


def _status(run_dir: Path, steps: int) -> str:
    latest = run_dir / "checkpoints" / "latest.json"
    if not latest.exists():
        return FRESH
    return FINISHED if json.loads(latest.read_text())["num_timesteps"] >= steps else RESUME


def train_command(spec: RunSpec, skill: str, steps: int, resume: bool) -> list[str]:
    """The ``airhockey train`` command line of one run (through this interpreter)."""
    argv = [sys.executable, "-m", "curricula.cli", "train", skill, "--config", str(spec.config_path), "--seed",
            str(spec.seed), "--out", str(spec.out_dir), "--steps", str(steps), "--no-progress"]
    return [*argv, "--resume"] if resume else argv


def run_command(argv: list[str], log_path: str) -> int:
    """Run one training command with one thread per numeric library, its output appended to ``log_path``;
    returns its exit status (top-level: Ray ships it to the workers)."""
    env = {**os.environ, "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}
    Path(log_path).parent.mkdir(parents=True, exist_ok=True)
    with open(log_path, "a") as log:
        return subprocess.run(argv, stdout=log, stderr=subprocess.STDOUT, env=env, check=False).returncode


@dataclass(frozen=True)
class ScaleEstimate:
    """How long the whole experiment takes at the measured per-run speed: ``runs`` runs of ``steps`` env steps,
    one run per core on ``cores`` cores (``ceil(runs / cores)`` rounds of ``steps / steps_per_s`` seconds each).
    ``measured_runs``: the runs whose speed was measured (every start with a recorded wall time)."""

    measured_runs: int
    steps_per_s: float
    runs: int
    steps: int
    cores: int

    @property
    def run_s(self) -> float:
        """Seconds of one run at the measured speed."""
        return self.steps / self.steps_per_s

    @property
    def total_s(self) -> float:
        """Seconds of the whole experiment on :attr:`cores` cores."""
        return math.ceil(self.runs / self.cores) * self.run_s


def scale_estimate(results: Mapping[str, Any], cores: int) -> ScaleEstimate | None:
    """The :class:`ScaleEstimate` of a results mapping (:func:`collect_results`) on ``cores`` cores, from the env
    steps per second of wall time over its runs with a complete wall record; None when no run has one."""
    if isinstance(cores, bool) or not isinstance(cores, int) or cores < 1:
        raise ExperimentError(f"cores must be a positive integer, got {cores!r}")
    measured = [run for arm in results["arms"] for run in arm["runs"]
                if run["wall_complete"] and run["wall_s"] > 0 and run["trained_steps"] > 0]
    if not measured:
        return None
    speed = sum(run["trained_steps"] for run in measured) / sum(run["wall_s"] for run in measured)
    runs = len(results["arms"]) * len(results["seeds"])
    return ScaleEstimate(len(measured), speed, runs, int(results["steps"]), cores)


def format_duration(seconds: float) -> str:
    """``seconds`` as hours and minutes (``3 h 05 min``), or minutes and seconds under an hour."""
    seconds = max(0.0, float(seconds))
    if seconds >= 3600:
        hours, minutes = divmod(round(seconds / 60), 60)
        return f"{hours} h {minutes:02d} min"
    minutes, secs = divmod(round(seconds), 60)
    return f"{minutes} min {secs:02d} s"


def describe_scale(estimate: ScaleEstimate | None) -> str:
    """One line of the measured per-run speed and the whole experiment's duration on the estimate's cores."""
    if estimate is None:
        return "scale: no run has a recorded wall time yet (run.json starts[].wall_s)"
    return (f"scale: {estimate.steps_per_s:.0f} env steps/s per run (over {estimate.measured_runs} runs); "
            f"{estimate.runs} runs of {estimate.steps} steps take {format_duration(estimate.total_s)} on "
            f"{estimate.cores} cores ({format_duration(estimate.run_s)} a run, one run per core)")


@dataclass(frozen=True)
class ExperimentResult:
    """What :func:`run_experiment` did: the runs skipped, started and failed (their logs), the report's files,
    the wall time of the whole call and the scale estimate."""

    skipped: list[RunSpec]
    ran: list[RunSpec]
    failed: list[RunSpec]
    report: list[Path]
    elapsed_s: float = 0.0
    scale: ScaleEstimate | None = None


def write_run_configs(experiment: Experiment) -> None:
    """Write every arm's training config to ``OUT/LABEL.yaml``."""
    experiment.out.mkdir(parents=True, exist_ok=True)
    for arm in experiment.arms:
        (experiment.out / f"{arm.label}.yaml").write_text(experiment.run_config_text(arm))


def run_experiment(experiment: Experiment, jobs: int = DEFAULT_JOBS, ray_address: str | None = None,
                   echo: Callable[[str], None] = print, cores_estimate: int | None = None) -> ExperimentResult:
    """Run the experiment's unfinished runs (local subprocesses, ``jobs`` at a time, or Ray tasks), then write
    its report; ``echo`` gets one line per run started and finished, then how long the whole call took and how
    long the experiment takes on ``cores_estimate`` cores (default: this machine's) at the measured speed."""
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise ExperimentError(f"jobs must be a positive integer, got {jobs!r}")
    cores = estimate_cores(cores_estimate)  # checked before any run starts
    started = time.perf_counter()
    write_run_configs(experiment)
    planned = plan_runs(experiment)
    skipped = [spec for spec, status in planned if status == FINISHED]
    todo = [(spec, status == RESUME) for spec, status in planned if status != FINISHED]
    commands = {spec: train_command(spec, experiment.base.skill, experiment.steps, resume) for spec, resume in todo}
    gap = experiment.steps_after_last_evaluation
    if gap and todo:
        echo(f"note: {experiment.steps} steps end {gap} steps after the runs' last evaluation; the comparison ends "
             f"at the evaluation at {experiment.steps - gap}")
    for spec, resume in todo:
        echo(f"{'resume' if resume else 'start'} {spec.label} seed {spec.seed} -> {spec.out_dir}")
    statuses = _run_on_ray(commands, ray_address) if ray_address is not None else _run_local(commands, jobs, echo)
    failed = [spec for spec, code in statuses.items() if code != 0]
    for spec in failed:
        echo(f"failed: {spec.label} seed {spec.seed} (exit {statuses[spec]}); its output: {spec.log_path}")
    report, estimate = report_with_scale(experiment, cores)
    elapsed = time.perf_counter() - started
    echo(f"the experiment took {format_duration(elapsed)} ({len(todo)} runs trained, {len(skipped)} already "
         "finished)")
    echo(describe_scale(estimate))
    return ExperimentResult(skipped, [spec for spec, _ in todo], failed, report, elapsed, estimate)


def _run_local(commands: dict[RunSpec, list[str]], jobs: int, echo: Callable[[str], None]) -> dict[RunSpec, int]:
    statuses: dict[RunSpec, int] = {}
    with cf.ThreadPoolExecutor(max_workers=jobs) as pool:
        futures = {pool.submit(run_command, argv, str(spec.log_path)): spec for spec, argv in commands.items()}
        for future in cf.as_completed(futures):
            spec = futures[future]
            statuses[spec] = future.result()
            echo(f"done {spec.label} seed {spec.seed} (exit {statuses[spec]})")
    return statuses


def _check_listening(address: str) -> None:
    """Fail at once when nothing listens at a ``host:port`` or ``ray://host:port`` address (Ray itself waits for
    minutes); 'auto', 'local' and other forms are left to Ray."""
    host, sep, port = address.removeprefix("ray://").rpartition(":")
    if not sep or not host or not port.isdigit():
        return
    try:
        socket.create_connection((host, int(port)), timeout=RAY_CONNECT_TIMEOUT_S).close()
    except OSError as exc:
        raise ExperimentError(f"cannot connect to Ray at {address!r}: {exc.strerror or exc}") from None


def _run_on_ray(commands: dict[RunSpec, list[str]], address: str) -> dict[RunSpec, int]:
    """Each run as a Ray task of one CPU on the cluster at ``address`` ('auto', 'local' or 'ray://host:port')."""
    try:
        import ray
    except ImportError:
        raise ExperimentError("--ray needs the 'ray' package: pip install 'airhockey[ray]'") from None
    started_here = not ray.is_initialized()
    if started_here:
        _check_listening(address)
        try:
            ray.init(address=address, include_dashboard=False, log_to_driver=False)
        except Exception as exc:  # a wrong address or an unreachable cluster: one clear line
            raise ExperimentError(f"cannot connect to Ray at {address!r}: {str(exc).splitlines()[0]}") from None
    try:
        remote = ray.remote(num_cpus=1)(run_command)
        pending = {remote.remote(argv, str(spec.log_path)): spec for spec, argv in commands.items()}
        statuses: dict[RunSpec, int] = {}
        while pending:
            done, _ = ray.wait(list(pending), num_returns=1)
            for ref in done:
                spec = pending.pop(ref)
                try:
                    statuses[spec] = int(ray.get(ref))
                except Exception:  # the task itself died (a lost node): the run failed; a rerun resumes it
                    statuses[spec] = -1
        return statuses
    finally:
        if started_here:
            ray.shutdown()


# ------------------------------------------------------------------------------------------------ results
def _run_wall(run_dir: Path) -> tuple[float, int, bool]:
    """(wall seconds, env steps trained in them, whether every start has a wall time) from ``run.json``."""
    path = run_dir / "run.json"
    if not path.exists():
        return 0.0, 0, False
    starts = json.loads(path.read_text()).get("starts", [])
    timed = [s for s in starts if "wall_s" in s and "end_steps" in s]
    return (float(sum(s["wall_s"] for s in timed)), int(sum(s["end_steps"] - s["from_steps"] for s in timed)),
            bool(starts) and len(timed) == len(starts))


def _display_path(path: Path) -> str:
    """``path`` relative to the working directory where it lies below it (the command as one types it)."""
    with contextlib.suppress(ValueError):
        return str(path.resolve().relative_to(Path.cwd().resolve()))
    return str(path)


def collect_results(experiment: Experiment, resamples: int = DEFAULT_RESAMPLES,
                    bootstrap_seed: int = DEFAULT_BOOTSTRAP_SEED) -> dict[str, Any]:
    """The results mapping of the experiment's run folders as they stand (the results JSON): per arm its changes,
    the sha256 of its written config and per seed with an evaluation the steps, success rates, episodes, wall
    time and steps trained; then the statistics (None, with ``statistics_note`` saying why, before every arm
    can be compared)."""
    arms = []
    curves: dict[str, list[RunCurve]] = {}
    for arm in experiment.arms:
        runs = []
        curves[arm.label] = []
        for seed in experiment.seeds:
            run_dir = experiment.out / arm.label / f"s{seed}"
            curve = read_run_curve(run_dir, seed)
            if curve is None:
                continue
            curves[arm.label].append(curve)
            wall_s, trained, complete = _run_wall(run_dir)
            runs.append({"seed": seed, "steps": list(curve.steps), "success": list(curve.success),
                         "episodes": list(curve.episodes), "wall_s": round(wall_s, 1), "trained_steps": trained,
                         "wall_complete": complete})
        sha = hashlib.sha256(experiment.run_config_text(arm).encode()).hexdigest()
        arms.append({"label": arm.label, "changes": arm.given, "config_sha256": sha, "runs": runs})
    statistics, note = None, None
    try:
        statistics = compute_statistics(curves, experiment.control, resamples, bootstrap_seed).to_dict()
    except StatisticsError as exc:
        note = str(exc)
    return {"experiment": experiment.name, "file": _display_path(experiment.path),
            "command": f"airhockey experiment {_display_path(experiment.path)} --steps {experiment.steps}",
            "skill": experiment.base.skill, "steps": experiment.steps, "seeds": list(experiment.seeds),
            "out": _display_path(experiment.out), "control": experiment.control,
            "generated": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
            "wall_source": WALL_SOURCE, "arms": arms, "statistics": statistics, "statistics_note": note}


def _interval(difference: Mapping[str, Any] | None) -> str:
    if difference is None:
        return "–"
    return f"{difference['value']:+.3f} [{difference['low']:+.3f}, {difference['high']:+.3f}]"


def results_markdown(results: Mapping[str, Any]) -> str:
    """The markdown of a results mapping (:func:`collect_results`, or the JSON read back): the command, the table
    of each arm's final success, area, differences to the control and verdicts, and one row per run."""
    lines = [f"# {results['experiment']}: {results['skill']}, {results['steps']} steps per run, seeds "
             f"{results['seeds']}", "", f"`{results['command']}` (run folders: `{results['out']}`)", ""]
    statistics = results["statistics"]
    if statistics is None:
        lines += [f"No comparison yet: {results['statistics_note']}.", ""]
    else:
        steps = statistics["common_steps"]
        lines += [f"Control: `{statistics['control']}`. Every run's evaluations at the {len(steps)} steps all runs "
                  f"have ({steps[0]}–{steps[-1]}); final success at {statistics['final_step']} (seeds' episodes "
                  f"pooled, 95 % Wilson interval); area: mean success over those steps (trapezoid / span); "
                  f"differences: arm − control, means over seeds, 95 % bootstrap interval over seeds "
                  f"({statistics['resamples']} resamples, seed {statistics['bootstrap_seed']}).", "",
                  "| arm | seeds | final success [95 % CI] | area | Δ final [95 % CI] | Δ area [95 % CI] | verdict "
                  "(final / area) |", "|---|---|---|---|---|---|---|"]
        for arm in statistics["arms"]:
            low, high = arm["final_ci95"]
            lines.append(f"| {arm['label']} | {len(arm['seeds'])} | {arm['final_success']:.3f} [{low:.3f}, "
                         f"{high:.3f}] ({arm['final_successes']}/{arm['final_episodes']}) | {arm['area']:.3f} | "
                         f"{_interval(arm['final_difference'])} | {_interval(arm['area_difference'])} | "
                         f"{arm['verdict']} / {arm['area_verdict']} |")
        if statistics["pending"]:
            lines += ["", f"Pending (no evaluation yet): {', '.join(statistics['pending'])}."]
        lines.append("")
    lines += ["| arm | seed | last evaluation | success there | env steps trained | wall time |",
              "|---|---|---|---|---|---|"]
    for arm in results["arms"]:
        for run in arm["runs"]:
            wall = format_duration(run["wall_s"]) + ("" if run["wall_complete"] else " (incomplete)")
            lines.append(f"| {arm['label']} | {run['seed']} | {run['steps'][-1]} | {run['success'][-1]:.3f} | "
                         f"{run['trained_steps']} | {wall} |")
    lines += ["", f"Wall time: {results['wall_source']}."]
    return "\n".join(lines) + "\n"


def report_from_results(results: Mapping[str, Any], out_dir: str | Path) -> list[Path]:
    """Rebuild ``results.md`` and ``success.png`` in ``out_dir`` from a results mapping alone (the JSON read back:
    ``json.loads(path.read_text())``); the figure only once every arm can be compared."""
    from curricula.plot import plot_arm_comparison

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    table = out_dir / RESULTS_TABLE
    table.write_text(results_markdown(results))
    written = [table]
    statistics = results["statistics"]
    if statistics is not None:
        curves = {arm["label"]: [(run["steps"], run["success"]) for run in arm["runs"]] for arm in results["arms"]}
        differences = {arm["label"]: (arm["final_difference"], arm["area_difference"]) for arm in statistics["arms"]
                       if arm["final_difference"] is not None}
        written.append(plot_arm_comparison(
            curves, out_dir / SUCCESS_FIGURE, differences, statistics["control"], statistics["final_step"],
            title=f"{results['experiment']}: {results['skill']}, {len(results['seeds'])} seeds, control "
                  f"{statistics['control']}"))
    return written


def write_results(experiment: Experiment) -> tuple[Path, dict[str, Any]]:
    """Write the results JSON (:attr:`Experiment.results_path`); returns its path and the mapping."""
    results = collect_results(experiment)
    path = experiment.results_path
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(results, indent=1) + "\n")
    return path, results


def estimate_cores(cores_estimate: int | None) -> int:
    """The cores of the scale estimate: ``cores_estimate``, by default this machine's count."""
    cores = cores_estimate if cores_estimate is not None else os.cpu_count() or 1
    if isinstance(cores, bool) or not isinstance(cores, int) or cores < 1:
        raise ExperimentError(f"cores_estimate must be a positive integer, got {cores!r}")
    return cores


def report_with_scale(experiment: Experiment, cores_estimate: int | None = None) -> tuple[list[Path],
                                                                                       ScaleEstimate | None]:
    """:func:`write_report`, and the :class:`ScaleEstimate` on ``cores_estimate`` cores (default: this machine's)
    from the same results (the run folders are read once)."""
    cores = estimate_cores(cores_estimate)
    written, results = _write_report(experiment)
    return written, scale_estimate(results, cores)


def write_report(experiment: Experiment) -> list[Path]:
    """Write the results JSON, and from it the table and the success figure in the experiment folder; teacher arms
    add the teachers' figures of the runs that have evaluations (or teacher records) so far."""
    return _write_report(experiment)[0]


def _write_report(experiment: Experiment) -> tuple[list[Path], dict[str, Any]]:
    from curricula.plot import PlotError, plot_teacher_choices, plot_teacher_comparison

    path, results = write_results(experiment)
    written = [path, *report_from_results(results, experiment.out)]
    teacher_arms = [arm for arm in experiment.arms if experiment.arm_configs[arm.label].teacher is not None]
    groups = {}
    for arm in teacher_arms:
        runs = [experiment.out / arm.label / f"s{seed}" for seed in experiment.seeds]
        runs = [r for r in runs if (r / "logs" / "progress.csv").exists()]
        if runs:
            groups[arm.label] = runs
    if not teacher_arms:
        return written, results
    weights = experiment.arm_configs[teacher_arms[0].label].teacher.target
    target = max(weights, key=weights.__getitem__)  # the target's main feature (the hit task's goal)
    with contextlib.suppress(PlotError):  # no evaluation yet: the table says so
        written.append(plot_teacher_comparison(groups, experiment.out / EVALUATION_FIGURE, target,
                                               title=f"{experiment.name}: evaluation coefficients"))
    with contextlib.suppress(PlotError):  # no teacher records yet
        written.append(plot_teacher_choices(groups, experiment.out / CHOICES_FIGURE))
    return written, results
