"""Figures of training runs (``airhockey plot``): like the seed's Fig. 6.1 / 6.2.

The top row holds the training return (``rollout/ep_rew_mean``, the Monitor's return in the task's units over the
last 100 episodes) and the success rate (the evaluation's on fixed episodes, solid; the training episodes', dotted)
against env steps; the bottom row the initial-state ranges the curriculum sent (x, speed, angle, spin; from the
run's schedule at its update steps). The phases of
the first run's schedule are shaded (holds grey, moves lighter). Runs of one config (``run.json`` ``name``) form
one group: each run is a thin line, the group's mean a thick one and the band spans its runs' minimum to maximum.

Teacher runs (``airhockey experiment``): :func:`plot_teacher_comparison` draws the seed's Fig. 6.3 (return, success
and the target feature on the evaluation coefficients), :func:`plot_teacher_choices` the coefficients and arm pulls
each teacher chose over time.

Arms of an experiment, from its results JSON alone: :func:`plot_arm_comparison` draws each arm's success curve
over seeds and its difference to the control with the bootstrap interval.
"""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from curricula.config import DEFAULT_CURRICULUM_UPDATE_STEPS
from curricula.schedule import Schedule, ScheduleError

#: the CSV column of the env step of each row
STEP_COLUMN = "time/total_timesteps"
RETURN = "rollout/ep_rew_mean"
TRAIN_SUCCESS = "rollout/success_rate"
EVAL_SUCCESS = "eval/success_rate"
RANGE_PANELS = (("x", "puck x [m]"), ("speed", "speed [m/s]"), ("angle", "angle [rad]"), ("spin", "spin [rad/s]"))


class PlotError(ValueError):
    """A run folder that cannot be plotted (the message names it)."""


@dataclass
class Run:
    """One run folder's logged series: column -> (steps, values), rows where the column is empty left out."""

    path: Path
    name: str
    schedule: Schedule | None
    #: env steps between two curriculum updates of the run (its config's curriculum_update_steps)
    update_steps: int
    series: dict[str, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)

    def get(self, column: str) -> tuple[np.ndarray, np.ndarray] | None:
        return self.series.get(column)


