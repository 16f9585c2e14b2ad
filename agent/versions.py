"""Agent versions: named, versioned tournament participants described in YAML (one registry, one format).

A version file (``agent/versions/<name>.yaml``)::

    name: guard                    # unique, [a-z0-9_-]
    version: 1                     # a positive integer, bumped when behaviour changes
    description: Guards its goal line
    factory: agent.simple:build_goal_guard   # module:function(env_info, **params) -> challenge-style agent
    interpolation_order: 3         # the command format the agent emits ([q; dq], docs/tournament.md)
    params: {line_x: 0.70}         # keyword arguments of the factory (strategy thresholds, skills, ...)
    checkpoints:                   # files the agent loads, verified by sha256 before a game
      - {path: policies/checkpoints/defend/manifest.json, sha256: 3f...}

Checkpoint paths are resolved from the project root. A hierarchical version's learned skill
(``params: {learned: {defend: {checkpoint: policies/checkpoints/defend}}}``, a weights-only checkpoint directory of
``policies.learned``) must have its directory's ``manifest.json`` listed under ``checkpoints``: the manifest holds
the sha256 of the weights, and :meth:`AgentVersion.verify_checkpoints` checks both before a game.

The checkpoint's manifest says which kind of skill plays (``policies.residual``): a plain learned skill, or a
residual on the state's scripted skill, whose entry must say ``done_rule: scripted``
(``learned: {hit: {checkpoint: policies/checkpoints/hit, done_rule: scripted}}``). A residual corrects a state's
script, so only the hierarchical agent plays one; ``verify_checkpoints`` refuses it elsewhere.

A participant can also be given as ``module:function`` (an agent written for the reference framework's
``build_agent(env_info, **kwargs)`` interface) or as a path to a version file outside the registry.
"""

from __future__ import annotations

import hashlib
import os
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from arena.control import INTERPOLATION_ORDERS
from arena.yaml_files import read_yaml
from control.params import ParamError, from_mapping
from policies.learned import (
    MANIFEST_FILE,
    RESIDUAL,
    CheckpointError,
    LearnedSkillParams,
    SkillManifest,
    read_checkpoint,
)

REGISTRY_DIR = Path(__file__).resolve().parent / "versions"
PROJECT_ROOT = Path(__file__).resolve().parent.parent
_NAME = re.compile(r"^[a-z0-9][a-z0-9_-]*$")
_KEYS = {"name", "version", "description", "factory", "interpolation_order", "params", "checkpoints"}
#: the factory whose params may name learned skills (``params.learned.<state>.checkpoint``)
HIERARCHICAL_FACTORY = "agent.hierarchical:build_agent"
#: a skill checkpoint playing whole episodes (agent.policy_agent)
SKILL_AGENT_FACTORY = "agent.policy_agent:build_skill_agent"


class AgentVersionError(ValueError):
    """A version that cannot be used: unknown name, malformed file, bad field, missing or altered checkpoint."""


@dataclass(frozen=True)
class Checkpoint:
    path: str
    sha256: str

    def resolve(self) -> Path:
        return resolve_path(self.path)


def resolve_path(path: str) -> Path:
    """A version file's path: absolute as given, relative from the project root."""
    p = Path(path)
    return p if p.is_absolute() else PROJECT_ROOT / p


def learned_checkpoints(factory: str, params: Any) -> dict[str, str]:
    """The skill checkpoint directories a version's params name, by the param that names them (``learned.<state>``
    of a hierarchical version, ``checkpoint`` of a skill agent) -> path as written; the params' other problems are
    the factory's to report."""
    if not isinstance(params, dict):
        return {}
    if factory == SKILL_AGENT_FACTORY:
        return {"checkpoint": params["checkpoint"]} if isinstance(params.get("checkpoint"), str) else {}
    learned = params.get("learned") if factory == HIERARCHICAL_FACTORY else None
    if not isinstance(learned, dict):
        return {}
    return {f"learned.{state}.checkpoint": spec["checkpoint"] for state, spec in learned.items()
            if isinstance(spec, dict) and isinstance(spec.get("checkpoint"), str)}


@dataclass(frozen=True)
class AgentVersion:
    name: str
    factory: str
    version: int = 1
    description: str = ""
    interpolation_order: int | None = 3
    params: dict[str, Any] = field(default_factory=dict)
    checkpoints: tuple[Checkpoint, ...] = ()
    source: str = ""

    def verify_checkpoints(self) -> None:
        """Raise AgentVersionError if a checkpoint is missing or its sha256 differs from the version file's, or a
        learned skill's checkpoint directory is refused (its weights' sha256 against the manifest's, its format, a
        residual where no scripted skill plays under it)."""
        for ckpt in self.checkpoints:
            path = ckpt.resolve()
            if not path.is_file():
                raise AgentVersionError(f"agent {self.name}: checkpoint {ckpt.path} not found")
            digest = file_sha256(path)
            if digest != ckpt.sha256:
                raise AgentVersionError(f"agent {self.name}: checkpoint {ckpt.path} has sha256 {digest[:12]}..., "
                                        f"the version file expects {ckpt.sha256[:12]}...")
        for param, directory in learned_checkpoints(self.factory, self.params).items():
            try:
                manifest, _ = read_checkpoint(resolve_path(directory))
            except CheckpointError as exc:
                raise AgentVersionError(f"agent {self.name}: {param}: {exc}") from None
            problem = _kind_problem(self.factory, self.params, param, manifest)
            if problem:
                raise AgentVersionError(f"agent {self.name}: {param}: {directory}: {problem}")

    def isolation_request(self, robot_id: int) -> dict[str, Any]:
        """What a tournament.isolation.AgentProcess needs to build this agent for robot ``robot_id``."""
        from arena.control import expected_shape

        return {"robot": "iiwa14", "robot_id": robot_id, "kwargs": dict(self.params),
                "expected_shape": list(expected_shape(self.interpolation_order, 7))}


