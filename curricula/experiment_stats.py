"""Statistics that decide a comparison of arms (``airhockey experiment``): final success, area under the success
curve, and each arm's difference to the control with a bootstrap interval over seeds.

Input: per arm the evaluation curves of its seeds (:func:`read_run_curve` reads a run folder's
``evaluations.jsonl``). Only the evaluation steps that *every* run given has (:func:`common_steps`) count, so each
arm is measured at equal budgets.

- **Final success**: at the last common step, the seeds' evaluation episodes pooled (successes / episodes) with
  their 95 % Wilson interval (``arena.tasks.evaluation.wilson_interval``).
- **Area**: per run, the trapezoid of its success over the common steps divided by their span (so it is the mean
  success over the budget, in [0, 1]; one common step: that step's success); per arm the mean over its seeds.
- **Difference to the control**: the arm's mean over seeds minus the control's (final success per seed, and
  area), with a percentile bootstrap 95 % interval: each of :data:`DEFAULT_RESAMPLES` resamples draws the arm's
  seeds and the control's seeds with replacement, within each arm, and takes the difference of the means. The
  generator is seeded from the bootstrap seed and the arm's label, so an arm's interval does not move when other
  arms are added.
- **Verdict**: :data:`HELPS` when the interval lies above 0, :data:`HURTS` when below, else
  :data:`NO_DIFFERENCE`; :data:`TOO_FEW_SEEDS` while either side has one seed (a resample of one value is that
  value, so the interval is a point and says nothing of the spread between seeds). With 3 seeds the bootstrap has
  few distinct resamples (10 means per arm): an interval that excludes 0 needs every seed of one arm apart from
  every seed of the other, more or less.
"""

from __future__ import annotations

import json
import zlib
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from arena.tasks.evaluation import wilson_interval

#: the evaluations file of a run folder (curricula.callbacks.EvaluationCallback writes one line per evaluation)
EVALUATIONS_FILE = "evaluations.jsonl"
#: bootstrap resamples of the seeds, and the default seed of its generator
DEFAULT_RESAMPLES = 10_000
DEFAULT_BOOTSTRAP_SEED = 0
#: the verdicts of an arm against the control
HELPS, HURTS, NO_DIFFERENCE = "helps", "hurts", "no difference at this budget"
#: the verdict while the arm or the control has a single seed
TOO_FEW_SEEDS = "one seed: no verdict"
#: the control's own verdict (it is not compared with itself), and an arm's while the control has no runs
CONTROL, NO_CONTROL = "control", "no control runs yet"


class StatisticsError(ValueError):
    """Curves that cannot be compared (no common evaluation step, an unknown control); the message says which."""


@dataclass(frozen=True)
class RunCurve:
    """One run's evaluations: at each step (ascending) the success rate over ``episodes`` evaluation episodes."""

    seed: int
    steps: tuple[int, ...]
    success: tuple[float, ...]
    episodes: tuple[int, ...]

    def successes_at(self, step: int) -> tuple[int, int]:
        """(successful episodes, episodes) of the evaluation at ``step`` (one of :attr:`steps`)."""
        k = self.steps.index(step)
        return round(self.success[k] * self.episodes[k]), self.episodes[k]

    def success_at(self, steps: Sequence[int]) -> np.ndarray:
        """The success rates at ``steps`` (each one of :attr:`steps`)."""
        return np.array([self.success[self.steps.index(s)] for s in steps], dtype=float)


