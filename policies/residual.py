"""Residual skills: a learned correction on top of a state's scripted skill.

A residual checkpoint (``kind: residual`` in its manifest, :mod:`policies.learned`) holds an actor whose action is
added to the scripted skill's action of the same step::

    a = clip(a_scripted + residual_scale * a_residual, -1, 1)

and ``a`` goes through the agent's ATACOM controller like any skill's action. The actor observes what a plain
learned skill observes (the learning layout, then the command observation if it was trained with it) and then
``a_scripted`` (clipped to [-1, 1]), so it knows what it corrects. A residual whose last layer is zero acts
tanh(0) = 0 and plays exactly the script: training (``curricula.residual``) starts at the script's strength.

A version file plays one with the same entry as a plain learned skill, ``learned: {<state>: {checkpoint: DIR,
done_rule: scripted}}``: the manifest's kind decides which plays (:func:`build_learned_skill`). A residual needs the
state's scripted skill for its action, and that skill also says when the residual is done and mid-stroke, so its
entry must say ``done_rule: scripted``.
"""

from __future__ import annotations

from pathlib import Path
from typing import ClassVar

import numpy as np

from control.atacom import AtacomController
from policies.learned import RESIDUAL, LearnedSkill, LearnedSkillParams, read_manifest
from policies.skill import Skill, SkillContext


class ResidualSkill(LearnedSkill):
    """A residual checkpoint's actor correcting the state's scripted skill ``scripted`` (see the module docstring).

    Each step the scripted skill acts on the same context first. Its ATACOM projection stays pending in the
    controller: the controller reuses that solve for the step's action only while the action keeps the rows the
    projection released inside their bounds (``AtacomController._reuse_projection``), so a zero residual sends
    exactly the script's command, where discarding it would solve afresh with another guess of the released rows.
    ``done`` and ``stroke_active`` are the scripted skill's. When the machine enters the state mid-episode, the EE
    velocity it observes is the finite difference from the agent's previous observation, as in the training env.
    """

    kind: ClassVar[str] = RESIDUAL
    continues_velocity: ClassVar[bool] = True

    def __init__(self, name: str, params: LearnedSkillParams, controller: AtacomController, root: Path,
                 scripted: Skill | None = None) -> None:
        if params.done_rule != "scripted":
            raise ValueError(f"learned.{name}: {params.checkpoint} is a residual skill, which plays on the state's "
                             "scripted skill and is done when that skill is: set done_rule: scripted")
        super().__init__(name, params, controller, root, scripted)
        self.residual_scale = float(self.manifest.residual_scale)
        #: what the last :meth:`act` computed: the script's action (clipped) and the actor's observation
        self.last_scripted_action: np.ndarray | None = None
        self.last_observation: np.ndarray | None = None

    def observation(self, ctx: SkillContext, scripted_action: np.ndarray | None = None) -> np.ndarray:
        """The actor's observation of this step when the scripted skill acts ``scripted_action`` in it; changes
        nothing. The scripted action is part of it and only acting computes it, so it must be given."""
        if scripted_action is None:
            raise ValueError("a residual skill's observation ends with the scripted skill's action of the step: "
                             "pass it (the last act's is last_scripted_action)")
        head = self._with_command(self.observer.build(ctx.obs)[0], ctx)
        return self._with_scripted(head, scripted_action)

    @staticmethod
    def _with_scripted(head: np.ndarray, scripted_action: np.ndarray) -> np.ndarray:
        return np.concatenate([head, np.asarray(scripted_action, dtype=np.float32)])

    def act(self, ctx: SkillContext) -> np.ndarray:
        head = self._with_command(self.observer.observe(ctx.obs), ctx)
        self.steps += 1
        scripted = np.clip(np.asarray(self.scripted.act(ctx), dtype=float), -1.0, 1.0)
        self._done = self.scripted.done
        observation = self._with_scripted(head, scripted)
        self.last_scripted_action, self.last_observation = scripted, observation
        return np.clip(scripted + self.residual_scale * self.actor(observation), -1.0, 1.0)


def build_learned_skill(name: str, params: LearnedSkillParams, controller: AtacomController, root: Path,
                        scripted: Skill | None = None) -> LearnedSkill:
    """The skill of a version's ``learned.<name>`` entry: a :class:`ResidualSkill` for a residual checkpoint, a
    :class:`LearnedSkill` for a plain one (the manifest's ``kind``; relative paths from ``root``). ``scripted``:
    the state's scripted skill, needed by ``done_rule: scripted`` and by every residual."""
    kind = read_manifest(params.resolve(root)).kind
    skill_cls = ResidualSkill if kind == RESIDUAL else LearnedSkill
    return skill_cls(name, params, controller, root, scripted)
