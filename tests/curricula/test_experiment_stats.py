"""The statistics that decide an experiment, on crafted ``evaluations.jsonl`` folders with hand-computed figures:
the common steps, the pooled final success and its Wilson interval, the area, the bootstrap differences to the
control and the verdicts."""

from __future__ import annotations

import json

import numpy as np
import pytest

from curricula.experiment_stats import (
    HELPS,
    HURTS,
    NO_CONTROL,
    NO_DIFFERENCE,
    TOO_FEW_SEEDS,
    RunCurve,
    StatisticsError,
    area_under_success,
    bootstrap_difference,
    common_steps,
    compute_statistics,
    read_run_curve,
    verdict,
)


def _run_folder(path, successes, episodes=4, steps=(100, 200, 300, 400)):
    """A run folder whose evaluations.jsonl has ``successes[k]`` of ``episodes`` at ``steps[k]``."""
    path.mkdir(parents=True)
    lines = [json.dumps({"num_timesteps": step, "success_rate": s / episodes, "episodes": episodes,
                         "outcomes": {}, "wall_s": 1.0}) for step, s in zip(steps, successes, strict=False)]
    (path / "evaluations.jsonl").write_text("\n".join(lines) + "\n")
    return path


@pytest.fixture
def experiment_folders(tmp_path):
    """Three arms of two seeds, 4 evaluation episodes each (rates in quarters: every figure exact in binary):
    flat (the control): s0 0, 2, 4 of 4 at 100-300; s1 1, 1, 3.
    reverse: s0 1, 1, 2, 4 (its 400 is past the common steps); s1 1, 1, 2.
    mixed: s0 0, 0, 4; s1 0, 0, 2."""
    runs = {("flat", 0): [0, 2, 4], ("flat", 1): [1, 1, 3], ("reverse", 0): [1, 1, 2, 4], ("reverse", 1): [1, 1, 2],
            ("mixed", 0): [0, 0, 4], ("mixed", 1): [0, 0, 2]}
    curves: dict[str, list[RunCurve]] = {}
    for (arm, seed), successes in runs.items():
        folder = _run_folder(tmp_path / arm / f"s{seed}", successes)
        curves.setdefault(arm, []).append(read_run_curve(folder, seed))
    return curves


def test_a_run_folder_reads_as_its_curve_and_an_empty_one_as_none(tmp_path):
    curve = read_run_curve(_run_folder(tmp_path / "a", [1, 3], episodes=4), seed=7)
    assert curve == RunCurve(7, (100, 200), (0.25, 0.75), (4, 4))
    assert curve.successes_at(200) == (3, 4)
    assert read_run_curve(tmp_path / "missing", 0) is None
    (tmp_path / "empty").mkdir()
    (tmp_path / "empty" / "evaluations.jsonl").write_text("")
    assert read_run_curve(tmp_path / "empty", 0) is None
    (tmp_path / "bad").mkdir()
    (tmp_path / "bad" / "evaluations.jsonl").write_text('{"success_rate": 0.5}\n')
    with pytest.raises(StatisticsError, match="bad/evaluations.jsonl:1: not an evaluation line"):
        read_run_curve(tmp_path / "bad", 0)


def test_only_the_steps_every_run_has_count(experiment_folders):
    everything = [c for curves in experiment_folders.values() for c in curves]
    assert common_steps(everything) == (100, 200, 300)
    # a run evaluated at step 0 (init_from) and one that is not: 0 is not common
    at_zero = RunCurve(0, (0, 100, 200), (0.0, 0.5, 0.5), (4, 4, 4))
    assert common_steps([at_zero, everything[0]]) == (100, 200)
    assert common_steps([]) == ()


def test_the_area_is_the_trapezoid_over_the_span():
    curve = RunCurve(0, (100, 200, 400), (0.0, 0.5, 1.0), (4, 4, 4))
    # (0 + 0.5) / 2 * 100 + (0.5 + 1) / 2 * 200 = 25 + 150 = 175 over a span of 300
    assert area_under_success(curve, (100, 200, 400)) == pytest.approx(175 / 300)
    assert area_under_success(curve, (100, 200)) == 0.25
    assert area_under_success(curve, (400,)) == 1.0