def read_run_curve(run_dir: str | Path, seed: int) -> RunCurve | None:
    """The evaluation curve of a run folder (its ``evaluations.jsonl``: ``num_timesteps``, ``success_rate``,
    ``episodes`` per line); None when it has no evaluation yet. A step evaluated twice keeps its last line (a
    resumed run cuts the file back, so this only guards hand-edited files)."""
    path = Path(run_dir) / EVALUATIONS_FILE
    if not path.exists():
        return None
    by_step: dict[int, tuple[float, int]] = {}
    for number, line in enumerate(path.read_text().splitlines(), start=1):
        if not line.strip():
            continue
        try:
            row = json.loads(line)
            by_step[int(row["num_timesteps"])] = (float(row["success_rate"]), int(row["episodes"]))
        except (ValueError, KeyError, TypeError) as exc:
            raise StatisticsError(f"{path}:{number}: not an evaluation line ({exc})") from None
    if not by_step:
        return None
    steps = tuple(sorted(by_step))
    return RunCurve(seed, steps, tuple(by_step[s][0] for s in steps), tuple(by_step[s][1] for s in steps))


def common_steps(curves: Iterable[RunCurve]) -> tuple[int, ...]:
    """The evaluation steps every curve has (ascending): the budget at which all runs can be compared."""
    sets = [set(c.steps) for c in curves]
    return tuple(sorted(set.intersection(*sets))) if sets else ()


def area_under_success(curve: RunCurve, steps: Sequence[int]) -> float:
    """The trapezoid of ``curve``'s success over ``steps`` divided by their span: the mean success over the budget
    (one step: its success)."""
    values = curve.success_at(steps)
    if len(steps) == 1:
        return float(values[0])
    x = np.asarray(steps, dtype=float)
    return float(np.sum(0.5 * (values[1:] + values[:-1]) * np.diff(x)) / (x[-1] - x[0]))


@dataclass(frozen=True)
class Difference:
    """An arm's mean over seeds minus the control's, its bootstrap 95 % interval and the verdict."""

    value: float
    low: float
    high: float
    verdict: str


def verdict(low: float, high: float) -> str:
    """:data:`HELPS` when the interval ``[low, high]`` lies above 0, :data:`HURTS` below, else
    :data:`NO_DIFFERENCE`."""
    if low > 0.0:
        return HELPS
    if high < 0.0:
        return HURTS
    return NO_DIFFERENCE


def bootstrap_difference(arm: Sequence[float], control: Sequence[float], rng: np.random.Generator,
                         resamples: int = DEFAULT_RESAMPLES) -> Difference:
    """mean(``arm``) - mean(``control``) with the percentile bootstrap 95 % interval: each resample draws both
    samples' values with replacement, within each sample. The verdict is :data:`TOO_FEW_SEEDS` while either
    sample has one value."""
    if not arm or not control:
        raise StatisticsError("a bootstrap difference needs at least one value on each side")
    if resamples < 1:
        raise StatisticsError(f"resamples must be >= 1, got {resamples}")
    a, c = np.asarray(arm, dtype=float), np.asarray(control, dtype=float)
    a_means = a[rng.integers(0, a.size, size=(resamples, a.size))].mean(axis=1)
    c_means = c[rng.integers(0, c.size, size=(resamples, c.size))].mean(axis=1)
    low, high = (float(v) for v in np.percentile(a_means - c_means, [2.5, 97.5]))
    decided = verdict(low, high) if min(a.size, c.size) >= 2 else TOO_FEW_SEEDS
    return Difference(float(a.mean() - c.mean()), low, high, decided)


@dataclass(frozen=True)
class ArmStatistics:
    """One arm at the experiment's common steps: final success (pooled over seeds, with its Wilson interval), the
    area, per seed both, and the differences to the control (None for the control itself or without one)."""

    label: str
    is_control: bool
    seeds: tuple[int, ...]
    final_success: float
    final_ci95: tuple[float, float]
    final_successes: int
    final_episodes: int
    final_per_seed: tuple[float, ...]
    area: float
    area_per_seed: tuple[float, ...]
    final_difference: Difference | None
    area_difference: Difference | None

    @property
    def verdict(self) -> str:
        """The arm's verdict on its final success (:data:`CONTROL` for the control, :data:`NO_CONTROL` while the
        control has no runs)."""
        if self.is_control:
            return CONTROL
        return NO_CONTROL if self.final_difference is None else self.final_difference.verdict

    @property
    def area_verdict(self) -> str:
        """The arm's verdict on its area, like :attr:`verdict`."""
        if self.is_control:
            return CONTROL
        return NO_CONTROL if self.area_difference is None else self.area_difference.verdict


