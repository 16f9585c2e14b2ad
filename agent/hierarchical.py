"""The hierarchical agent: puck filter -> strategy FSM -> base skill -> shared ATACOM controller -> (2, 7) command.

A challenge-style agent (``reset()``, ``draw_action(obs)`` -> [q; dq] for interpolation order 3) built by
:func:`build_agent` from a version file's ``params``::

    filter:   {key: value}   overrides of control.puck_filter.PuckFilterParams
    strategy: {key: value}   overrides of agent.strategy.StrategyParams
    skills:   {home: {...}, defend: {...}, counter_attack: {...}, hit: {...}, prepare: {...}}
              overrides of each skill's params (policies.home.HomeParams, ...)
    learned:  {<state>: {checkpoint: dir, done_after: s, done_rule: time | scripted}}  (replace a scripted skill
              by a learned actor: a weights-only checkpoint of policies.learned, relative to the project root,
              trained with exactly this agent's atacom_config; the manifest's kind says whether it is a plain
              skill or a residual on the state's scripted skill, policies.residual, which needs done_rule scripted)
    atacom_config: path | {key: value}   (an ATACOM YAML file, or overrides of the agent's ATACOM settings)
    only_tactic: auto | null | <state>   (auto: from env_info["env_name"], like the reference's builder)

Every default is the shipped ``baseline`` version's value, so ``build_agent(env_info)`` (what the evaluation harness
calls) is the baseline and a version file holds only its differences. Every key is validated on load
(:func:`validate_params`: unknown key, wrong type or value outside its rule -> ``ValueError`` naming the key).
"""

from __future__ import annotations

import copy
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np
import yaml

from agent.strategy import STATES, Strategy, StrategyParams
from agent.versions import PROJECT_ROOT
from arena.specs import CONTROL_DT
from control.atacom import AtacomController, load_atacom_config
from control.latency import ObservationDelayEstimator
from control.params import ParamError, from_mapping, markdown_table
from control.puck_filter import X_CENTER, DampingEstimator, PuckFilter, PuckFilterParams
from policies.counter_attack import CounterAttackParams, CounterAttackSkill
from policies.defend import DefendParams, DefendSkill
from policies.geometry import R_CONTACT
from policies.hit import HitParams, HitSkill
from policies.home import HomeParams, HomeSkill
from policies.learned import LearnedSkillParams
from policies.opponent import OpponentTracker
from policies.prepare import PrepareParams, PrepareSkill
from policies.residual import build_learned_skill
from policies.skill import Skill, SkillContext

BASELINE_YAML = Path(__file__).resolve().parent / "versions" / "baseline.yaml"
#: each state's scripted skill and its parameter dataclass
SKILL_CLASSES: dict[str, tuple[type[Skill], type]] = {
    "home": (HomeSkill, HomeParams), "defend": (DefendSkill, DefendParams),
    "counter_attack": (CounterAttackSkill, CounterAttackParams), "hit": (HitSkill, HitParams),
    "prepare": (PrepareSkill, PrepareParams),
}
#: only_tactic "auto": the state each task environment restricts play to (the reference's builder does the same);
#: any other env_name (hit tasks, the tournament) plays the full machine
TASK_TACTICS: dict[str, str] = {"7dof-defend": "defend", "3dof-defend": "defend", "7dof-prepare": "prepare",
                                "3dof-prepare": "prepare", "7dof-counter-attack": "counter_attack",
                                "3dof-counter-attack": "counter_attack"}
#: the agent's ATACOM settings over the shipped defaults: the stroke at a puck near the centre line is not braked
#: from x = 1.1 m on; the EE box rows' viability gain is 20 /s, since with 4 /s the joint-space projection turns the
#: x speed the ee_x_lower row withholds into y near the base, and pushes toward our end miss (docs/agent.md)
ATACOM_OVERRIDES: Mapping[str, Any] = MappingProxyType({"ee_x_upper": 1.45, "zeta_ee": 20.0})


