"""The skill context of a world state, as the agent builds it (shared by the skill tests)."""

from __future__ import annotations

from arena.kinematics import RobotModel
from arena.world import AirHockeyWorld
from control.atacom import AtacomController
from control.puck_filter import PuckFilter
from policies.skill import SkillContext


def skill_context(world: AirHockeyWorld, ctrl: AtacomController, puck: PuckFilter, kin: RobotModel) -> SkillContext:
    """What the agent hands a skill in the world's current state: the observation (fed to ``puck``) and the EE of the
    controller's command state."""
    obs = world.observe(1)
    puck.update(obs[0:2])
    q, dq = ctrl.command_state
    kin.set_state(q)
    return SkillContext(obs=obs, puck=puck, ctrl=ctrl, q=q, dq=dq, ee=kin.ee_position(),
                        ee_velocity=kin.jacobian()[:2, :7] @ dq)
