"""Opponents for training: agent versions (shipped names or version files) that play robot 2 of a task env.

A config's ``env: {opponents: [baseline, aggressive, residual]}`` trains against that pool: each episode the task
env draws one of them uniformly (``arena.tasks.base.TaskEnv``'s ``opponents``), frozen, in place of the task's own
opponent. Earlier trained versions in the pool make it self-play against frozen snapshots.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from agent.versions import AgentVersionError, build_agent, resolve_participant
from arena.tasks.base import AGENT_INTERPOLATION_ORDER


class VersionOpponent:
    """A picklable agent factory for one version: ``VersionOpponent("baseline")(env_info)`` builds its agent. The
    version is resolved and its checkpoints verified when the factory is made, so a bad name fails before any
    env is built."""

    def __init__(self, spec: str) -> None:
        if not isinstance(spec, str) or not spec:
            raise ValueError(f"an opponent is a version name or version file, got {spec!r}")
        version = resolve_participant(spec)
        version.verify_checkpoints()
        if version.interpolation_order != AGENT_INTERPOLATION_ORDER:
            raise ValueError(f"opponent {spec!r} sends interpolation order {version.interpolation_order}; training "
                             f"opponents must send order {AGENT_INTERPOLATION_ORDER}")
        self.spec, self.version = spec, version

    def __call__(self, env_info: dict) -> Any:
        return build_agent(self.version, env_info)

    def __repr__(self) -> str:
        return f"VersionOpponent({self.spec!r})"


def version_opponents(specs: Sequence[str]) -> list[VersionOpponent]:
    """One :class:`VersionOpponent` per entry of a non-empty list of version names or files; ValueError (with the
    entry) for a bad one."""
    if isinstance(specs, str) or not isinstance(specs, Sequence) or not specs:
        raise ValueError(f"opponents must be a non-empty list of version names or files, got {specs!r}")
    out = []
    for spec in specs:
        try:
            out.append(VersionOpponent(spec))
        except AgentVersionError as exc:
            raise ValueError(f"opponent {spec!r}: {exc}") from None
    return out
