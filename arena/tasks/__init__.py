"""Single-robot task environments; importing this package registers the Gymnasium ids (and does nothing else).

``gymnasium.make("AirHockey/Defend-v0", robot="iiwa14", observation="learning")`` takes the raw joint command;
``control.atacom.envs.AtacomAction`` wraps it for the ATACOM action space of the learners. See docs/tasks.md for the
ids, kwargs, ranges interface, rewards and success tests.
"""

from __future__ import annotations

from gymnasium.envs.registration import register, registry

from arena.tasks.ranges import InitialState, TaskRanges, default_ranges

#: Gymnasium id -> entry point
TASK_IDS: dict[str, str] = {
    "AirHockey/Hit-v0": "arena.tasks.tasks:HitEnv",
    "AirHockey/Defend-v0": "arena.tasks.tasks:DefendEnv",
    "AirHockey/Prepare-v0": "arena.tasks.tasks:PrepareEnv",
    "AirHockey/CounterAttack-v0": "arena.tasks.tasks:CounterAttackEnv",
}
#: short task names (as used by arena.tasks.evaluation) -> Gymnasium id
TASK_NAMES: dict[str, str] = {"hit": "AirHockey/Hit-v0", "defend": "AirHockey/Defend-v0",
                              "prepare": "AirHockey/Prepare-v0", "counter_attack": "AirHockey/CounterAttack-v0"}

for _id, _entry in TASK_IDS.items():
    if _id not in registry:
        # max_episode_steps is left out: the env truncates at its own horizon (500 steps, as the reference)
        register(id=_id, entry_point=_entry)

__all__ = ["TASK_IDS", "TASK_NAMES", "InitialState", "TaskRanges", "default_ranges"]