def _kind_problem(factory: str, params: dict[str, Any], param: str, manifest: SkillManifest) -> str | None:
    """Why the checkpoint that ``params`` name at ``param`` cannot play as its version asks, from its kind; None if
    it can (the entry's other problems are the factory's to report)."""
    if manifest.kind != RESIDUAL:
        return None
    if factory == SKILL_AGENT_FACTORY:
        return ("a residual checkpoint corrects a state's scripted skill, which a skill agent does not run: play it "
                "as learned.<state> of agent.hierarchical:build_agent")
    state = param.split(".")[1]
    try:
        entry = from_mapping(LearnedSkillParams, params["learned"][state], f"learned.{state}")
    except ParamError:
        return None
    if entry.done_rule != "scripted":
        return ("a residual checkpoint plays on the state's scripted skill, which says when it is done: set "
                "done_rule: scripted")
    return None


def file_sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def parse_version(raw: Any, source: str) -> AgentVersion:
    """Validate a loaded YAML mapping; every problem is an AgentVersionError naming the file and the field."""
    def bad(msg: str) -> AgentVersionError:
        return AgentVersionError(f"{source}: {msg}")

    if not isinstance(raw, dict):
        raise bad("a version file must be a mapping")
    unknown = set(raw) - _KEYS
    if unknown:
        raise bad(f"unknown fields {sorted(unknown)}; allowed: {sorted(_KEYS)}")
    for key in ("name", "factory"):
        if not isinstance(raw.get(key), str) or not raw[key]:
            raise bad(f"'{key}' is required and must be a string")
    if not _NAME.match(raw["name"]):
        raise bad(f"name {raw['name']!r} must match {_NAME.pattern}")
    if raw["factory"].count(":") != 1:
        raise bad(f"factory {raw['factory']!r} must be 'module:function'")
    version = raw.get("version", 1)
    if not isinstance(version, int) or isinstance(version, bool) or version < 1:
        raise bad(f"version must be a positive integer, got {version!r}")
    order = raw.get("interpolation_order", 3)
    if order not in INTERPOLATION_ORDERS:
        raise bad(f"interpolation_order must be one of {INTERPOLATION_ORDERS}, got {order!r}")
    params = raw.get("params") or {}
    if not isinstance(params, dict):
        raise bad("params must be a mapping")
    ckpts = []
    for i, c in enumerate(raw.get("checkpoints") or []):
        if not isinstance(c, dict) or set(c) != {"path", "sha256"}:
            raise bad(f"checkpoints[{i}] must be a mapping with exactly 'path' and 'sha256'")
        if not re.fullmatch(r"[0-9a-f]{64}", str(c["sha256"])):
            raise bad(f"checkpoints[{i}].sha256 must be 64 lowercase hex digits")
        ckpts.append(Checkpoint(str(c["path"]), str(c["sha256"])))
    listed = {os.path.normpath(c.resolve()) for c in ckpts}
    for param, directory in learned_checkpoints(raw["factory"], params).items():
        manifest = os.path.normpath(resolve_path(directory) / MANIFEST_FILE)
        if manifest not in listed:
            shown = Path(directory) / MANIFEST_FILE
            raise bad(f"params.{param} {directory} is not under the sha256 check: list "
                      f"{{path: {shown}, sha256: ...}} under checkpoints")
    return AgentVersion(name=raw["name"], factory=raw["factory"], version=version,
                        description=str(raw.get("description", "")), interpolation_order=order, params=params,
                        checkpoints=tuple(ckpts), source=source)


def load_version_file(path: str | Path) -> AgentVersion:
    raw = read_yaml(path, "agent version", AgentVersionError)
    return parse_version(raw, str(path))


def registered_versions(registry: Path = REGISTRY_DIR) -> dict[str, AgentVersion]:
    """All shipped versions by name (a malformed file in the registry is an error, not skipped)."""
    versions: dict[str, AgentVersion] = {}
    for path in sorted(registry.glob("*.yaml")):
        v = load_version_file(path)
        if v.name in versions:
            raise AgentVersionError(f"{path}: name {v.name!r} is also defined in {versions[v.name].source}")
        versions[v.name] = v
    return versions


def resolve_participant(spec: str, registry: Path = REGISTRY_DIR) -> AgentVersion:
    """A registered version name, a version YAML path, or ``module:function`` for a reference-style agent."""
    if spec.endswith((".yaml", ".yml")):
        return load_version_file(spec)
    if ":" in spec:
        module, _, function = spec.partition(":")
        if not module or not function:
            raise AgentVersionError(f"agent {spec!r}: expected 'module:function'")
        return AgentVersion(name=spec, factory=spec, description="reference-style agent", source=spec)
    versions = registered_versions(registry)
    if spec not in versions:
        raise AgentVersionError(f"unknown agent version {spec!r}; shipped: {', '.join(sorted(versions))}")
    return versions[spec]


def build_agent(version: AgentVersion, env_info: dict) -> Any:
    """Build the version's agent in this process (the tournament builds it in a child process instead)."""
    from arena.agents import load_factory

    version.verify_checkpoints()
    return load_factory(version.factory)(env_info, **version.params)