def read_run(path: Path) -> Run:
    """Read ``run.json`` and ``logs/progress.csv`` of a run folder."""
    info_path, csv_path = path / "run.json", path / "logs" / "progress.csv"
    if not info_path.exists() or not csv_path.exists():
        raise PlotError(f"{path} is not a training run folder (needs run.json and logs/progress.csv)")
    info = json.loads(info_path.read_text())
    schedule = None
    try:
        schedule = Schedule.from_mapping(info["skill"], info["robot"], info["config"]["schedule"])
    except (KeyError, ScheduleError):
        schedule = None
    with csv_path.open(newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows or STEP_COLUMN not in rows[0]:
        raise PlotError(f"{csv_path} has no logged rows with {STEP_COLUMN}")
    update_steps = int(info.get("config", {}).get("curriculum_update_steps", DEFAULT_CURRICULUM_UPDATE_STEPS))
    run = Run(path, str(info.get("name") or info.get("skill", path.name)), schedule, update_steps)
    for column in rows[0]:
        pairs = [(float(r[STEP_COLUMN]), float(r[column])) for r in rows
                 if r.get(column) not in (None, "") and r.get(STEP_COLUMN) not in (None, "")]
        if pairs:
            pairs.sort()
            steps, values = (np.array(v) for v in zip(*pairs, strict=True))
            run.series[column] = (steps, values)
    return run


def applied_ranges(schedule: Schedule, update_steps: int, end: float) -> tuple[np.ndarray,
                                                                              dict[str, tuple[np.ndarray, np.ndarray]]]:
    """The ranges the curriculum callback sent, as steps (every ``update_steps`` and each phase boundary, up to
    ``end``) and per plotted field the low and high bound from each step on."""
    grid = set(range(0, int(end) + 1, update_steps)) | {b for b in schedule.boundaries if b <= end}
    steps = np.array(sorted(grid), dtype=float)
    points = [schedule.at(int(s)).ranges for s in steps]
    ranges = {name: (np.array([getattr(p, name)[0] for p in points]), np.array([getattr(p, name)[1] for p in points]))
              for name, _ in RANGE_PANELS}
    return steps, ranges


def group_mean_band(curves: list[tuple[np.ndarray, np.ndarray]]) -> tuple[np.ndarray, np.ndarray, np.ndarray,
                                                                           np.ndarray]:
    """The steps, mean, minimum and maximum of curves resampled (linear interpolation) on the union of their steps
    inside the span all of them cover."""
    start = max(float(s[0]) for s, _ in curves)
    end = min(float(s[-1]) for s, _ in curves)
    grid = np.unique(np.concatenate([s for s, _ in curves]))
    grid = grid[(grid >= start) & (grid <= end)]
    if grid.size == 0:
        grid = np.array([start]) if start == end else np.array([], dtype=float)
    values = np.array([np.interp(grid, s, v) for s, v in curves])
    return grid, values.mean(axis=0), values.min(axis=0), values.max(axis=0)


def _shade_phases(ax: object, schedule: Schedule) -> None:
    for i, phase in enumerate(schedule.phases):
        lo, hi = schedule.boundaries[i], schedule.boundaries[i + 1]
        ax.axvspan(lo, hi, color="0.85" if phase.target is None else "0.93", zorder=0, lw=0)  # type: ignore[attr-defined]


def _phase_labels(ax: object, schedule: Schedule, limit: float) -> None:
    for i, phase in enumerate(schedule.phases):
        lo = schedule.boundaries[i]
        if lo >= limit:
            break
        if phase.target is not None:  # moves are short: their labels would overlap the holds' (the shade tells them)
            continue
        ax.annotate(phase.start, (lo, 1.0), xycoords=("data", "axes fraction"), xytext=(2, -2),  # type: ignore[attr-defined]
                    textcoords="offset points", va="top", fontsize=7, color="0.35")


def _draw_group(ax: object, curves: list[tuple[np.ndarray, np.ndarray]], color: str, label: str | None,
                style: str = "-") -> None:
    for steps, values in curves:
        ax.plot(steps, values, style, color=color, lw=0.6, alpha=0.45)  # type: ignore[attr-defined]
    grid, mean, low, high = group_mean_band(curves)
    if grid.size:
        # markers: a run with one evaluation so far is a point, not an invisible line
        ax.plot(grid, mean, style, color=color, lw=1.8, marker="o", ms=3, label=label)  # type: ignore[attr-defined]
        if len(curves) > 1:
            ax.fill_between(grid, low, high, color=color, alpha=0.18, lw=0)  # type: ignore[attr-defined]


def plot_runs(paths: list[Path], out: Path, title: str | None = None) -> Path:
    """Write the figure of the runs in ``paths`` to ``out`` (PNG); returns ``out``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if not paths:
        raise PlotError("no run folders given")
    runs = [read_run(Path(p)) for p in paths]
    groups: dict[str, list[Run]] = {}
    for run in runs:
        groups.setdefault(run.name, []).append(run)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    fig = plt.figure(figsize=(13, 7), constrained_layout=True)
    grid = fig.add_gridspec(2, 4, height_ratios=[1.6, 1.0])
    ax_return = fig.add_subplot(grid[0, :2])
    ax_success = fig.add_subplot(grid[0, 2:], sharex=ax_return)
    range_axes = [fig.add_subplot(grid[1, k], sharex=ax_return) for k in range(len(RANGE_PANELS))]
    last_step = max(float(r.get(STEP_COLUMN)[1][-1]) if r.get(STEP_COLUMN) else 0.0 for r in runs)
    schedule = runs[0].schedule
    if schedule is not None:
        for ax in (ax_return, ax_success, *range_axes):
            _shade_phases(ax, schedule)
        _phase_labels(ax_return, schedule, last_step)
    for k, (name, members) in enumerate(groups.items()):
        color = colors[k % len(colors)]
        label = f"{name} ({len(members)} run{'s' if len(members) > 1 else ''})"
        returns = [c for c in (r.get(RETURN) for r in members) if c is not None]
        if returns:
            _draw_group(ax_return, returns, color, label)
        evals = [c for c in (r.get(EVAL_SUCCESS) for r in members) if c is not None]
        trains = [c for c in (r.get(TRAIN_SUCCESS) for r in members) if c is not None]
        if evals:
            _draw_group(ax_success, evals, color, f"{label}, evaluation")
        if trains:
            _draw_group(ax_success, trains, color, f"{label}, training", style=":")
        first = members[0]
        if first.schedule is not None:
            steps, ranges = applied_ranges(first.schedule, first.update_steps, last_step)
            for ax, (field_name, _) in zip(range_axes, RANGE_PANELS, strict=True):
                low, high = ranges[field_name]
                ax.fill_between(steps, low, high, step="post", color=color, alpha=0.3, lw=0)
                ax.plot(steps, low, color=color, lw=0.8, drawstyle="steps-post")
                ax.plot(steps, high, color=color, lw=0.8, drawstyle="steps-post")
    ax_return.set_ylabel("training return (last 100 episodes)")
    ax_success.set_ylabel("success rate")
    ax_success.set_ylim(-0.02, 1.02)
    from matplotlib.ticker import FuncFormatter

    for ax, (_, label) in zip(range_axes, RANGE_PANELS, strict=True):
        ax.set_ylabel(label)
        ax.set_xlabel("env steps")
    for ax in (ax_return, ax_success, *range_axes):
        ax.xaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v / 1000:g}k"))
    for ax in (ax_return, ax_success):
        handles, _ = ax.get_legend_handles_labels()
        if handles:
            ax.legend(fontsize=7, loc="lower right")
        ax.grid(alpha=0.3)
    if not math.isfinite(last_step) or last_step <= 0:
        raise PlotError("the runs have no logged steps")
    ax_return.set_xlim(0, last_step)
    skills = sorted({json.loads((r.path / "run.json").read_text())["skill"] for r in runs})
    fig.suptitle(title or f"{', '.join(skills)}: {', '.join(groups)}")
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


# ------------------------------------------------------------------------------------------------ teachers
#: the evaluation's return on the evaluation coefficients (a teacher's run, curricula.callbacks.ReturnEvaluation)
EVAL_RETURN = "eval/return"


def eval_feature_column(feature: str) -> str:
    """The CSV column of the evaluation's mean per-episode sum of ``feature``."""
    return f"eval/feature_{feature}"


def plot_teacher_comparison(groups: Mapping[str, Sequence[Path]], out: Path, target_feature: str,
                            title: str | None = None) -> Path:
    """The thesis' Fig. 6.3 for groups of runs (label -> run folders, one colour per label): the evaluation's return
    on the evaluation coefficients, its success rate and its target feature against env steps, each seed a thin
    line, the mean thick and the band from the seeds' minimum to maximum. Returns ``out`` (PNG)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if not groups:
        raise PlotError("no runs given")
    panels = ((EVAL_RETURN, "evaluation return"), (EVAL_SUCCESS, "evaluation success rate"),
              (eval_feature_column(target_feature), f"evaluation {target_feature} per episode"))
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.6), constrained_layout=True)
    drawn = 0
    for k, (label, paths) in enumerate(groups.items()):
        runs = [read_run(Path(p)) for p in paths]
        for ax, (column, _) in zip(axes, panels, strict=True):
            curves = [c for c in (r.get(column) for r in runs) if c is not None]
            if curves:
                _draw_group(ax, curves, colors[k % len(colors)], f"{label} ({len(curves)} seeds)")
                drawn += 1
    if not drawn:
        raise PlotError("the runs have no evaluations yet")
    for ax, (_, ylabel) in zip(axes, panels, strict=True):
        ax.set_ylabel(ylabel)
        ax.set_xlabel("env steps")
        ax.grid(alpha=0.3)
        ax.xaxis.set_major_formatter(matplotlib.ticker.FuncFormatter(lambda v, _: f"{v / 1000:g}k"))
    axes[1].set_ylim(-0.02, 1.02)
    axes[1].legend(fontsize=7, loc="upper left")
    fig.suptitle(title or "teachers on the evaluation coefficients")
    return _save(fig, out)


def plot_teacher_choices(groups: Mapping[str, Sequence[Path]], out: Path, bins: int = 20) -> Path:
    """What each teacher did over time, from the runs' ``teacher.jsonl`` (seeds pooled): per label the mean
    coefficient of each feature over the training episodes in each of ``bins`` step bins, and for a teacher on an
    arm grid the share of episodes per arm in each bin (the pulls over time). Returns ``out`` (PNG)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from curricula.teacher_callback import TEACHER_LOG, read_teacher_log

    if bins < 1:
        raise PlotError(f"bins must be >= 1, got {bins}")
    records = {label: [row for p in paths for row in read_teacher_log(Path(p) / TEACHER_LOG)]
               for label, paths in groups.items()}
    records = {label: rows for label, rows in records.items() if rows}
    if not records:
        raise PlotError("the runs have no teacher records (teacher.jsonl)")
    fig, axes = plt.subplots(len(records), 2, figsize=(14, 2.8 * len(records)), squeeze=False,
                             constrained_layout=True)
    for (label, rows), (ax_c, ax_arm) in zip(records.items(), axes, strict=True):
        steps = np.array([r["step"] for r in rows], dtype=float)
        edges = np.linspace(0.0, steps.max() + 1.0, bins + 1)
        which = np.clip(np.digitize(steps, edges) - 1, 0, bins - 1)
        centres = 0.5 * (edges[:-1] + edges[1:])
        filled = np.array([np.any(which == b) for b in range(bins)])
        for feature in rows[0]["coefficients"]:
            values = np.array([r["coefficients"][feature] for r in rows])
            means = np.array([values[which == b].mean() if filled[b] else np.nan for b in range(bins)])
            ax_c.plot(centres, means, marker=".", lw=1.2, label=feature)
        ax_c.set_ylim(-0.02, 1.02)
        ax_c.set_ylabel(f"{label}\nmean coefficient")
        ax_c.legend(fontsize=7, loc="upper right", ncol=2)
        ax_c.grid(alpha=0.3)
        arms = [r["arm"] for r in rows]
        if any(a is None for a in arms):
            ax_arm.axis("off")
            ax_arm.text(0.5, 0.5, f"{label}: no arm grid", ha="center", va="center",
                        transform=ax_arm.transAxes, color="0.4")
            continue
        n_arms = max(arms) + 1
        counts = np.zeros((n_arms, bins))
        np.add.at(counts, (np.array(arms), which), 1.0)
        share = counts / np.maximum(counts.sum(axis=0, keepdims=True), 1.0)
        image = ax_arm.imshow(share, aspect="auto", origin="lower", cmap="viridis", vmin=0.0,
                              extent=(edges[0], edges[-1], -0.5, n_arms - 0.5), interpolation="nearest")
        ax_arm.set_ylabel("arm (angle-grid index)")
        fig.colorbar(image, ax=ax_arm, label="share of episodes")
    for ax in axes[-1]:
        ax.set_xlabel("env steps")
    fig.suptitle("teachers' choices over time (training episodes, seeds pooled)")
    return _save(fig, out)


def _save(fig: object, out: Path) -> Path:
    import matplotlib.pyplot as plt

    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)  # type: ignore[attr-defined]
    plt.close(fig)  # type: ignore[arg-type]
    return out


