"""SB3 callbacks of the trainer: the curriculum, the evaluation, checkpoints and the progress bar.

- :class:`CurriculumCallback` sends the schedule's point (initial-state ranges and the reward stage's weights) to
  every env copy of the VecEnv (``env_method("set_curriculum", ...)``, DummyVecEnv and SubprocVecEnv alike); the
  :class:`curricula.wrappers.CurriculumWrapper` of each copy applies it at its next reset.
- :class:`EvaluationCallback` plays the current policy as a challenge agent (:class:`agent.policy_agent.PolicyAgent`)
  with :func:`arena.tasks.evaluation.evaluate` on a fixed, seeded set of episodes every N steps (a
  ``machine_state`` skill, plain or residual, as that state of an agent's machine); with a
  :class:`ReturnEvaluation` it also plays those episodes in a training env observing fixed coefficients, for the
  return and the reward features on them (a teacher's run: the target coefficients).
- :class:`RunCheckpointCallback` saves the model (and on request the replay buffer) every N steps with a
  ``latest.json`` that ``--resume`` reads.
- :class:`ProgressCallback` shows a rich progress bar: steps, steps/s, phase and the last evaluation.

Every callback derives its position from ``model.num_timesteps``, so a resumed run picks up the schedule, the
evaluation and the checkpoint grid where the killed run left them.
"""

from __future__ import annotations

import json
import math
import os
import time
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.callbacks import BaseCallback

from agent.policy_agent import PolicyAgent
from arena.tasks.evaluation import draw_initial_states, evaluate
from control.atacom import AtacomConfig, PostureAction
from curricula.export import export_sac_actor
from curricula.rewards import stage_weights
from curricula.schedule import RANGE_FIELDS, CurriculumPoint, Schedule
from curricula.warmstart import deterministic_policy

#: the file of the last checkpoint that --resume continues from
LATEST = "latest.json"
#: the evaluation results, one JSON object per line
EVALUATIONS = "evaluations.jsonl"
#: where a machine evaluation exports the policy it plays (replaced at each evaluation)
EVAL_CHECKPOINT = "eval_checkpoint"


def write_json_atomic(path: Path, data: Any) -> None:
    """Write JSON so that a run killed while writing leaves the old file, never half a file."""
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(data, indent=2) + "\n")
    os.replace(tmp, path)


