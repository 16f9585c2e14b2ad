"""Teacher comparisons from one command: ``airhockey experiment FILE [--ray ADDRESS] [--jobs 2] [--steps N]``.

An experiment file (YAML; relative paths resolve from its folder)::

    config: ../configs/hit_teacher.yaml     # the base training config; it must have a teacher section
    steps: 300000                           # env steps of every run (equal budget)
    seeds: [0, 1, 2]
    out: ../../runs/hit-teachers            # the experiment's folder
    teachers:                               # each replaces the base config's teacher name and kwargs
      - {name: none}
      - {name: lp_ucb, kwargs: {absolute: true}, label: lp_ucb_abs}   # label: the run group (default: name)
      - {name: lp_ucb, smoothing: {episodes: 10}, label: lp_ucb_smooth}  # assign / smoothing may be set too

Every (teacher, seed) is one ``airhockey train`` subprocess (``python -m curricula.cli train``) on the config
``OUT/LABEL.yaml`` written from the base one, into ``OUT/LABEL/s<SEED>`` (its output in ``OUT/LABEL/s<SEED>.log``);
``jobs`` of them at a time, each with one torch thread. It is resumable: a run whose checkpoint has reached the
steps is skipped, one with an earlier checkpoint continues with ``--resume``, others start fresh. With
``ray_address`` every run is a Ray task of one CPU on that cluster (``pip install 'airhockey[ray]'``); the
experiment's folder must then be on a filesystem every node shares.

Afterwards (:func:`write_report`) the folder holds ``evaluation.png`` (the seed's Fig. 6.3: return, success and the
target feature on the evaluation coefficients, mean and band over seeds), ``choices.png`` (the coefficients and
arm pulls over time) and ``results.md`` (final success per teacher with 95 % Wilson intervals over the seeds'
pooled last evaluations).
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import json
import os
import socket
import subprocess
import sys
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from arena.tasks.evaluation import wilson_interval
from arena.yaml_files import read_yaml
from curricula.config import ConfigError, TrainConfig, config_from_mapping, load_config

#: local runs at a time (the lab's machine has two cores)
DEFAULT_JOBS = 2
#: how long a Ray address may take to accept a connection before the experiment gives up
RAY_CONNECT_TIMEOUT_S = 5.0
#: the keys of an experiment file and of one teacher entry
_KEYS = ("config", "steps", "seeds", "out", "teachers")
_TEACHER_KEYS = ("name", "kwargs", "label", "assign", "smoothing")
#: a run's status before the experiment runs it
FINISHED, RESUME, FRESH = "finished", "resume", "fresh"
#: the report's files in the experiment folder
EVALUATION_FIGURE, CHOICES_FIGURE, RESULTS_TABLE = "evaluation.png", "choices.png", "results.md"


class ExperimentError(ValueError):
    """An experiment file or folder that cannot be used (the message names the key or the run)."""


@dataclass(frozen=True)
class TeacherEntry:
    """One teacher of the comparison: the base config's teacher section with these keys replaced."""

    label: str
    changes: dict[str, Any]


@dataclass(frozen=True)
class Experiment:
    """A validated experiment file."""

    path: Path
    base: TrainConfig
    steps: int
    seeds: tuple[int, ...]
    out: Path
    teachers: tuple[TeacherEntry, ...]

    def run_config(self, entry: TeacherEntry) -> dict[str, Any]:
        """The training config (YAML mapping) of ``entry``'s runs: the base one, its schedule inlined, its
        ``init_from`` absolute, its teacher section changed."""
        raw = dict(self.base.raw)
        if self.base.init_from is not None:
            raw["init_from"] = str(self.base.init_from)
        teacher = {k: v for k, v in dict(raw["teacher"]).items() if k not in ("kwargs",)}
        raw["teacher"] = {**teacher, **entry.changes}
        raw["total_steps"] = self.steps
        return raw

    @property
    def steps_after_last_evaluation(self) -> int:
        """Env steps the runs train after their last evaluation (the base config's ``every_steps``): a run stopped
        between two evaluations reports the earlier one in the results table, so a slice that ends there adds no
        point; 0 when ``steps`` is a multiple of the interval."""
        return self.steps % self.base.evaluation.every_steps


@dataclass(frozen=True)
class RunSpec:
    """One (teacher, seed) run of an experiment."""

    label: str
    seed: int
    config_path: Path
    out_dir: Path

    @property
    def log_path(self) -> Path:
        return self.out_dir.with_name(self.out_dir.name + ".log")