def test_final_success_area_and_differences_of_crafted_arms(experiment_folders):
    stats = compute_statistics(experiment_folders, control="flat", resamples=10_000, seed=0)
    assert stats.common_steps == (100, 200, 300) and stats.final_step == 300 and stats.pending == ()
    flat, reverse, mixed = (stats.arm(label) for label in ("flat", "reverse", "mixed"))
    # flat at 300: 4 + 3 of 8 episodes; Wilson 95 % by hand: centre (0.875 + z^2/16) / (1 + z^2/8) = 0.7533,
    # half-width z sqrt(0.875 * 0.125 / 8 + z^2 / 256) / (1 + z^2/8) = 0.2242
    assert (flat.final_successes, flat.final_episodes, flat.final_success) == (7, 8, 0.875)
    assert flat.final_ci95 == pytest.approx((0.5291, 0.9776), abs=1e-4)
    assert (reverse.final_successes, reverse.final_episodes) == (4, 8)
    assert reverse.final_ci95 == pytest.approx((0.2152, 0.7848), abs=1e-4)
    # areas over 100-300 (span 200): flat s0 (0 + 0.5)/2*100 + (0.5 + 1)/2*100 = 100 -> 0.5; s1 75 -> 0.375;
    # reverse 62.5 -> 0.3125 each; mixed s0 50 -> 0.25, s1 25 -> 0.125
    assert flat.area_per_seed == (0.5, 0.375) and flat.area == 0.4375
    assert reverse.area_per_seed == (0.3125, 0.3125) and mixed.area == 0.1875
    assert flat.final_difference is None and flat.verdict == flat.area_verdict == "control" and flat.is_control
    # reverse: its seeds both 0.5 at 300; the control's resampled means are 1, 0.875 or 0.75 (1/4, 1/2, 1/4), so
    # the differences -0.5, -0.375, -0.25 and the 2.5-97.5 % interval their extremes
    d = reverse.final_difference
    assert (d.value, d.low, d.high, d.verdict) == (-0.375, -0.5, -0.25, HURTS)
    d = reverse.area_difference  # control means 0.5, 0.4375, 0.375 -> -0.1875 ... -0.0625
    assert (d.value, d.low, d.high, d.verdict) == (-0.125, -0.1875, -0.0625, HURTS)
    # mixed: 1 and 0.5 at 300; every pair of extremes has probability 1/16 > 2.5 %: -0.5 ... +0.25 spans 0
    d = mixed.final_difference
    assert (d.value, d.low, d.high, d.verdict) == (-0.125, -0.5, 0.25, NO_DIFFERENCE)
    assert mixed.verdict == NO_DIFFERENCE


def test_the_bootstrap_is_seeded_per_arm_and_the_json_form_is_plain(experiment_folders):
    a = compute_statistics(experiment_folders, control="mixed", resamples=200, seed=3)
    b = compute_statistics({"mixed": experiment_folders["mixed"], "flat": experiment_folders["flat"]},
                           control="mixed", resamples=200, seed=3)
    # the same arm against the same control: the same interval, whichever other arms are compared
    assert a.arm("flat").final_difference == b.arm("flat").final_difference
    as_json = json.loads(json.dumps(a.to_dict()))
    assert as_json["final_step"] == 300 and as_json["control"] == "mixed"
    assert [arm["verdict"] for arm in as_json["arms"]] == [a.arm(x).verdict for x in ("flat", "reverse", "mixed")]
    assert as_json["arms"][0]["final_difference"].keys() == {"value", "low", "high", "verdict"}


def test_one_seed_per_arm_gives_the_difference_itself_and_no_verdict(tmp_path):
    control = [read_run_curve(_run_folder(tmp_path / "c", [0, 1]), 0)]
    better = [read_run_curve(_run_folder(tmp_path / "b", [2, 3]), 0)]
    stats = compute_statistics({"c": control, "b": better}, control="c", resamples=50)
    d = stats.arm("b").final_difference
    assert (d.value, d.low, d.high, d.verdict) == (0.5, 0.5, 0.5, TOO_FEW_SEEDS)
    # a second seed on each side, both apart from the control's: now the interval decides
    control.append(read_run_curve(_run_folder(tmp_path / "c1", [0, 1]), 1))
    better.append(read_run_curve(_run_folder(tmp_path / "b1", [2, 3]), 1))
    d = compute_statistics({"c": control, "b": better}, control="c", resamples=50).arm("b").final_difference
    assert (d.value, d.verdict) == (0.5, HELPS)


def test_arms_without_runs_are_pending_and_bad_inputs_are_refused(experiment_folders):
    stats = compute_statistics({**experiment_folders, "late": []}, control="flat", resamples=10)
    assert stats.pending == ("late",) and [a.label for a in stats.arms] == ["flat", "reverse", "mixed"]
    without_control = compute_statistics({"flat": [], "mixed": experiment_folders["mixed"]}, control="flat")
    mixed = without_control.arm("mixed")
    assert mixed.final_difference is None and (mixed.verdict, mixed.area_verdict) == (NO_CONTROL, NO_CONTROL)
    with pytest.raises(StatisticsError, match="control 'nope' is not one of the arms"):
        compute_statistics(experiment_folders, control="nope")
    with pytest.raises(StatisticsError, match="no run has an evaluation yet"):
        compute_statistics({"flat": []}, control="flat")
    apart = {"a": [RunCurve(0, (100,), (0.5,), (4,))], "b": [RunCurve(0, (200,), (0.5,), (4,))]}
    with pytest.raises(StatisticsError, match="no evaluation step in common"):
        compute_statistics(apart, control="a")
    with pytest.raises(StatisticsError, match="resamples must be >= 1"):
        bootstrap_difference([1.0], [0.0], np.random.default_rng(0), resamples=0)


def test_the_verdict_needs_the_interval_to_exclude_zero():
    assert verdict(0.01, 0.2) == HELPS and verdict(-0.2, -0.01) == HURTS
    assert verdict(0.0, 0.2) == NO_DIFFERENCE and verdict(-0.1, 0.1) == NO_DIFFERENCE