# ------------------------------------------------------------------------------------------------ arms
def plot_arm_comparison(curves: Mapping[str, Sequence[tuple[Sequence[float], Sequence[float]]]], out: Path,
                        differences: Mapping[str, tuple[Mapping[str, float], Mapping[str, float]]], control: str,
                        final_step: float, title: str | None = None) -> Path:
    """An experiment's arms (``airhockey experiment``), from its results JSON alone: left, the evaluation success
    against env steps per arm (label -> each seed's (steps, success); each seed thin, the mean thick, the band from
    the seeds' minimum to maximum, as :func:`plot_runs`), the comparison's final step marked; right, each arm's
    difference to ``control`` in final success and in area (label -> ({value, low, high}, {value, low, high}))
    with its 95 % bootstrap interval, 0 marked. Returns ``out`` (PNG)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import FuncFormatter

    drawn = {label: [(np.asarray(s, dtype=float), np.asarray(v, dtype=float)) for s, v in runs if len(s)]
             for label, runs in curves.items()}
    drawn = {label: runs for label, runs in drawn.items() if runs}
    if not drawn:
        raise PlotError("the arms have no evaluations yet")
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    fig, (ax_curve, ax_diff) = plt.subplots(1, 2, figsize=(14, 4.8), constrained_layout=True,
                                            gridspec_kw={"width_ratios": [1.6, 1.0]})
    color_of = {label: colors[k % len(colors)] for k, label in enumerate(curves)}
    for label, runs in drawn.items():
        name = f"{label} ({len(runs)} seed{'s' if len(runs) > 1 else ''}){', control' if label == control else ''}"
        _draw_group(ax_curve, runs, color_of[label], name)
    ax_curve.axvline(final_step, color="0.4", lw=0.8, ls="--")
    ax_curve.set_xlabel("env steps")
    ax_curve.set_ylabel("evaluation success rate")
    ax_curve.set_ylim(-0.02, 1.02)
    ax_curve.xaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v / 1000:g}k"))
    ax_curve.legend(fontsize=7, loc="upper left")
    ax_curve.grid(alpha=0.3)
    labels = list(differences)
    y = np.arange(len(labels), dtype=float)
    for offset, which, marker in ((-0.15, 0, "o"), (0.15, 1, "s")):
        for k, label in enumerate(labels):
            d = differences[label][which]
            ax_diff.errorbar(d["value"], y[k] + offset, xerr=[[d["value"] - d["low"]], [d["high"] - d["value"]]],
                             fmt=marker, color=color_of.get(label, "0.3"), capsize=3,
                             label=("final success" if which == 0 else "area") if k == 0 else None)
    if labels:
        ax_diff.axvline(0.0, color="0.3", lw=0.8)
        ax_diff.set_yticks(y, labels)
        ax_diff.set_ylim(len(labels) - 0.5, -0.5)  # the first arm on top, each arm's two marks inside its row
        ax_diff.set_xlabel(f"difference to {control} (95 % bootstrap over seeds)")
        ax_diff.legend(fontsize=7, loc="best")
        ax_diff.grid(alpha=0.3, axis="x")
    else:  # the control alone so far
        ax_diff.axis("off")
        ax_diff.text(0.5, 0.5, f"no arm to compare with {control} yet", ha="center", va="center",
                     transform=ax_diff.transAxes, color="0.4")
    fig.suptitle(title or f"arms against {control}")
    return _save(fig, out)
