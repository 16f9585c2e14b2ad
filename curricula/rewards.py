"""The seed's reward stages as importance coefficients of a task env's reward features.

The seed trained in three reward steps (prior art, ``curriculum_learning_step1/2/3``):

1. the shaped outcome alone: every default-weighted feature of the task except a conceded-goal feature;
2. plus the conceded-goal penalty (``counter_conceded``, ``defend_conceded``);
3. plus the constraint term. The seed used the constraint slack weighted by penalty points; our task envs give
   ``constraint``, minus the penalty points (end-effector and link 3, joint position 2, joint velocity 1) of the
   constraint kinds violated in the step, which carries the same 3 / 2 / 1 weighting on violations.

The weights returned here are raw; the task env normalises them to ``sum c^2 = 1``.
"""

from __future__ import annotations

from collections.abc import Mapping

from curricula.schedule import REWARD_STAGES

#: features that are the conceded-goal penalty of a task (added in stage 2)
CONCEDED_FEATURES = ("counter_conceded", "defend_conceded")
#: the constraint feature (added in stage 3)
CONSTRAINT_FEATURE = "constraint"
#: stage 3's raw weight of the constraint feature, beside the raw weight 1 of each default feature
DEFAULT_CONSTRAINT_WEIGHT = 1.0


def stage_weights(features: tuple[str, ...], default_weights: Mapping[str, float], stage: int,
                  constraint_weight: float = DEFAULT_CONSTRAINT_WEIGHT) -> dict[str, float]:
    """The raw reward weights of reward stage ``stage`` (1, 2, 3) for a task with ``features`` and
    ``default_weights`` (a task env class's ``features`` / ``default_weights``)."""
    if stage not in REWARD_STAGES:
        raise ValueError(f"reward stage must be one of {REWARD_STAGES}, got {stage!r}")
    if not constraint_weight >= 0.0:
        raise ValueError(f"constraint_weight must be >= 0, got {constraint_weight!r}")
    weights = {name: float(w) for name, w in default_weights.items()
               if name not in CONCEDED_FEATURES and name != CONSTRAINT_FEATURE}
    if not any(weights.values()):
        raise ValueError(f"stage 1 of a task with default weights {dict(default_weights)} weights no feature")
    if stage >= 2:
        weights.update({name: float(default_weights.get(name, 1.0)) for name in CONCEDED_FEATURES
                        if name in features})
    if stage >= 3 and CONSTRAINT_FEATURE in features and constraint_weight > 0.0:
        weights[CONSTRAINT_FEATURE] = float(constraint_weight)
    return weights
