"""The teacher of the automatic curriculum inside SB3 training: it chooses each env copy's reward coefficients.

:class:`TeacherCallback` asks a :mod:`curricula.teachers` teacher for angles theta, maps them to the coefficients of
the teacher's features (:class:`curricula.coefficients.CoefficientSpace`), adds the weights the schedule keeps (the
constraint term of its reward stage), and queues them for one env copy
(``env_method("set_curriculum", weights=..., indices=[i])``); the copy's :class:`curricula.wrappers.CurriculumWrapper`
applies them at its next reset. Each finished episode's return (the Monitor's ``info["episode"]["r"]``, in the
task's units) and success go back to the teacher with the theta that episode ran with.

The lag. SB3's VecEnvs reset a copy inside ``step()`` when its episode ends, so when ``_on_step`` sees the end the
copy's next episode has started already, with whatever was queued before. The callback therefore keeps per copy
the *active* assignment (what the running episode uses; its return is attributed to it) and the *pending* one
(queued for the copy's next reset). At an episode end of copy i: the ended episode is reported with the active
theta, the pending assignment becomes active (the reset inside ``step()`` applied it) and a new proposal is queued
as pending, for copy i alone. Proposals thus run one episode after they are made. At the start of training (and of
each resumed segment) the callback queues every copy's first assignment and resets the VecEnv, so that no episode
runs with coefficients the teacher did not choose; after a resume the copies rerun the assignment whose episode the
checkpoint cut off (its return was never reported), then the restored pending one.

Modes (``assign``): ``episode`` -- one proposal per copy per episode, as above; ``rollout`` -- the seed's way: one
proposal at every SB3 rollout start queued to all copies (replacing pending ones that have not started), each copy
taking the latest at its next reset (a smoother then moves one stream of coefficients, that of copy 0).

Smoothing (optional, :class:`curricula.teachers.CoefficientSmoother`): the coefficients queued are the smoother's
step from the copy's last queued coefficients toward the proposal (or its mix with the target); the teacher is
still told the theta it proposed.

Records: SB3 logger keys ``teacher/theta_<k>`` and ``teacher/c_<feature>`` (the latest proposal),
``teacher/episodes`` and, for teachers on an arm grid, ``teacher/pulls_<arm>`` (finished episodes per arm);
``teacher.jsonl`` in the run folder, one line per finished episode: step, copy, proposal number, theta, arm,
coefficients (all the task's features, normalised as the env used them), return, success, length and the episode's
sum of each reward feature. :meth:`TeacherCallback.state_dict` holds the teacher's, the smoother's and the copies'
state for the checkpoint.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback

from arena.tasks.rewards import normalise_weights
from curricula.callbacks import write_json_atomic
from curricula.coefficients import CoefficientSpace
from curricula.config import TEACHER_ASSIGNMENTS

#: the per-episode records of a run's teacher, in the run folder
TEACHER_LOG = "teacher.jsonl"
#: the teacher's state beside a checkpoint (the last one only), named in latest.json under ``teacher_state``
TEACHER_STATE = "teacher_state.json"
#: version of :meth:`TeacherCallback.state_dict`'s layout
STATE_VERSION = 1


@dataclass(frozen=True)
class Assignment:
    """One proposal as queued for a copy: the proposal's number, the teacher's theta, and the raw weights sent
    (the teacher features' coefficients, smoothed if so configured, beside the schedule's weights)."""

    proposal: int
    theta: tuple[float, ...]
    weights: dict[str, float]

    def as_dict(self) -> dict[str, Any]:
        return {"proposal": self.proposal, "theta": list(self.theta), "weights": dict(self.weights)}

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Assignment:
        return cls(int(data["proposal"]), tuple(float(t) for t in data["theta"]),
                   {str(k): float(v) for k, v in data["weights"].items()})


class TeacherCallback(BaseCallback):
    """Assigns a teacher's reward coefficients to the env copies of a VecEnv (see the module docstring).

    Args:
        teacher: a :mod:`curricula.teachers` teacher (``propose``, ``update``, ``state_dict``, ``load_state_dict``).
        space: the coefficient space of the teacher's features (target feature last).
        task_features: all reward features of the task env (the coefficients logged are over these).
        log_path: the ``teacher.jsonl`` to append to.
        assign: ``episode`` or ``rollout``.
        stage_weights: env step -> raw weights of the features the teacher does not set (the schedule's
            constraint term at that step); empty by default.
        smoother: a ``CoefficientSmoother`` or None.
    """

    def __init__(self, teacher: Any, space: CoefficientSpace, task_features: Sequence[str], log_path: Path,
                 assign: str = "episode", stage_weights: Callable[[int], Mapping[str, float]] | None = None,
                 smoother: Any = None) -> None:
        super().__init__()
        if assign not in TEACHER_ASSIGNMENTS:
            raise ValueError(f"assign must be one of {TEACHER_ASSIGNMENTS}, got {assign!r}")
        overlap = sorted(set(space.features) - set(task_features))
        if overlap:
            raise ValueError(f"the teacher's feature(s) {overlap} are not the task's {list(task_features)}")
        self.teacher = teacher
        self.space = space
        self.task_features = tuple(task_features)
        self.log_path = Path(log_path)
        self.assign = assign
        self.stage_weights = stage_weights or (lambda _step: {})
        self.smoother = smoother
        self.proposals = 0
        self.episodes = 0
        self.active: list[Assignment | None] = []
        self.pending: list[Assignment | None] = []
        self._restored: dict[str, Any] | None = None
        self._feature_sums: list[dict[str, float]] = []
        self._last: Assignment | None = None

    # ---------------------------------------------------------------------------------------------- state
    def state_dict(self) -> dict[str, Any]:
        """JSON-ready: the teacher's and smoother's state (an arm teacher's holds its pulls), the proposal and
        episode counts and each copy's active and pending assignment."""
        return {"version": STATE_VERSION, "assign": self.assign, "features": list(self.space.features),
                "teacher": self.teacher.state_dict(),
                "smoother": None if self.smoother is None else self.smoother.state_dict(),
                "proposals": self.proposals, "episodes": self.episodes,
                "active": [None if a is None else a.as_dict() for a in self.active],
                "pending": [None if a is None else a.as_dict() for a in self.pending]}

    def load_state_dict(self, state: Mapping[str, Any]) -> None:
        """Restore :meth:`state_dict` (before training starts: the copies' assignments are queued then)."""
        if not isinstance(state, Mapping) or state.get("version") != STATE_VERSION:
            raise ValueError(f"not a teacher callback state of version {STATE_VERSION}")
        if state["features"] != list(self.space.features) or state["assign"] != self.assign:
            raise ValueError(f"the saved teacher state is for features {state['features']} assigned per "
                             f"{state['assign']}, not {list(self.space.features)} per {self.assign}")
        self.teacher.load_state_dict(state["teacher"])
        if (state["smoother"] is None) != (self.smoother is None):
            raise ValueError("the saved teacher state and this run differ in smoothing")
        if self.smoother is not None:
            self.smoother.load_state_dict(state["smoother"])
        self.proposals, self.episodes = int(state["proposals"]), int(state["episodes"])
        self._restored = {"active": [None if a is None else Assignment.from_dict(a) for a in state["active"]],
                          "pending": [None if a is None else Assignment.from_dict(a) for a in state["pending"]]}

    def save_state(self, directory: Path) -> dict[str, str]:
        """Write :meth:`state_dict` to ``directory/teacher_state.json`` (atomically); returns the latest.json
        entry naming it (for ``RunCheckpointCallback(extra_state=...)``)."""
        write_json_atomic(Path(directory) / TEACHER_STATE, self.state_dict())
        return {"teacher_state": TEACHER_STATE}

    # ---------------------------------------------------------------------------------------------- proposals
    def propose(self, copy: int) -> Assignment:
        """A new proposal of the teacher for ``copy``, as the weights to queue (smoothed, with the stage's)."""
        theta = np.asarray(self.teacher.propose(), dtype=float)
        coefficients = self.space.coefficients(theta)
        if self.smoother is not None:
            coefficients = self.smoother.smooth(copy, coefficients)
        weights = {**{k: float(v) for k, v in coefficients.items()}, **self.stage_weights(self.num_timesteps)}
        assignment = Assignment(self.proposals, tuple(float(t) for t in theta), weights)
        self.proposals += 1
        self._last = assignment
        return assignment

    def _queue(self, assignment: Assignment, copies: Sequence[int]) -> None:
        self.training_env.env_method("set_curriculum", weights=assignment.weights, indices=list(copies))

    def _on_training_start(self) -> None:
        n = self.training_env.num_envs
        restored, self._restored = self._restored, None
        if restored is not None and len(restored["active"]) != n:
            raise ValueError(f"the saved teacher state has {len(restored['active'])} env copies, this run {n}")
        self.active, self.pending = [None] * n, [None] * n
        shared = self.propose(0) if restored is None and self.assign == "rollout" else None
        for i in range(n):
            first = restored["active"][i] if restored is not None else shared
            self.active[i] = first if first is not None else self.propose(i)
            self._queue(self.active[i], [i])
        # SB3 reset the VecEnv before any callback ran: reset again so the first episodes run the teacher's choice
        self.model._last_obs = self.training_env.reset()  # the observation collect_rollouts continues from
        for i in range(n):
            queued = restored["pending"][i] if restored is not None else None
            if queued is None and self.assign == "episode":
                queued = self.propose(i)
            self.pending[i] = queued
            if queued is not None:
                self._queue(queued, [i])
        self._feature_sums = [dict.fromkeys(self.task_features, 0.0) for _ in range(n)]
        self._record()

    def _on_rollout_start(self) -> None:
        if self.assign != "rollout":
            return
        assignment = self.propose(0)
        self.pending = [assignment] * self.training_env.num_envs
        self._queue(assignment, range(self.training_env.num_envs))

    def _on_step(self) -> bool:
        dones, infos = self.locals["dones"], self.locals["infos"]
        for i, info in enumerate(infos):
            sums = self._feature_sums[i]
            for name, value in info.get("reward_features", {}).items():
                sums[name] += float(value)
            if dones[i]:
                self._episode_ended(i, info)
        self._record()
        return True

    def _episode_ended(self, copy: int, info: Mapping[str, Any]) -> None:
        if "episode" not in info:
            raise ValueError("the teacher callback needs the Monitor's episode info (curricula.wrappers."
                             "make_training_env wraps each copy in one)")
        ran = self.active[copy]
        episode_return, success = float(info["episode"]["r"]), bool(info.get("is_success", False))
        self.teacher.update(np.array(ran.theta), episode_return, success)
        self.episodes += 1
        # an arm teacher counts the pull itself (its ``pulls``); the record names the arm
        arm = self.teacher.arm_of(np.array(ran.theta)) if hasattr(self.teacher, "arm_of") else None
        coefficients = normalise_weights(ran.weights, self.task_features)
        row = {"step": self.num_timesteps, "copy": copy, "proposal": ran.proposal, "theta": list(ran.theta),
               "arm": arm, "coefficients": coefficients, "return": episode_return, "success": success,
               "length": int(info["episode"]["l"]), "features": self._feature_sums[copy]}
        with self.log_path.open("a") as f:
            f.write(json.dumps(row) + "\n")
        self._feature_sums[copy] = dict.fromkeys(self.task_features, 0.0)
        # the reset inside step() started the pending assignment; a rollout-mode copy with nothing new keeps its own
        if self.pending[copy] is not None:
            self.active[copy] = self.pending[copy]
        self.pending[copy] = None
        if self.assign == "episode":
            self.pending[copy] = self.propose(copy)
            self._queue(self.pending[copy], [copy])

    def _record(self) -> None:
        # the logger forgets recorded values at each dump, which SB3 may do after any step
        if self._last is None:
            return
        log = self.logger.record
        for k, value in enumerate(self._last.theta):
            log(f"teacher/theta_{k}", value)
        for name in self.space.features:
            log(f"teacher/c_{name}", self._last.weights[name])
        log("teacher/episodes", self.episodes)
        for arm, count in enumerate(getattr(self.teacher, "pulls", ())):
            log(f"teacher/pulls_{arm}", int(count))


def cut_teacher_log(path: Path, keep_until: int) -> None:
    """Drop the records after the checkpoint a run resumes from (those steps are trained again)."""
    if not path.exists():
        return
    lines = [line for line in path.read_text().splitlines() if json.loads(line)["step"] <= keep_until]
    path.write_text("".join(line + "\n" for line in lines))


def read_teacher_log(path: Path) -> list[dict[str, Any]]:
    """The records of a run's ``teacher.jsonl`` (empty when it has none)."""
    if not path.exists():
        return []
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]