def agent_atacom_overrides(overrides: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """The agent's ATACOM overrides of the shipped defaults (``ATACOM_OVERRIDES``) updated by ``overrides``: what a
    mapping means as a version's ``atacom_config`` and as a training config's ``atacom``, so that a skill trained
    with no ``atacom`` key plays through the default agent's controller."""
    return {**ATACOM_OVERRIDES, **(overrides or {})}

ONLY_TACTIC_CHOICES = ("auto", *STATES[1:])
TOP_KEYS = ("filter", "strategy", "skills", "learned", "atacom_config", "only_tactic")


@dataclass(frozen=True)
class AgentParams:
    """The complete, validated params of a hierarchical agent (see the module docstring)."""

    filter: PuckFilterParams = field(default_factory=PuckFilterParams)
    strategy: StrategyParams = field(default_factory=StrategyParams)
    #: every state's scripted skill params (a learned skill replaces its state's skill)
    skills: Mapping[str, Any] = field(default_factory=lambda: MappingProxyType(
        {state: params_cls() for state, (_, params_cls) in SKILL_CLASSES.items()}))
    learned: Mapping[str, LearnedSkillParams] = field(default_factory=lambda: MappingProxyType({}))
    #: an ATACOM YAML path, or the overrides of the shipped ATACOM defaults
    atacom_config: str | Mapping[str, Any] = field(default_factory=lambda: ATACOM_OVERRIDES)
    #: "auto" (from env_info["env_name"], see TASK_TACTICS), None (full machine) or a state: home + that state
    only_tactic: str | None = "auto"


def resolve_only_tactic(only_tactic: str | None, env_info: Mapping[str, Any]) -> str | None:
    """The state play is restricted to: "auto" picks it from ``env_info["env_name"]`` (defend, prepare and
    counter-attack tasks), None is the full machine, a state name forces it."""
    if only_tactic == "auto":
        return TASK_TACTICS.get(str(env_info.get("env_name", "")))
    return only_tactic


def parameter_tables() -> str:
    """The Markdown tables of every section's parameters, made from the dataclasses (docs/agent.md holds them)."""
    sections = [PuckFilterParams, StrategyParams, *(params_cls for _, params_cls in SKILL_CLASSES.values()),
                LearnedSkillParams]
    return "\n\n".join(markdown_table(cls) for cls in sections)


def baseline_params() -> dict[str, Any]:
    """The shipped baseline version file's params (what it sets beyond the defaults)."""
    raw = yaml.safe_load(BASELINE_YAML.read_text())
    return copy.deepcopy(raw.get("params") or {})


def _section(params: Mapping[str, Any], key: str) -> Mapping[str, Any]:
    value = params.get(key)
    if value is None:
        return {}
    if not isinstance(value, Mapping):
        raise ParamError(f"parameter '{key}' must be a mapping, got {value!r}")
    return value


def validate_params(params: Mapping[str, Any]) -> AgentParams:
    """A version file's params (only what differs from the defaults) as complete :class:`AgentParams`; unknown
    key, wrong type or a value outside its rule -> ``ValueError`` naming the key."""
    if not isinstance(params, Mapping):
        raise ParamError(f"agent params must be a mapping, got {params!r}")
    unknown = sorted(set(params) - set(TOP_KEYS))
    if unknown:
        raise ParamError(f"unknown parameter {unknown[0]!r}; valid: {list(TOP_KEYS)}")
    skills = dict(AgentParams().skills)
    for state, values in _section(params, "skills").items():
        if state not in SKILL_CLASSES:
            raise ParamError(f"unknown parameter 'skills.{state}'; valid: {list(SKILL_CLASSES)}")
        skills[state] = from_mapping(SKILL_CLASSES[state][1], values)
    learned = {}
    for state, values in _section(params, "learned").items():
        if state not in SKILL_CLASSES:
            raise ParamError(f"unknown parameter 'learned.{state}'; valid: {list(SKILL_CLASSES)}")
        try:
            learned[state] = from_mapping(LearnedSkillParams, values, f"learned.{state}")
        except ParamError as exc:  # the dataclass names its fields generically: name the state
            raise ParamError(str(exc).replace("learned.<state>", f"learned.{state}")) from None
    cfg = params.get("atacom_config", ATACOM_OVERRIDES)
    if isinstance(cfg, Mapping):
        cfg = MappingProxyType(agent_atacom_overrides(cfg))
        try:  # validated now, so that a bad key fails at load with the key's name
            load_atacom_config(None, **cfg)
        except (TypeError, ValueError) as exc:
            raise ParamError(f"parameter 'atacom_config': {exc}") from None
    elif not isinstance(cfg, str) or not cfg:
        raise ParamError(f"parameter 'atacom_config' must be a path or a mapping of overrides, got {cfg!r}")
    only = params.get("only_tactic", "auto")
    if only is not None and only not in ONLY_TACTIC_CHOICES:
        raise ParamError(f"parameter 'only_tactic' must be null or one of {list(ONLY_TACTIC_CHOICES)}, got {only!r}")
    return AgentParams(filter=from_mapping(PuckFilterParams, _section(params, "filter")),
                       strategy=from_mapping(StrategyParams, _section(params, "strategy")),
                       skills=MappingProxyType(skills), learned=MappingProxyType(learned), atacom_config=cfg,
                       only_tactic=only)


def scripted_skill(state: str, params: AgentParams) -> Skill:
    """The scripted skill of ``state`` with the version's params; a block-and-shoot counter-attack gets its own
    scripted defend and hit with the version's ``skills.defend`` / ``skills.hit`` params."""
    skill_cls, _ = SKILL_CLASSES[state]
    if state == "counter_attack":
        return CounterAttackSkill(params.skills[state], block=DefendSkill(params.skills["defend"]),
                                  shoot=HitSkill(params.skills["hit"]))
    return skill_cls(params.skills[state])


class HierarchicalAgent:
    """Challenge-style agent: the strategy picks a skill each step, the skill's ATACOM action becomes the command."""

    def __init__(self, env_info: dict, params: AgentParams | None = None) -> None:
        params = params or AgentParams()
        self.params = params
        robot = env_info["robot"]
        if robot["n_joints"] != 7:
            raise ValueError("the hierarchical agent is written for the iiwa14")
        self.q_ids = list(env_info["joint_pos_ids"])
        self.dq_ids = list(env_info["joint_vel_ids"])
        self.opp_ids = list(env_info.get("opponent_ee_ids") or [])
        # index arrays: fancy indexing with a list converts the list on every call
        self._q_index = np.array(self.q_ids, dtype=np.intp)
        self._dq_index = np.array(self.dq_ids, dtype=np.intp)
        self._opp_index = np.array(self.opp_ids[:2], dtype=np.intp)
        cfg = params.atacom_config
        self.ctrl = AtacomController("iiwa14", load_atacom_config(None, **cfg) if isinstance(cfg, Mapping)
                                     else load_atacom_config(cfg))
        f = params.filter
        #: the observation delay measured from the agent's own joints (None: latency_steps as configured)
        self.latency = ObservationDelayEstimator() if f.estimate_latency else None
        self.filter = PuckFilter(f)
        #: online estimate of the puck's damping (the model gap of the noisy profile), fed to the filter's model
        self.damping = DampingEstimator(f.damping, f.position_std) if f.estimate_damping else None
        self.strategy = Strategy(params.strategy, f.model, resolve_only_tactic(params.only_tactic, env_info))
        self.skills: dict[str, Skill] = {}
        for state in SKILL_CLASSES:
            if state in params.learned:
                # refused here (CheckpointError) unless made for this state, robot and ATACOM config; the scripted
                # skill decides when it is done if the version asks for it (done_rule: scripted), and a residual
                # checkpoint corrects its action
                learned = params.learned[state]
                scripted = scripted_skill(state, params) if learned.done_rule == "scripted" else None
                self.skills[state] = build_learned_skill(state, learned, self.ctrl, PROJECT_ROOT, scripted)
            else:
                self.skills[state] = scripted_skill(state, params)
        for skill in self.skills.values():
            skill.bind(self.ctrl)
        #: state sequence of the episode (for traces and tests)
        self.trace: list[str] = []
        #: the ATACOM action of the last draw_action (what the skill handed the controller; recorded by warm starts)
        self.last_action: np.ndarray | None = None
        #: the opponent's observed EE history (the hit skill times its shot against it)
        self.opponent = OpponentTracker()
        #: called with the controller after the skill acted and before the controller steps (its command state and
        #: the projection the skill left pending): a residual's training env steps from exactly there
        #: (curricula.residual.ResidualAction)
        self.before_step: Callable[[AtacomController], None] | None = None
        self.reset()

    def reset(self) -> None:
        self.filter.reset()
        if self.damping is not None:
            self.damping.reset()
            self.filter.set_damping(self.damping.nominal)
        self.strategy.reset()
        self.active: Skill = self.skills["home"]
        self._fresh = True
        self.steps = 0
        self.side_timer = 0.0
        self._side: int | None = None
        self.trace = []
        self.last_action = None
        self._previous_obs: np.ndarray | None = None
        self.opponent.reset()
        if self.latency is not None:
            self.latency.reset()  # the filter keeps the delay found so far: the arena does not change

    def _context(self, obs: np.ndarray) -> SkillContext:
        q, dq = self.ctrl.command_state
        # the controller's row kinematics at its command state: the skill's projection reuses them
        pos, jac, _ = self.ctrl.rows.cartesian(q, dq)
        ee = pos[0].copy()
        ee_vel = jac[0][:2] @ dq
        opp = obs[self._opp_index] if self.opp_ids else None
        return SkillContext(obs=obs, puck=self.filter, ctrl=self.ctrl, q=q, dq=dq, ee=ee, ee_velocity=ee_vel,
                            time=self.steps * CONTROL_DT, side_timer=self.side_timer, opponent_ee=opp,
                            extra={"opponent": self.opponent, "previous_obs": self._previous_obs})

    def draw_action(self, obs: np.ndarray) -> np.ndarray:
        obs = np.asarray(obs, dtype=float)
        q_obs, dq_obs = obs[self._q_index], obs[self._dq_index]
        if self._fresh:
            self.ctrl.reset(q_obs, dq_obs)
            self._fresh = False
        if self.latency is not None:
            delay = self.latency.observe(q_obs)
            if delay is not None:
                self.filter.latency_steps = delay
        jumps = self.filter.jumps
        self.filter.update(obs[0:2])
        pos, vel = self.filter.state()
        side = 0 if pos[0] < X_CENTER else 1
        if side != self._side:
            self._side, self.side_timer = side, 0.0
        else:
            self.side_timer += CONTROL_DT
        ctx = self._context(obs)
        # the opponent's observed position is as old as the puck's
        self.opponent.latency = self.filter.latency_steps * CONTROL_DT
        self.opponent.update(ctx.time, ctx.opponent_ee)
        if self.damping is not None:
            c = self.damping.update(obs[0:2], (ctx.ee, ctx.opponent_ee), R_CONTACT,
                                    contact=self.filter.jumps != jumps)
            if c != self.filter.model.damping:
                self.filter.set_damping(c)
        previous = self.strategy.state
        state = self.strategy.update(pos, vel, self.side_timer, self.active.done, self.active.stroke_active)
        if state != previous or self.steps == 0:
            self.active = self.skills[state]
            self.active.start(ctx)
        self.trace.append(state)
        action = self.active.act(ctx)
        self.last_action = action
        self.steps += 1
        if self.before_step is not None:
            self.before_step(self.ctrl)
        self._previous_obs = obs.copy()
        command = self.ctrl.step(action, q_obs, dq_obs)
        if self.latency is not None:
            self.latency.record_command(command[0])
        return command


def build_agent(env_info: dict, **params: Any) -> HierarchicalAgent:
    """Agent factory (``agent.hierarchical:build_agent``): the defaults (the baseline) updated by ``params`` (a
    version file's params), validated."""
    return HierarchicalAgent(env_info, validate_params(params))
