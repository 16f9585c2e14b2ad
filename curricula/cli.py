"""The ``airhockey train``, ``plot``, ``export`` and ``experiment`` commands (wired into ``tournament.cli``).

``train_main(argv)``, ``plot_main(argv)``, ``export_main(argv)`` and ``experiment_main(argv)`` return the exit
status: 0 done, 2 for a bad config, run folder or option (one line on stderr naming the problem), and for an
experiment 1 when some of its runs failed. ``python -m curricula.cli COMMAND ...`` runs them without the
``airhockey`` entry point (the experiment's runs start so). A parent CLI can include the parsers
instead (``sub.add_parser("train", parents=[build_train_parser()], add_help=False, description=...)``) and call
``run_train(args)`` (``run_plot``, ``run_export``) on the parsed options.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from curricula.config import ConfigError, load_config
from curricula.schedule import ScheduleError
from curricula.training import DEVICES, EXPORT_MODELS, RunError, export_run, train

#: where ``--config`` is looked up when not given: the from-scratch recipe curricula/configs/scratch/SKILL.yaml
#: where the skill has one (docs/training.md, "Learning from scratch"), else curricula/configs/SKILL.yaml
CONFIG_DIR = Path(__file__).resolve().parent / "configs"
SCRATCH_CONFIG_DIR = CONFIG_DIR / "scratch"


def default_config(skill: str) -> Path:
    """The config ``airhockey train SKILL`` reads without ``--config``."""
    scratch = SCRATCH_CONFIG_DIR / f"{skill}.yaml"
    return scratch if scratch.exists() else CONFIG_DIR / f"{skill}.yaml"
DEFAULT_PLOT = "training.png"


def build_train_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="airhockey train",
        description="Train a skill with SAC on the ATACOM action space under its curriculum (docs/training.md).")
    parser.add_argument("skill", metavar="SKILL", help="the skill (task) to train: defend, counter_attack, ...; must "
                        "match the config's 'skill'")
    parser.add_argument("--config", type=Path, default=None,
                        help="training config YAML (default: the from-scratch recipe "
                             "curricula/configs/scratch/SKILL.yaml where the skill has one, else "
                             "curricula/configs/SKILL.yaml)")
    parser.add_argument("--seed", type=int, default=0,
                        help="seed of the networks, the replay and the env copies (default: %(default)s)")
    parser.add_argument("--out", type=Path, required=True, help="run folder (logs, checkpoints, evaluations); "
                        "required")
    parser.add_argument("--steps", type=int, default=None,
                        help="total env steps of the run (default: the config's total_steps)")
    parser.add_argument("--resume", action="store_true",
                        help="continue the run in --out from its last checkpoint, or its warm start after its "
                             "last finished stage (default: a fresh run)")
    parser.add_argument("--device", choices=DEVICES, default="cpu",
                        help="torch device of the networks (default: %(default)s)")
    parser.add_argument("--no-progress", dest="progress", action="store_false",
                        help="no progress bar, for the logs of background runs (default: a progress bar)")
    return parser


def train_main(argv: list[str]) -> int:
    return run_train(build_train_parser().parse_args(argv))


def run_train(args: argparse.Namespace) -> int:
    """``airhockey train`` on parsed options (for a parent CLI that includes :func:`build_train_parser`)."""
    config_path = args.config if args.config is not None else default_config(args.skill)
    try:
        config = load_config(config_path)
        if config.skill != args.skill:
            raise ConfigError(f"{config_path} trains {config.skill!r}, not {args.skill!r}")
        result = train(config, args.seed, args.out, steps=args.steps, resume=args.resume, device=args.device,
                       progress=args.progress)
    except (ConfigError, ScheduleError, RunError, ValueError) as exc:
        print(f"airhockey train: error: {exc}", file=sys.stderr)
        return 2
    last = result.last_evaluation
    summary = "no evaluation" if last is None else (
        f"last evaluation at {last['num_timesteps']}: success {last['success_rate']:.3f} "
        f"[{last['success_ci95'][0]:.3f}, {last['success_ci95'][1]:.3f}] on {last['episodes']} episodes")
    print(f"{result.out_dir}: steps {result.start_steps} -> {result.end_steps} in {result.wall_s:.0f} s "
          f"({result.steps_per_s:.1f} steps/s); {summary}")
    return 0


def build_plot_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="airhockey plot",
        description="Plot training runs: return and success against steps with the curriculum phases shaded, and "
                    "the initial-state ranges over time; runs of one config are drawn with their mean and min-max "
                    "band.")
    parser.add_argument("runs", metavar="RUN", nargs="+", type=Path, help="run folders written by airhockey train")
    parser.add_argument("--out", type=Path, default=Path(DEFAULT_PLOT), help="PNG file to write (default: "
                        "%(default)s)")
    parser.add_argument("--title", default=None, help="figure title (default: the skills and config names)")
    return parser


def plot_main(argv: list[str]) -> int:
    return run_plot(build_plot_parser().parse_args(argv))


def run_plot(args: argparse.Namespace) -> int:
    """``airhockey plot`` on parsed options."""
    from curricula.plot import PlotError, plot_runs

    try:
        path = plot_runs(args.runs, args.out, title=args.title)
    except PlotError as exc:
        print(f"airhockey plot: error: {exc}", file=sys.stderr)
        return 2
    print(path)
    return 0


def build_export_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="airhockey export",
        description="Export a training run's policy as a weights-only skill checkpoint (docs/agent.md, 'Learned "
                    "skills').")
    parser.add_argument("run", metavar="RUN", type=Path, help="run folder written by airhockey train")
    parser.add_argument("--out", type=Path, required=True, help="checkpoint directory to write; required")
    parser.add_argument("--model", choices=EXPORT_MODELS, default="best",
                        help="the best evaluated policy or the latest checkpoint (default: %(default)s)")
    return parser


def export_main(argv: list[str]) -> int:
    return run_export(build_export_parser().parse_args(argv))


def run_export(args: argparse.Namespace) -> int:
    """``airhockey export`` on parsed options."""
    from policies.learned import CheckpointError

    try:
        path = export_run(args.run, args.out, args.model)
    except (ConfigError, ScheduleError, RunError, CheckpointError, ValueError) as exc:
        print(f"airhockey export: error: {exc}", file=sys.stderr)
        return 2
    print(path)
    return 0


def build_experiment_parser() -> argparse.ArgumentParser:
    from curricula.experiment import DEFAULT_JOBS

    parser = argparse.ArgumentParser(
        prog="airhockey experiment",
        description="Train every (arm, seed) of an experiment file at equal steps, resumably, then write its "
                    "results JSON (results/NAME.json beside the file), its table and figures "
                    "(docs/experiments/curriculum-questions.md).")
    parser.add_argument("experiment", metavar="FILE", type=Path, help="experiment YAML (e.g. "
                        "curricula/experiments/defend-schedule.yaml)")
    parser.add_argument("--jobs", type=int, default=DEFAULT_JOBS,
                        help="local runs at a time, each one torch thread (default: %(default)s)")
    parser.add_argument("--steps", type=int, default=None,
                        help="env steps of every run (default: the file's steps); finished runs below it resume")
    parser.add_argument("--ray", dest="ray_address", metavar="ADDRESS", default=None,
                        help="run each (arm, seed) as a Ray task on the cluster at ADDRESS ('auto', "
                             "'ray://host:port'; needs the ray extra and a shared experiment folder) "
                             "(default: local subprocesses)")
    parser.add_argument("--report-only", action="store_true",
                        help="train nothing: write the arms' configs, the results JSON, table and figures of the "
                             "run folders as they stand, and print the scale estimate")
    parser.add_argument("--cores-estimate", type=int, default=None, metavar="N",
                        help="the cores of the printed estimate of the whole experiment's duration at the "
                             "measured per-run speed (default: this machine's)")
    return parser


def experiment_main(argv: list[str]) -> int:
    return run_experiment_cli(build_experiment_parser().parse_args(argv))


def run_experiment_cli(args: argparse.Namespace) -> int:
    """``airhockey experiment`` on parsed options."""
    from curricula.experiment import (
        ExperimentError,
        describe_scale,
        load_experiment,
        report_with_scale,
        run_experiment,
        write_run_configs,
    )

    try:
        experiment = load_experiment(args.experiment, steps=args.steps)
        if args.report_only:
            write_run_configs(experiment)  # the configs the results' sha256 name, and a pilot run can train on
            report, estimate = report_with_scale(experiment, args.cores_estimate)
            print(describe_scale(estimate))
            print(f"{experiment.out}: report only; " + ", ".join(str(p) for p in report))
            return 0
        result = run_experiment(experiment, jobs=args.jobs, ray_address=args.ray_address,
                                cores_estimate=args.cores_estimate)
    except ExperimentError as exc:
        print(f"airhockey experiment: error: {exc}", file=sys.stderr)
        return 2
    print(f"{experiment.out}: {len(result.ran)} runs trained, {len(result.skipped)} already finished, "
          f"{len(result.failed)} failed; " + ", ".join(str(p) for p in result.report))
    return 1 if result.failed else 0


#: the commands of ``python -m curricula.cli``
COMMANDS = {"train": train_main, "plot": plot_main, "export": export_main, "experiment": experiment_main}

if __name__ == "__main__":
    if len(sys.argv) < 2 or sys.argv[1] not in COMMANDS:
        print(f"usage: python -m curricula.cli {{{','.join(COMMANDS)}}} ...", file=sys.stderr)
        sys.exit(2)
    sys.exit(COMMANDS[sys.argv[1]](sys.argv[2:]))