@dataclass(frozen=True)
class ExperimentStatistics:
    """Every arm's statistics (in the order given) at the common steps of all runs."""

    control: str
    common_steps: tuple[int, ...]
    resamples: int
    bootstrap_seed: int
    arms: tuple[ArmStatistics, ...]
    #: arms given without any run that has an evaluation (not compared)
    pending: tuple[str, ...] = ()

    @property
    def final_step(self) -> int:
        """The last evaluation step every run has: where the final success is measured."""
        return self.common_steps[-1]

    def arm(self, label: str) -> ArmStatistics:
        """The statistics of the arm ``label``."""
        for entry in self.arms:
            if entry.label == label:
                return entry
        raise KeyError(label)

    def to_dict(self) -> dict[str, Any]:
        """The JSON form (tuples as lists; a difference as {value, low, high, verdict} or null)."""
        return {"control": self.control, "common_steps": list(self.common_steps), "final_step": self.final_step,
                "resamples": self.resamples, "bootstrap_seed": self.bootstrap_seed, "pending": list(self.pending),
                "arms": [{**asdict(a), "verdict": a.verdict, "area_verdict": a.area_verdict} for a in self.arms]}


def _arm_rng(seed: int, label: str) -> np.random.Generator:
    # per arm, from the label's checksum: an arm's interval does not depend on which other arms are compared
    return np.random.default_rng([seed, zlib.crc32(label.encode())])


def compute_statistics(curves_by_arm: Mapping[str, Sequence[RunCurve]], control: str,
                       resamples: int = DEFAULT_RESAMPLES, seed: int = DEFAULT_BOOTSTRAP_SEED) -> ExperimentStatistics:
    """The statistics of every arm with runs (see the module docstring); ``control`` is the arm the others are
    compared with. Arms without runs are listed as pending; a control without runs leaves every difference None."""
    if control not in curves_by_arm:
        raise StatisticsError(f"control {control!r} is not one of the arms {list(curves_by_arm)}")
    present = {label: list(curves) for label, curves in curves_by_arm.items() if curves}
    if not present:
        raise StatisticsError("no run has an evaluation yet")
    steps = common_steps(c for curves in present.values() for c in curves)
    if not steps:
        raise StatisticsError("the runs have no evaluation step in common (their evaluation grids differ)")
    final = steps[-1]

    def per_seed(curves: Sequence[RunCurve]) -> tuple[list[float], list[float]]:
        return ([float(c.success_at([final])[0]) for c in curves], [area_under_success(c, steps) for c in curves])

    control_final, control_area = per_seed(present[control]) if control in present else ([], [])
    arms = []
    for label, curves in present.items():
        finals, areas = per_seed(curves)
        counts = [c.successes_at(final) for c in curves]
        successes, episodes = sum(s for s, _ in counts), sum(n for _, n in counts)
        final_difference = area_difference = None
        if label != control and control_final:
            rng = _arm_rng(seed, label)
            final_difference = bootstrap_difference(finals, control_final, rng, resamples)
            area_difference = bootstrap_difference(areas, control_area, rng, resamples)
        arms.append(ArmStatistics(
            label=label, is_control=label == control, seeds=tuple(c.seed for c in curves),
            final_success=successes / episodes,
            final_ci95=wilson_interval(successes, episodes), final_successes=successes, final_episodes=episodes,
            final_per_seed=tuple(finals), area=float(np.mean(areas)), area_per_seed=tuple(areas),
            final_difference=final_difference, area_difference=area_difference))
    pending = tuple(label for label in curves_by_arm if label not in present)
    return ExperimentStatistics(control, steps, resamples, seed, tuple(arms), pending)
