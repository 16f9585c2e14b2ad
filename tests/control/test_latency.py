"""The observation delay estimator: synthetic command/observation streams with a known lag, and the agent in the
arena (ideal: no delay; noisy: one step)."""

from __future__ import annotations

import numpy as np
import pytest

from agent.hierarchical import build_agent
from arena.world import AirHockeyWorld
from control.latency import ObservationDelayEstimator


def _stream(lag: int, steps: int, moving: bool = True, noise: float = 0.002, seed: int = 0) -> int | None:
    rng = np.random.default_rng(seed)
    est = ObservationDelayEstimator()
    commands = [np.zeros(7)] * 4
    for k in range(steps):
        # the observed joints: the command of `lag` steps ago plus tracking error
        est.observe(commands[-1 - lag] + rng.normal(0.0, noise, 7))
        step = 0.02 * np.sin(0.1 * k + np.arange(7)) if moving else np.zeros(7)
        commands.append(commands[-1] + step)
        est.record_command(commands[-1])
    return est.estimate


@pytest.mark.parametrize("lag", [0, 1, 2, 3])
def test_finds_the_lag_of_a_moving_arm(lag: int) -> None:
    assert _stream(lag, 40) == lag


def test_no_estimate_without_motion_or_evidence() -> None:
    assert _stream(1, 200, moving=False) is None
    assert _stream(1, 5) is None  # fewer than min_samples moving steps
    # tracking error as large as a step's motion: no lag stands out
    assert _stream(1, 40, noise=0.05) is None


def test_reset_forgets_the_evidence_and_bad_arguments_are_refused() -> None:
    est = ObservationDelayEstimator(min_samples=3)
    q = np.zeros(7)
    for _ in range(10):
        est.observe(q)
        q = q + 0.01
        est.record_command(q)
    assert est.estimate is not None
    samples = est.samples
    est.observe(np.full(7, np.nan))  # skipped
    assert est.samples == samples and est.estimate is not None
    est.reset()
    assert est.estimate is None and est.samples == 0
    with pytest.raises(ValueError):
        ObservationDelayEstimator(ratio=1.5)


@pytest.mark.parametrize(("realism", "delay"), [("ideal", 0), ("noisy", 1)])
def test_the_agent_measures_the_arena_delay(realism: str, delay: int) -> None:
    world = AirHockeyWorld("iiwa14", 1, realism=realism, seed=2)
    world.reset(puck_position=(-0.5, 0.15), puck_velocity=(0.0, 0.0, 0.0))  # the hit skill walks the arm to it
    agent = build_agent(world.env_info(1))  # baseline: estimate_latency on, latency_steps 0 until measured
    agent.reset()
    for _ in range(60):
        world.step([agent.draw_action(world.observe(1))])
    assert agent.latency is not None and agent.latency.estimate == delay
    assert agent.filter.latency_steps == delay
    assert agent.opponent.latency == pytest.approx(delay * 0.02)
