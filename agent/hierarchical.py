"""The hierarchical agent: puck filter -> strategy FSM -> base skill -> shared ATACOM controller -> (2, 7) command.

A challenge-style agent (``reset()``, ``draw_action(obs)`` -> [q; dq] for interpolation order 3) built by
:func:`build_agent` from a version file's ``params``::

    filter:   {position_std, accel_std, latency_steps, gate_sigma, damping, restitution_normal, restitution_tangent,
               estimate_damping, estimate_latency}
    strategy: {see agent.strategy.DEFAULTS}
    skills:   {home: {...}, defend: {...}, counter_attack: {...}, hit: {...}, prepare: {...}}  (scripted kwargs)
    learned:  {<state>: {checkpoint: path, done_after: s}}  (replace a scripted skill by an SB3 SAC policy)
    atacom_config: null | path | {key: value}   (overrides of the shipped ATACOM defaults)

Missing keys take the shipped ``baseline`` version's values (agent/versions/baseline.yaml): the evaluation harness
calls ``build_agent(env_info)`` without keyword arguments. Every key is validated (:func:`validate_params`).
"""

from __future__ import annotations

import copy
import inspect
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from agent.strategy import Strategy, validate_strategy_params
from arena.specs import CONTROL_DT
from control.atacom import AtacomController, load_atacom_config
from control.latency import ObservationDelayEstimator
from control.puck_filter import X_CENTER, DampingEstimator, PuckFilter, PuckModel
from policies import scripted
from policies.skill import LearnedSkill, Skill, SkillContext

BASELINE_YAML = Path(__file__).resolve().parent / "versions" / "baseline.yaml"
SKILL_CLASSES: dict[str, type[Skill]] = {
    "home": scripted.HomeSkill, "defend": scripted.DefendSkill, "counter_attack": scripted.CounterAttackSkill,
    "hit": scripted.HitSkill, "prepare": scripted.PrepareSkill,
}
FILTER_KEYS: dict[str, tuple[type, float, float]] = {
    "position_std": (float, 1e-5, 0.05), "accel_std": (float, 0.0, 50.0), "latency_steps": (int, 0, 5),
    "gate_sigma": (float, 1.0, 100.0), "damping": (float, 0.0, 5.0), "restitution_normal": (float, 0.0, 1.0),
    "restitution_tangent": (float, 0.0, 1.0), "estimate_damping": (bool, 0, 1), "estimate_latency": (bool, 0, 1),
}
TOP_KEYS = {"filter", "strategy", "skills", "learned", "atacom_config", "only_tactic"}


def _check_number(name: str, value: Any, kind: type, lo: float, hi: float) -> Any:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or (kind is int and not isinstance(value, int)):
        raise ValueError(f"parameter {name!r} must be {'an integer' if kind is int else 'a number'}, got {value!r}")
    if not (lo <= value <= hi) or not np.isfinite(value):
        raise ValueError(f"parameter {name!r} must be in [{lo}, {hi}], got {value!r}")
    return value


def _skill_kwargs(state: str) -> dict[str, Any]:
    sig = inspect.signature(SKILL_CLASSES[state].__init__)
    return {k: v.default for k, v in sig.parameters.items() if k != "self"}


def baseline_params() -> dict[str, Any]:
    """The shipped baseline version's params (the defaults of every key)."""
    raw = yaml.safe_load(BASELINE_YAML.read_text())
    return copy.deepcopy(raw.get("params") or {})


def _merge(base: dict[str, Any], over: dict[str, Any]) -> dict[str, Any]:
    out = copy.deepcopy(base)
    for k, v in over.items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = _merge(out[k], v)
        else:
            out[k] = copy.deepcopy(v)
    return out


