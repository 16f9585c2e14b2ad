"""The scripted skills' planners, tested on the puck model (the full skills play in test_hierarchical.py)."""

from __future__ import annotations

import numpy as np
import pytest

from agent.puck_filter import rollout_many
from policies.scripted import R_CONTACT, PrepareSkill, in_reach


@pytest.mark.parametrize("puck", [(1.0, 0.45), (1.1, -0.42), (0.62, 0.3), (0.6, -0.2), (1.2, 0.40)])
def test_prepare_plan_is_reachable_and_ends_in_the_zone(puck: tuple[float, float]) -> None:
    skill = PrepareSkill()
    p = np.array(puck)
    d, speed = skill.plan(p)
    assert abs(float(np.linalg.norm(d)) - 1.0) < 1e-9 and speed in PrepareSkill.SPEEDS
    assert in_reach(p - d * (R_CONTACT + 0.02))
    # the nominal outcome of the chosen push succeeds on the model
    ps, vs = rollout_many(p[None], (d * speed)[None], skill.horizon)
    assert skill._successes(ps, vs)[0]


def test_prepare_success_test_rejects_fast_crossings_and_lost_pucks() -> None:
    skill = PrepareSkill()
    starts = np.array([[1.0, 0.3], [1.0, 0.3], [1.0, 0.3], [1.0, 0.2]])
    velocities = np.array([[0.0, -0.5], [0.4, -0.5], [0.0, -0.01], [1.5, 0.0]])
    ps, vs = rollout_many(starts, velocities, 4.0)
    # straight across y = 0: success; crossing while moving to the centre line at 0.3 m/s: no; almost at rest
    # inside the zone: success; shot over the centre line: no
    assert skill._successes(ps, vs).tolist() == [True, False, True, False]