def load_experiment(path: str | Path, steps: int | None = None) -> Experiment:
    """Read and validate an experiment file (``steps`` replaces its steps); every teacher's training config is
    validated too, so that a bad entry fails before any run starts."""
    path = Path(path)
    raw = read_yaml(path, "experiment", ExperimentError)
    if not isinstance(raw, Mapping):
        raise ExperimentError(f"an experiment must be a mapping, got {type(raw).__name__}")
    unknown = sorted(set(raw) - set(_KEYS))
    if unknown:
        raise ExperimentError(f"unknown experiment key {unknown[0]!r}; valid: {', '.join(_KEYS)}")
    missing = [k for k in _KEYS if k not in raw]
    if missing:
        raise ExperimentError(f"experiment key {missing[0]!r} is required")
    base_dir = path.parent
    try:
        base = load_config((base_dir / str(raw["config"])).resolve())
    except ConfigError as exc:
        raise ExperimentError(f"config: {exc}") from None
    if base.teacher is None:
        raise ExperimentError(f"config: {raw['config']} has no teacher section (its features and target are the "
                              "experiment's)")
    total = raw["steps"] if steps is None else steps
    if isinstance(total, bool) or not isinstance(total, int) or total < 1:
        raise ExperimentError(f"steps must be a positive integer, got {total!r}")
    seeds = raw["seeds"]
    if not isinstance(seeds, list) or not seeds or not all(
            isinstance(s, int) and not isinstance(s, bool) and s >= 0 for s in seeds) or len(set(seeds)) != len(seeds):
        raise ExperimentError(f"seeds must be a non-empty list of distinct integers >= 0, got {seeds!r}")
    if not isinstance(raw["out"], str) or not raw["out"]:
        raise ExperimentError(f"out must be a folder path, got {raw['out']!r}")
    teachers = raw["teachers"]
    if not isinstance(teachers, list) or not teachers:
        raise ExperimentError("teachers must be a non-empty list of {name: ..., kwargs: {...}} entries")
    entries = tuple(_teacher_entry(k, t) for k, t in enumerate(teachers))
    labels = [e.label for e in entries]
    if len(set(labels)) != len(labels):
        raise ExperimentError(f"teachers: labels must be distinct (give a label to repeated names), got {labels}")
    experiment = Experiment(path, base, total, tuple(seeds), (base_dir / raw["out"]).resolve(), entries)
    for entry in entries:
        try:
            config_from_mapping(experiment.run_config(entry), name=entry.label)
        except ConfigError as exc:
            raise ExperimentError(f"teachers: {entry.label}: {exc}") from None
    return experiment


def _teacher_entry(index: int, value: Any) -> TeacherEntry:
    if not isinstance(value, Mapping) or "name" not in value:
        raise ExperimentError(f"teachers[{index}] must be a mapping with a name, got {value!r}")
    unknown = sorted(set(value) - set(_TEACHER_KEYS))
    if unknown:
        raise ExperimentError(f"unknown key teachers[{index}].{unknown[0]}; valid: {', '.join(_TEACHER_KEYS)}")
    label = value.get("label", value["name"])
    if not isinstance(label, str) or not label or not all(c.isalnum() or c in "-_" for c in label):
        raise ExperimentError(f"teachers[{index}].label must be letters, digits, '-' and '_', got {label!r}")
    changes = {k: v for k, v in value.items() if k != "label"}
    changes.setdefault("kwargs", {})
    return TeacherEntry(label, changes)


def plan_runs(experiment: Experiment) -> list[tuple[RunSpec, str]]:
    """Every (teacher, seed) run with its status (:data:`FINISHED`, :data:`RESUME` or :data:`FRESH`), teachers in
    the file's order, seeds inside."""
    planned = []
    for entry in experiment.teachers:
        for seed in experiment.seeds:
            spec = RunSpec(entry.label, seed, experiment.out / f"{entry.label}.yaml",
                           experiment.out / entry.label / f"s{seed}")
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
class ExperimentResult:
    """What :func:`run_experiment` did: the runs skipped, started and failed (their logs), and the report's
    files."""

    skipped: list[RunSpec]
    ran: list[RunSpec]
    failed: list[RunSpec]
    report: list[Path]


