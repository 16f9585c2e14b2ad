"""ATACOM in the arena: uniform random actions through the controller must cost no penalty points.

50 episodes x 500 steps (the challenge horizon) from the initial pose in AirHockeyWorld('iiwa14', 1), with the
arena's own accounting (PenaltyAccount fed with world.constraint_worst each step). The EE must also cover a real
part of the half table, so that "safe" does not mean "frozen".
"""

from __future__ import annotations

import numpy as np
import pytest

from arena.penalties import PenaltyAccount
from arena.world import AirHockeyWorld
from control.atacom import AtacomController, load_atacom_config

EPISODES = 50
STEPS = 500
CELL = 0.02
X_RANGE = (0.58, 1.51)
Y_BOUND = 0.47
#: measured 0.454 m^2 (seed 0, shipped config); the reachable part of the half table inside the margins and the
#: x <= 1.3 row is a 0.70 x 0.90 m box (0.63 m^2), minus what the arm cannot reach at table height
MIN_AREA_M2 = 0.4


@pytest.mark.slow
def test_random_actions_cost_no_penalty_and_cover_the_table() -> None:
    world = AirHockeyWorld("iiwa14", 1)
    ctrl = AtacomController("iiwa14", load_atacom_config())
    account = PenaltyAccount()
    rng = np.random.default_rng(0)
    cells: set[tuple[int, int]] = set()
    for _ in range(EPISODES):
        world.reset()
        q, dq = world.joint_state(1)
        ctrl.reset(q, dq)
        for _ in range(STEPS):
            command = ctrl.step(rng.uniform(-1.0, 1.0, ctrl.action_dim), q, dq)
            world.step([command])
            q, dq = world.joint_state(1)
            account.record_step(world.constraint_worst(1))
            x, y, _ = world.ee_position(1)
            if X_RANGE[0] <= x <= X_RANGE[1] and abs(y) < Y_BOUND:
                cells.add((int((x - X_RANGE[0]) // CELL), int((y + Y_BOUND) // CELL)))
        account.end_episode()
    area = len(cells) * CELL * CELL
    report = account.report()
    print(f"penalty points {account.total_points}, covered area {area:.3f} m^2, "
          f"worst {({k: v['worst_value'] for k, v in report['kinds'].items()})}, warnings {ctrl.warnings}")
    assert account.episodes == EPISODES
    assert account.total_points == 0.0, report
    assert ctrl.warnings["nonfinite_command"] == 0
    assert area > MIN_AREA_M2, area