def validate_params(params: dict[str, Any]) -> dict[str, Any]:
    """Check every key, type and range (ValueError naming the key); returns the complete, validated params."""
    if not isinstance(params, dict):
        raise ValueError("agent params must be a mapping")
    unknown = set(params) - TOP_KEYS
    if unknown:
        raise ValueError(f"unknown parameter {sorted(unknown)[0]!r}; valid: {sorted(TOP_KEYS)}")
    out: dict[str, Any] = {}
    flt = params.get("filter") or {}
    if not isinstance(flt, dict):
        raise ValueError("parameter 'filter' must be a mapping")
    out["filter"] = {}
    for k, v in flt.items():
        if k not in FILTER_KEYS:
            raise ValueError(f"unknown parameter 'filter.{k}'; valid: {sorted(FILTER_KEYS)}")
        if FILTER_KEYS[k][0] is bool:
            if not isinstance(v, bool):
                raise ValueError(f"parameter 'filter.{k}' must be true or false, got {v!r}")
            out["filter"][k] = v
        else:
            out["filter"][k] = _check_number(f"filter.{k}", v, *FILTER_KEYS[k])
    strat = params.get("strategy") or {}
    if not isinstance(strat, dict):
        raise ValueError("parameter 'strategy' must be a mapping")
    out["strategy"] = validate_strategy_params(strat)
    skills = params.get("skills") or {}
    if not isinstance(skills, dict):
        raise ValueError("parameter 'skills' must be a mapping")
    out["skills"] = {}
    for state, kwargs in skills.items():
        if state not in SKILL_CLASSES:
            raise ValueError(f"unknown parameter 'skills.{state}'; valid: {sorted(SKILL_CLASSES)}")
        if not isinstance(kwargs, dict):
            raise ValueError(f"parameter 'skills.{state}' must be a mapping")
        defaults = _skill_kwargs(state)
        for k, v in kwargs.items():
            name = f"skills.{state}.{k}"
            if k not in defaults:
                raise ValueError(f"unknown parameter {name!r}; valid: {sorted(defaults)}")
            if isinstance(defaults[k], bool):
                if not isinstance(v, bool):
                    raise ValueError(f"parameter {name!r} must be a bool, got {v!r}")
            else:
                _check_number(name, v, float, -10.0, 60.0)  # speeds, distances, gains and times (s)
                if v < 0 and k not in ("y_home",):
                    raise ValueError(f"parameter {name!r} must be >= 0, got {v!r}")
        out["skills"][state] = dict(kwargs)
    learned = params.get("learned") or {}
    if not isinstance(learned, dict):
        raise ValueError("parameter 'learned' must be a mapping")
    out["learned"] = {}
    for state, spec in learned.items():
        if state not in SKILL_CLASSES:
            raise ValueError(f"unknown parameter 'learned.{state}'; valid: {sorted(SKILL_CLASSES)}")
        if not isinstance(spec, dict) or not isinstance(spec.get("checkpoint"), str):
            raise ValueError(f"parameter 'learned.{state}' needs a 'checkpoint' path string")
        extra = set(spec) - {"checkpoint", "done_after"}
        if extra:
            raise ValueError(f"unknown parameter 'learned.{state}.{sorted(extra)[0]}'")
        if "done_after" in spec:
            _check_number(f"learned.{state}.done_after", spec["done_after"], float, 0.02, 60.0)
        out["learned"][state] = dict(spec)
    cfg = params.get("atacom_config")
    if isinstance(cfg, dict):
        try:  # validated now, so that a bad key fails at load with the key's name
            load_atacom_config(None, **cfg)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"parameter 'atacom_config': {exc}") from None
        cfg = dict(cfg)
    elif cfg is not None and not isinstance(cfg, str):
        raise ValueError(f"parameter 'atacom_config' must be null, a path or a mapping of overrides, got {cfg!r}")
    out["atacom_config"] = cfg
    only = params.get("only_tactic")
    if only is not None and only not in SKILL_CLASSES:
        raise ValueError(f"parameter 'only_tactic' must be null or one of {sorted(SKILL_CLASSES)}, got {only!r}")
    out["only_tactic"] = only
    return out


class HierarchicalAgent:
    """Challenge-style agent: the strategy picks a skill each step, the skill's ATACOM action becomes the command."""

    def __init__(self, env_info: dict, params: dict[str, Any]) -> None:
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
        cfg = params.get("atacom_config")
        self.ctrl = AtacomController("iiwa14", load_atacom_config(None, **cfg) if isinstance(cfg, dict)
                                     else load_atacom_config(cfg))
        f = dict(params["filter"])
        model = PuckModel(damping=f.pop("damping", 0.5), restitution_normal=f.pop("restitution_normal", 0.76),
                          restitution_tangent=f.pop("restitution_tangent", 0.84))
        estimate_damping = bool(f.pop("estimate_damping", False))
        #: the observation delay measured from the agent's own joints (None: latency_steps as configured)
        self.latency = ObservationDelayEstimator() if f.pop("estimate_latency", False) else None
        self.filter = PuckFilter(model=model, **f)
        #: online estimate of the puck's damping (the model gap of the noisy profile), fed to the filter's model
        self.damping = (DampingEstimator(model.damping, float(np.sqrt(self.filter.R[0, 0])))
                        if estimate_damping else None)
        self.strategy = Strategy(params["strategy"], model, params.get("only_tactic"))
        self.skills: dict[str, Skill] = {}
        for state, cls in SKILL_CLASSES.items():
            if state in params["learned"]:
                spec = params["learned"][state]
                self.skills[state] = LearnedSkill(state, spec["checkpoint"], spec.get("done_after", 2.0))
            else:
                self.skills[state] = cls(**params["skills"].get(state, {}))
        #: state sequence of the episode (for traces and tests)
        self.trace: list[str] = []
        #: the opponent's observed EE history (the hit skill times its shot against it)
        self.opponent = scripted.OpponentTracker()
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
                            extra={"opponent": self.opponent})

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
            c = self.damping.update(obs[0:2], (ctx.ee, ctx.opponent_ee), scripted.R_CONTACT,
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
        self.steps += 1
        command = self.ctrl.step(action, q_obs, dq_obs)
        if self.latency is not None:
            self.latency.record_command(command[0])
        return command


def build_agent(env_info: dict, **params: Any) -> HierarchicalAgent:
    """Agent factory (``agent.hierarchical:build_agent``): baseline params updated by ``params``, validated."""
    merged = _merge(baseline_params(), params)
    return HierarchicalAgent(env_info, validate_params(merged))


def build_aggressive(env_info: dict, **params: Any) -> HierarchicalAgent:
    """The ``aggressive`` version's params (for the evaluation harness, which passes no keyword arguments)."""
    raw = yaml.safe_load((BASELINE_YAML.parent / "aggressive.yaml").read_text())
    merged = _merge(_merge(baseline_params(), raw.get("params") or {}), params)
    return HierarchicalAgent(env_info, validate_params(merged))


def build_defend_only(env_info: dict, **params: Any) -> HierarchicalAgent:
    """Baseline restricted to home + defend (the reference evaluates its defend env with ``only_tactic``)."""
    return build_agent(env_info, **_merge(params, {"only_tactic": "defend"}))


def build_prepare_only(env_info: dict, **params: Any) -> HierarchicalAgent:
    """Baseline restricted to home + prepare (the reference's ``only_tactic`` for its prepare env)."""
    return build_agent(env_info, **_merge(params, {"only_tactic": "prepare"}))