def run_experiment(experiment: Experiment, jobs: int = DEFAULT_JOBS, ray_address: str | None = None,
                   echo: Callable[[str], None] = print) -> ExperimentResult:
    """Run the experiment's unfinished runs (local subprocesses, ``jobs`` at a time, or Ray tasks), then write
    its report; ``echo`` gets one line per run started and finished."""
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise ExperimentError(f"jobs must be a positive integer, got {jobs!r}")
    experiment.out.mkdir(parents=True, exist_ok=True)
    for entry in experiment.teachers:
        (experiment.out / f"{entry.label}.yaml").write_text(
            yaml.safe_dump(experiment.run_config(entry), sort_keys=False))
    planned = plan_runs(experiment)
    skipped = [spec for spec, status in planned if status == FINISHED]
    todo = [(spec, status == RESUME) for spec, status in planned if status != FINISHED]
    commands = {spec: train_command(spec, experiment.base.skill, experiment.steps, resume) for spec, resume in todo}
    gap = experiment.steps_after_last_evaluation
    if gap and todo:
        every = experiment.base.evaluation.every_steps
        echo(f"note: {experiment.steps} steps end {gap} steps after the runs' last evaluation (every {every}); "
             f"the results table shows the evaluation at {experiment.steps - gap}")
    for spec, resume in todo:
        echo(f"{'resume' if resume else 'start'} {spec.label} seed {spec.seed} -> {spec.out_dir}")
    statuses = _run_on_ray(commands, ray_address) if ray_address is not None else _run_local(commands, jobs, echo)
    failed = [spec for spec, code in statuses.items() if code != 0]
    for spec in failed:
        echo(f"failed: {spec.label} seed {spec.seed} (exit {statuses[spec]}); its output: {spec.log_path}")
    return ExperimentResult(skipped, [spec for spec, _ in todo], failed, write_report(experiment))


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


def _last_evaluation(run_dir: Path) -> dict[str, Any] | None:
    path = run_dir / "evaluations.jsonl"
    lines = path.read_text().splitlines() if path.exists() else []
    return json.loads(lines[-1]) if lines else None


def results_table(experiment: Experiment) -> str:
    """The markdown table of each teacher's final success: the seeds' last evaluations pooled, with its 95 %
    Wilson interval, and each seed's rate at its step."""
    lines = ["| teacher | seeds | final success [95 % CI] | per seed (success at steps) |", "|---|---|---|---|"]
    for entry in experiment.teachers:
        finals = []
        for seed in experiment.seeds:
            last = _last_evaluation(experiment.out / entry.label / f"s{seed}")
            if last is not None:
                finals.append((seed, last))
        if not finals:
            lines.append(f"| {entry.label} | 0 | no evaluation yet | |")
            continue
        successes = sum(round(e["success_rate"] * e["episodes"]) for _, e in finals)
        episodes = sum(e["episodes"] for _, e in finals)
        low, high = wilson_interval(successes, episodes)
        per_seed = ", ".join(f"s{seed}: {e['success_rate']:.3f} at {e['num_timesteps']}" for seed, e in finals)
        lines.append(f"| {entry.label} | {len(finals)} | {successes / episodes:.3f} [{low:.3f}, {high:.3f}] "
                     f"({successes}/{episodes}) | {per_seed} |")
    return "\n".join(lines) + "\n"


def write_report(experiment: Experiment) -> list[Path]:
    """Write the figures and the table of the runs that have evaluations (or teacher records) so far."""
    from curricula.plot import PlotError, plot_teacher_choices, plot_teacher_comparison

    groups = {}
    for entry in experiment.teachers:
        runs = [experiment.out / entry.label / f"s{seed}" for seed in experiment.seeds]
        runs = [r for r in runs if (r / "logs" / "progress.csv").exists()]
        if runs:
            groups[entry.label] = runs
    written = []
    table = experiment.out / RESULTS_TABLE
    header = (f"# {experiment.path.name}: {experiment.base.skill}, {experiment.steps} steps per run, seeds "
              f"{list(experiment.seeds)}\n\n")
    table.write_text(header + results_table(experiment))
    written.append(table)
    weights = experiment.base.teacher.target  # (load_experiment refuses a base config without a teacher)
    target = max(weights, key=weights.__getitem__)  # the target's main feature (the hit task's goal)
    with contextlib.suppress(PlotError):  # no evaluation yet: the table says so
        written.append(plot_teacher_comparison(groups, experiment.out / EVALUATION_FIGURE, target,
                                               title=f"{experiment.path.stem}: evaluation coefficients"))
    with contextlib.suppress(PlotError):  # no teacher records yet
        written.append(plot_teacher_choices(groups, experiment.out / CHOICES_FIGURE))
    return written