class CurriculumCallback(BaseCallback):
    """Applies ``schedule`` to every env copy: every ``update_steps`` env steps and at each phase boundary.

    Args:
        schedule: the task classes and phases.
        features, default_weights: the task env class's reward features and default weights (for the stages).
        constraint_weight: stage 3's raw weight of the constraint feature.
        update_steps: env steps between two updates inside a phase (a move along the sigmoid is sent in steps of
            this size; every update costs one ``env_method`` round trip per env copy).
        send_weights: send the reward stage's weights too; False with a teacher, which sets the weights itself
            (curricula.teacher_callback), so that only the ranges go out.
    """

    def __init__(self, schedule: Schedule, features: tuple[str, ...], default_weights: dict[str, float],
                 constraint_weight: float, update_steps: int, send_weights: bool = True) -> None:
        super().__init__()
        if update_steps < 1:
            raise ValueError(f"update_steps must be >= 1, got {update_steps}")
        self.schedule = schedule
        self.features = features
        self.default_weights = default_weights
        self.constraint_weight = constraint_weight
        self.update_steps = update_steps
        self.send_weights = send_weights
        self.point: CurriculumPoint | None = None
        self.applied_at: int = -1
        self._next_update = 0

    def weights_of_stage(self, stage: int) -> dict[str, float]:
        return stage_weights(self.features, self.default_weights, stage, self.constraint_weight)

    def _on_training_start(self) -> None:
        self.apply(self.num_timesteps)

    def _on_step(self) -> bool:
        if self.num_timesteps >= self._next_update:
            self.apply(self.num_timesteps)
        else:
            self._record()  # the logger forgets recorded values at each dump, which SB3 may do after any step
        return True

    def apply(self, step: int) -> CurriculumPoint:
        """Send the schedule's point at ``step`` to every env copy (effective at each copy's next reset)."""
        point = self.schedule.at(step)
        weights = self.weights_of_stage(point.reward_stage) if self.send_weights else None
        self.training_env.env_method("set_curriculum", point.ranges.as_dict(), weights)
        self.point, self.applied_at = point, step
        next_grid = (step // self.update_steps + 1) * self.update_steps
        later_boundaries = [b for b in self.schedule.boundaries if b > step]
        self._next_update = min([next_grid, *later_boundaries])
        self._record()
        return point

    def _record(self) -> None:
        if self.point is None:
            return
        log = self.logger.record
        log("curriculum/phase", self.point.phase)
        log("curriculum/share", self.point.share)
        log("curriculum/reward_stage", self.point.reward_stage)
        for name in RANGE_FIELDS:
            value = getattr(self.point.ranges, name)
            if value is not None:
                log(f"curriculum/{name}_low", value[0])
                log(f"curriculum/{name}_high", value[1])


class ReturnEvaluation:
    """The return and the reward features of the deterministic policy on fixed coefficients: the evaluation's
    episodes (the same initial states, :func:`arena.tasks.evaluation.draw_initial_states`) played in a training env
    (``make_env()``, unscaled reward) whose coefficients are set to ``weights`` and observed (the thesis' Fig. 6.3:
    return, success and the target feature on the evaluation coefficients)."""

    def __init__(self, make_env: Callable[[], gym.Env], weights: Mapping[str, float]) -> None:
        self.make_env = make_env
        self.weights = dict(weights)

    def __call__(self, policy: Callable[[np.ndarray], np.ndarray], task: str, robot: str, episodes: int,
                 seed: int) -> dict[str, Any]:
        """Mean episode return and mean per-episode sum of each reward feature over ``episodes`` episodes."""
        env = self.make_env()
        try:
            env.get_wrapper_attr("set_curriculum")(weights=self.weights)
            returns: list[float] = []
            sums: dict[str, float] = {}
            for i, state in enumerate(draw_initial_states(task, robot, episodes, seed)):
                obs, _ = env.reset(seed=seed + i, options={"initial_state": state})
                total, done = 0.0, False
                while not done:
                    obs, reward, terminated, truncated, info = env.step(policy(obs))
                    total += float(reward)
                    for name, value in info["reward_features"].items():
                        sums[name] = sums.get(name, 0.0) + float(value)
                    done = terminated or truncated
                returns.append(total)
        finally:
            env.close()
        return {"episodes": episodes, "mean_return": float(np.mean(returns)),
                "features": {name: total / episodes for name, total in sums.items()}}


class EvaluationCallback(BaseCallback):
    """Every ``every_steps`` env steps: the current deterministic policy on ``episodes`` fixed episodes.

    Logs ``eval/success_rate`` (and its 95 % interval), ``eval/penalty_points``, ``eval/mean_episode_steps``,
    appends the full result to ``out_dir/evaluations.jsonl`` and keeps the policy of the best success so far in
    ``out_dir/best/model.zip`` (its figures in ``best/best.json``). With ``returns`` (a :class:`ReturnEvaluation`)
    also ``eval/return`` and ``eval/feature_<name>`` (the result's ``returns`` entry).
    """

    def __init__(self, out_dir: Path, task: str, robot: str, atacom_config: AtacomConfig, episodes: int, seed: int,
                 every_steps: int, realism: str = "ideal", weights: np.ndarray | None = None,
                 evaluate_at_start: bool = False, observe_command: bool = False,
                 machine: tuple[str, str, Mapping[str, Any]] | None = None,
                 returns: ReturnEvaluation | None = None, residual_scale: float | None = None,
                 ee_speed_max: float | None = None, puck_relative: bool = False,
                 brake_after_contact: bool = False, ee_posture: PostureAction | None = None) -> None:
        super().__init__()
        if residual_scale is not None and machine is None:
            raise ValueError("a residual policy is evaluated inside a machine, which plays its scripted skill: give "
                             "machine")
        self.out_dir = Path(out_dir)
        self.returns = returns
        self.task, self.robot, self.atacom_config = task, robot, atacom_config
        self.episodes, self.seed, self.every_steps, self.realism = episodes, seed, every_steps, realism
        self.weights = weights
        self.observe_command = observe_command
        #: (state, agent factory, agent params): evaluate the policy as that state of the agent's machine, the way a
        #: version plays a learned skill (exported to out_dir/eval_checkpoint); None: the policy plays whole episodes
        self.machine = machine
        #: the residual scale of a residual policy (exported as a residual checkpoint); None: a plain policy
        self.residual_scale = residual_scale
        #: the EE speed of an EE-velocity policy (None: ATACOM actions); whether it observes the puck relative to the EE
        self.ee_speed_max, self.puck_relative = ee_speed_max, puck_relative
        #: the posture part of an ee_velocity_posture policy's action (None: a planar EE velocity or ATACOM actions)
        self.ee_posture = ee_posture
        #: the policy was trained on episodes that end at the hit: it brakes after its contact, as its skill agent
        #: plays it (PolicyAgent)
        self.brake_after_contact = brake_after_contact
        #: evaluate the starting policy too (a warm-started or initialised one) before the first step
        self.evaluate_at_start = evaluate_at_start
        self.last_result: dict[str, Any] | None = None
        self.best_success = -math.inf
        self._next_eval = 0

    def _on_training_start(self) -> None:
        self._next_eval = (self.num_timesteps // self.every_steps + 1) * self.every_steps
        best = self.out_dir / "best" / "best.json"
        if best.exists():
            self.best_success = json.loads(best.read_text())["success_rate"]
        if (self.out_dir / EVALUATIONS).exists():
            lines = (self.out_dir / EVALUATIONS).read_text().splitlines()
            self.last_result = json.loads(lines[-1]) if lines else None
        if self.evaluate_at_start and self.num_timesteps == 0:
            self.run_evaluation()

    def _on_step(self) -> bool:
        if self.num_timesteps >= self._next_eval:
            self.run_evaluation()
            self._next_eval = (self.num_timesteps // self.every_steps + 1) * self.every_steps
        return True

    def make_agent(self, env_info: dict, **_: Any) -> PolicyAgent:
        """An agent factory for :func:`arena.tasks.evaluation.evaluate` that plays the model's current policy."""
        return PolicyAgent(deterministic_policy(self.model), self.robot, self.atacom_config, self.weights,
                           self.observe_command, self.ee_speed_max, self.puck_relative, self.brake_after_contact,
                           ee_posture=self.ee_posture)

    def machine_agent(self) -> tuple[str, dict[str, Any]]:
        """The factory and params of the machine agent playing the current policy as its learned skill (the
        policy is exported for it first)."""
        if self.machine is None:
            raise ValueError("the evaluation has no machine state")
        state, factory, params = self.machine
        checkpoint = self.out_dir / EVAL_CHECKPOINT
        export_sac_actor(self.model, checkpoint, state, self.robot, self.atacom_config,
                         {"num_timesteps": self.num_timesteps}, {}, observe_command=self.observe_command,
                         residual_scale=self.residual_scale, ee_speed_max=self.ee_speed_max,
                         puck_relative=self.puck_relative, ee_posture=self.ee_posture)
        # done when the script's skill would be: the clone learned only the steps the script's skill was running (a
        # residual plays on that skill and needs the rule)
        learned = {**dict(params.get("learned") or {}),
                   state: {"checkpoint": str(checkpoint.resolve()), "done_rule": "scripted"}}
        return factory, {**dict(params), "learned": learned}

    def run_evaluation(self) -> dict[str, Any]:
        if self.machine is None:
            result = evaluate(self.make_agent, self.task, episodes=self.episodes, robot=self.robot,
                              realism=self.realism, workers=1, seed=self.seed, progress=False)
        else:
            factory, params = self.machine_agent()
            result = evaluate(factory, self.task, episodes=self.episodes, robot=self.robot, realism=self.realism,
                              workers=1, seed=self.seed, progress=False, agent_kwargs=params)
        if self.returns is not None:
            result["returns"] = self.returns(deterministic_policy(self.model), self.task, self.robot, self.episodes,
                                             self.seed)
        result["num_timesteps"] = self.num_timesteps
        self.last_result = result
        log = self.logger.record
        if self.returns is not None:
            log("eval/return", result["returns"]["mean_return"])
            for name, value in result["returns"]["features"].items():
                log(f"eval/feature_{name}", value)
        log("time/total_timesteps", self.num_timesteps)  # the step column of the CSV row this dump writes
        log("eval/success_rate", result["success_rate"])
        log("eval/success_ci95_low", result["success_ci95"][0])
        log("eval/success_ci95_high", result["success_ci95"][1])
        log("eval/penalty_points", result["penalty_points"]["total"])
        log("eval/mean_episode_steps", result["mean_episode_steps"])
        log("eval/wall_s", result["wall_s"])
        self.logger.dump(self.num_timesteps)
        with (self.out_dir / EVALUATIONS).open("a") as f:
            f.write(json.dumps(result) + "\n")
        if result["success_rate"] > self.best_success:
            self.best_success = result["success_rate"]
            best = self.out_dir / "best"
            best.mkdir(parents=True, exist_ok=True)
            save_model_atomic(self.model, best / "model.zip")
            write_json_atomic(best / "best.json", result)
        return result


def save_model_atomic(model: Any, path: Path) -> None:
    """``model.save`` through a temporary file (a kill while saving leaves the previous file)."""
    tmp = path.with_name(path.stem + ".tmp.zip")
    model.save(tmp)
    os.replace(tmp, path)


class RunCheckpointCallback(BaseCallback):
    """Every ``every_steps`` env steps (and at the end of training): ``checkpoints/model_<steps>_steps.zip``, the
    replay buffer (``checkpoints/replay_buffer.pkl``, the last one only) when ``replay_buffer`` is set, and
    ``checkpoints/latest.json`` naming both, written last so that it never names a file that is not complete."""

    def __init__(self, out_dir: Path, every_steps: int, replay_buffer: bool,
                 extra_state: Callable[[], dict[str, Any]] | None = None) -> None:
        super().__init__()
        self.dir = Path(out_dir) / "checkpoints"
        self.every_steps = every_steps
        self.replay_buffer = replay_buffer
        self.extra_state = extra_state
        self._next = 0
        self.saved_at = -1

    def _on_training_start(self) -> None:
        self.dir.mkdir(parents=True, exist_ok=True)
        self._next = (self.num_timesteps // self.every_steps + 1) * self.every_steps

    def _on_step(self) -> bool:
        if self.num_timesteps >= self._next:
            self.save()
            self._next = (self.num_timesteps // self.every_steps + 1) * self.every_steps
        return True

    def _on_training_end(self) -> None:
        if self.saved_at != self.num_timesteps:
            self.save()

    def save(self) -> Path:
        steps = self.num_timesteps
        name = f"model_{steps}_steps.zip"
        save_model_atomic(self.model, self.dir / name)
        buffer_name = None
        if self.replay_buffer:
            buffer_name = "replay_buffer.pkl"
            tmp = self.dir / "replay_buffer.tmp.pkl"
            self.model.save_replay_buffer(tmp)
            os.replace(tmp, self.dir / buffer_name)
        state = {"num_timesteps": steps, "model": name, "replay_buffer": buffer_name, "time": time.time()}
        if self.extra_state is not None:
            state.update(self.extra_state())
        write_json_atomic(self.dir / LATEST, state)
        self.saved_at = steps
        return self.dir / name


class ProgressCallback(BaseCallback):
    """A rich progress bar over the run's total steps: steps/s, phase, reward stage and the last evaluation."""

    def __init__(self, total_steps: int, curriculum: CurriculumCallback, evaluation: EvaluationCallback | None,
                 refresh_steps: int = 200) -> None:
        super().__init__()
        self.total_steps = total_steps
        self.curriculum = curriculum
        self.evaluation = evaluation
        self.refresh_steps = refresh_steps
        self._progress: Any = None
        self._task: Any = None
        self._t0 = 0.0
        self._start_steps = 0
        self._next_refresh = 0

    def _on_training_start(self) -> None:
        from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

        self._progress = Progress(TextColumn("[bold]train"), BarColumn(), MofNCompleteColumn(),
                                  TextColumn("{task.fields[rate]} steps/s"), TimeRemainingColumn(),
                                  TextColumn("{task.fields[phase]}"), TextColumn("{task.fields[eval]}"))
        self._progress.start()
        self._task = self._progress.add_task("train", total=self.total_steps, completed=self.num_timesteps,
                                             rate="-", phase="", eval="eval -")
        self._t0, self._start_steps = time.perf_counter(), self.num_timesteps

    def _on_step(self) -> bool:
        if self.num_timesteps >= self._next_refresh:
            self._refresh()
            self._next_refresh = self.num_timesteps + self.refresh_steps
        return True

    def _refresh(self) -> None:
        elapsed = time.perf_counter() - self._t0
        rate = (self.num_timesteps - self._start_steps) / elapsed if elapsed > 0 else 0.0
        point = self.curriculum.point
        phase = "" if point is None else f"phase {point.phase} share {point.share:.2f} stage {point.reward_stage}"
        last = self.evaluation.last_result if self.evaluation is not None else None
        ev = "eval -" if last is None else f"eval {last['success_rate']:.3f} @ {last['num_timesteps']}"
        self._progress.update(self._task, completed=self.num_timesteps, rate=f"{rate:.0f}", phase=phase, eval=ev)

    def _on_training_end(self) -> None:
        if self._progress is not None:
            self._refresh()
            self._progress.stop()
