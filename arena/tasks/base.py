"""The shared Gymnasium environment of the single-robot tasks (hit, defend, prepare, counter-attack).

:class:`TaskEnv` owns an :class:`arena.world.AirHockeyWorld`, draws the initial puck state from its
:class:`arena.tasks.ranges.TaskRanges`, maps actions through the chosen interface, builds the chosen observation,
tracks the episode's events (first hit, goals, far-end rim) and computes the reward features. A task subclass only
says which features it uses, when its episode ends and what counts as success (docs/tasks.md).

The action is the raw order-3 command [q; dq] flattened to 2n values; the Box is bounded by the joint position and
velocity limits (not clipped: the world's safety limiter treats it like the reference). The ATACOM action space of
the learners is a wrapper on the floor above the world: :class:`control.atacom.envs.AtacomAction`.

Curricula change the initial distribution between episodes with :meth:`TaskEnv.set_task_ranges` and the
importance coefficients with :meth:`TaskEnv.set_reward_weights`; both validate and take effect at once (ranges at
the next reset).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np

from arena.agents import AgentFactory, ChallengeAgent, load_factory
from arena.env_info import task_env_name
from arena.penalties import KIND_POINTS
from arena.render import CAMERAS, FrameRenderer
from arena.specs import CONTROL_DT, PUCK, TABLE
from arena.tasks.observations import LearningLayout, challenge_space
from arena.tasks.opponent import OPPONENT_INTERPOLATION_ORDER, ScriptedHitOpponent
from arena.tasks.ranges import InitialState, TaskRanges, default_ranges
from arena.tasks.rewards import StepContext, compute_features, normalise_weights, weighted_reward
from arena.world import AirHockeyWorld

HORIZON = 500
OBSERVATIONS = ("learning", "challenge")
#: one rendered frame per control step
RENDER_FPS = int(round(1 / CONTROL_DT))
#: the agent's actions are order-3 [q; dq] segments (the reference's default order)
AGENT_INTERPOLATION_ORDER = 3
#: generic ends of every task: the puck leaves the playing area or moves implausibly fast
MAX_PUCK_SPEED = 100.0
#: puck-centre x at which it touches the opponent's end rim, and how far back a bounce inside one step may leave it
FAR_RIM_X = TABLE.half_length - PUCK.radius - 0.005
FAR_RIM_BOUNCE_ZONE = 0.12


class TaskEnv(gym.Env):
    """A single-robot air hockey task as a Gymnasium environment (see the module docstring)."""

    metadata: ClassVar[dict] = {"render_modes": ["rgb_array"], "render_fps": RENDER_FPS}
    task: ClassVar[str] = ""
    features: ClassVar[tuple[str, ...]] = ()
    default_weights: ClassVar[dict[str, float]] = {}

    def __init__(self, robot: str = "iiwa14", observation: str = "learning", realism: str = "ideal",
                 reward_weights: Mapping[str, float] | None = None,
                 task_ranges: TaskRanges | Mapping[str, Any] | None = None, horizon: int = HORIZON,
                 observe_weights: bool = False, controller_mode: str = "fast", render_mode: str | None = None,
                 render_camera: str = "side", opponents: Sequence[str | AgentFactory] | None = None,
                 opponent_order: int = AGENT_INTERPOLATION_ORDER, observe_puck_relative: bool = False) -> None:
        """``observe_puck_relative``: the learning observation also holds the puck's position relative to the EE
        (arena.tasks.observations.LearningLayout). ``opponents``: challenge-style agent factories
        (``module:function`` or callables taking ``env_info``) that play robot 2 instead of the task's own opponent;
        each episode one of them, drawn uniformly, plays (a pool). Each is built once, with robot 2's ``env_info`` of
        a two-robot world (``tournament``, so a hierarchical agent plays its full machine), and reset at every episode
        start. ``opponent_order``: the
        interpolation order of their commands. None: the task's own opponent (the hit task's scripted one on the
        iiwa14, none otherwise)."""
        super().__init__()
        if observation not in OBSERVATIONS:
            raise ValueError(f"observation must be one of {OBSERVATIONS}, got {observation!r}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be None or one of {self.metadata['render_modes']}, got {render_mode!r}")
        if render_camera not in CAMERAS:
            raise ValueError(f"render_camera must be one of {CAMERAS}, got {render_camera!r}")
        self.render_mode = render_mode
        self.render_camera = render_camera
        self._renderer: FrameRenderer | None = None
        if not isinstance(horizon, int) or horizon < 1:
            raise ValueError(f"horizon must be a positive int, got {horizon!r}")
        self.robot = robot
        self.observation_kind = observation
        self.horizon = horizon
        if opponents is not None:
            if isinstance(opponents, str) or not opponents:
                raise ValueError(f"opponents must be a non-empty list of agent factories, got {opponents!r}")
            factories = [load_factory(factory) for factory in opponents]
            n_robots, orders = 2, (AGENT_INTERPOLATION_ORDER, opponent_order)
        else:
            factories = []
            n_robots = 2 if self._has_opponent(robot) else 1
            orders = (AGENT_INTERPOLATION_ORDER, OPPONENT_INTERPOLATION_ORDER)[:n_robots]
        self.world = AirHockeyWorld(robot, n_robots=n_robots, interpolation_orders=orders, realism=realism,
                                    controller_mode=controller_mode)
        self.robot_spec = self.world.spec
        self.opponent = ScriptedHitOpponent(robot) if n_robots == 2 and not factories else None
        #: the pool of agents that play robot 2 (empty: the task's own opponent), and this episode's one
        self.opponent_agents: list[ChallengeAgent] = [factory(self.world.env_info(2)) for factory in factories]
        self.opponent_index: int | None = None
        n = self.robot_spec.n_joints
        low = np.concatenate([self.robot_spec.joint_pos_limit[0], self.robot_spec.joint_vel_limit[0]])
        high = np.concatenate([self.robot_spec.joint_pos_limit[1], self.robot_spec.joint_vel_limit[1]])
        self.action_space = gym.spaces.Box(low.astype(np.float32), high.astype(np.float32), dtype=np.float32)
        self.observe_weights = bool(observe_weights)
        self._layout = LearningLayout(self.robot_spec, len(self.features) if self.observe_weights else 0,
                                      bool(observe_puck_relative))
        if observation == "learning":
            self.observation_space = self._layout.space
        else:
            self.observation_space = challenge_space(self.robot_spec, n_robots == 2)
        self.ranges = default_ranges(self.task, robot)
        if task_ranges is not None:
            self.set_task_ranges(**(task_ranges.as_dict() if isinstance(task_ranges, TaskRanges) else task_ranges))
        self.coefficients = normalise_weights(self.default_weights, self.features)
        if reward_weights is not None:
            self.set_reward_weights(reward_weights)
        self._n = n
        self._reset_episode_state()

    # ------------------------------------------------------------------------------------------------ configuration
    @classmethod
    def _has_opponent(cls, robot: str) -> bool:
        return False

    def set_task_ranges(self, **ranges: Any) -> TaskRanges:
        """Replace some initial-state ranges (``x``, ``y``, ``speed``, ``angle``, ``spin``, ``y_abs``, ``x_alt``,
        ``y_alt``, ``p_first``; see :class:`TaskRanges`) from the next reset on. Validates: an inverted or empty
        range, a range off the table or an unknown name raises ValueError and leaves the ranges unchanged."""
        self.ranges = self.ranges.with_changes(**ranges)
        return self.ranges

    def set_reward_weights(self, weights: Mapping[str, float]) -> dict[str, float]:
        """Set the importance coefficients: features not named get 0, then they are normalised to sum c^2 = 1.
        Returns the coefficients in use."""
        self.coefficients = normalise_weights(weights, self.features)
        return dict(self.coefficients)

    def joint_state(self) -> tuple[np.ndarray, np.ndarray]:
        """Robot 1's observed joint positions and velocities (of the last raw observation)."""
        obs = self.last_raw_observation
        if obs is None:
            raise RuntimeError("call reset() before joint_state()")
        return obs[6:6 + self._n], obs[6 + self._n:6 + 2 * self._n]

    @property
    def env_name(self) -> str:
        """The task's ``env_info["env_name"]``: the reference's name (``7dof-hit``, ``3dof-defend``, ...), or one in
        the same pattern for a task the reference lacks (``7dof-counter-attack``; see arena.env_info)."""
        return task_env_name(self.robot, self.task)

    def env_info(self) -> dict:
        """The challenge ``env_info`` of robot 1 (for challenge-style agents), named after this task."""
        return self.world.env_info(1, self.env_name)

    # ------------------------------------------------------------------------------------------------ episode
    def _reset_episode_state(self) -> None:
        self._steps = 0
        self._hit_step: int | None = None
        self._puck_at_hit: np.ndarray | None = None
        self._scored = False
        self._conceded = False
        self._far_end_miss: np.ndarray | None = None
        self._violated_kinds: set[str] = set()
        self._contact = False
        self.last_raw_observation: np.ndarray | None = None

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[np.ndarray, dict]:
        """Start an episode. ``options={"initial_state": InitialState | {"position", "velocity"}}`` overrides the
        draw (the evaluation harness replays pre-drawn states this way)."""
        super().reset(seed=seed)
        given = (options or {}).get("initial_state")
        world_seed = int(self.np_random.integers(2**31 - 1))
        state = self.ranges.draw(self.np_random) if given is None else self._as_state(given)
        self.initial_state = state
        self.world.reset(puck_position=state.position, puck_velocity=state.velocity, seed=world_seed)
        if self.opponent is not None:
            self.opponent.reset()
        info: dict[str, Any] = {"initial_state": state.as_dict()}
        if self.opponent_agents:
            # drawn after the initial state, so that a seed gives the same states with a pool as without one
            self.opponent_index = int(self.np_random.integers(len(self.opponent_agents)))
            self.opponent_agents[self.opponent_index].reset()
            info["opponent"] = self.opponent_index
        self._reset_episode_state()
        obs_raw = self.world.observe(1)
        self.last_raw_observation = obs_raw
        self._ee = self.world.ee_position(1, "world")
        self._ee_start = self._ee.copy()
        self._ee_velocity = np.zeros(3)
        self._puck, self._puck_velocity = self._puck_xy()
        return self._observation(obs_raw), info

    @staticmethod
    def _as_state(given: InitialState | Mapping[str, Any]) -> InitialState:
        if isinstance(given, InitialState):
            return given
        pos = tuple(float(v) for v in given["position"])
        vel = tuple(float(v) for v in given.get("velocity", (0.0, 0.0, 0.0)))
        if len(pos) != 2 or len(vel) != 3:
            raise ValueError("initial_state needs position (x, y) and velocity (vx, vy, omega)")
        return InitialState(pos, vel)  # type: ignore[arg-type]

    def _puck_xy(self) -> tuple[np.ndarray, np.ndarray]:
        pos, vel = self.world.puck_state()
        return pos[:2].copy(), vel[:2].copy()

    def _command(self, action: np.ndarray) -> np.ndarray:
        a = np.asarray(action, dtype=float)
        if a.size != 2 * self._n:
            raise ValueError(f"joint action needs {2 * self._n} values ([q; dq]), got shape {a.shape}")
        return a.reshape(2, self._n)

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict]:
        actions = [self._command(action)]
        if self.opponent is not None:
            actions.append(self.opponent.command())
        elif self.opponent_index is not None:
            agent = self.opponent_agents[self.opponent_index]
            actions.append(np.asarray(agent.draw_action(self.world.observe(2)), dtype=float))
        puck_prev, v_prev = self._puck, self._puck_velocity
        ee_prev = self._ee
        self.world.step(actions)
        self._steps += 1
        obs_raw = self.world.observe(1)
        self.last_raw_observation = obs_raw
        self._ee = self.world.ee_position(1, "world")
        self._ee_velocity = (self._ee - ee_prev) / CONTROL_DT
        self._puck, self._puck_velocity = self._puck_xy()
        puck, v = self._puck, self._puck_velocity
        _, v_full = self.world.puck_state()

        self._contact = self.world.puck_mallet_contact(1)
        first_hit = self._contact and self._hit_step is None
        hit_before = self._hit_step is not None
        if first_hit:
            self._hit_step = self._steps
            self._puck_at_hit = puck.copy()
        # the shot is judged one step after the first hit, when the puck has its velocity off the mallet
        shot = hit_before and self._steps == self._hit_step + 1
        scored = not self._scored and puck[0] > TABLE.half_length and abs(puck[1]) < TABLE.goal_half_width
        conceded = not self._conceded and puck[0] < -TABLE.half_length and abs(puck[1]) < TABLE.goal_half_width
        self._scored |= scored
        self._conceded |= conceded
        far_end_miss = None
        if self._hit_step is not None and self._far_end_miss is None and not self._scored:
            # the puck touches the opponent's end rim: seen at the rim, or bounced back inside this step
            at_rim = puck[0] >= FAR_RIM_X
            bounced = v_prev[0] > 0.0 >= v[0] and puck[0] > FAR_RIM_X - FAR_RIM_BOUNCE_ZONE
            if (at_rim or bounced) and abs(puck[1]) >= TABLE.goal_half_width - PUCK.radius:
                # the point on the rim line where it hit (Eq. 5.6 measures from there to the goal centre)
                far_end_miss = np.array([TABLE.half_length, puck[1]])
                self._far_end_miss = far_end_miss

        worst = self.world.constraint_worst(1)
        violated = [k for k, value in worst.items() if value > 0.0]
        self._violated_kinds.update(violated)

        left = (abs(puck[0]) > TABLE.half_length or abs(puck[1]) > TABLE.half_width
                or float(np.linalg.norm(v_full[:2])) > MAX_PUCK_SPEED)
        terminated = bool(left or self._task_end(puck, v))
        truncated = bool(not terminated and self._steps >= self.horizon)
        last = terminated or truncated
        success = self._success(puck, v) if last else False

        ctx = StepContext(ee=self._ee[:2], ee_prev=ee_prev[:2], ee_start=self._ee_start[:2],
                          ee_velocity=self._ee_velocity, puck=puck, puck_prev=puck_prev, puck_velocity=v,
                          puck_at_hit=self._puck_at_hit, first_hit=first_hit, hit_before=hit_before, last_step=last,
                          success=success, scored=scored, conceded=conceded, far_end_miss=far_end_miss,
                          shot=shot, violated=violated)
        values = compute_features(ctx, self.features)
        reward = weighted_reward(values, self.coefficients)
        info: dict[str, Any] = {
            "reward_features": values,
            "penalty": {"kinds": violated, "points": float(sum(KIND_POINTS[k] for k in violated)),
                        "episode_points": float(sum(KIND_POINTS[k] for k in self._violated_kinds))},
            "constraint_worst": worst,
            "hit": first_hit,
            "contact": self._contact,
        }
        warnings, dropped = self.world.take_physics_warnings()
        if warnings or dropped:
            # MuJoCo's warnings of this step, never printed (see arena.physics_log)
            info["physics_warnings"] = [message for _, message in warnings] + ([f"{dropped} more"] if dropped else [])
        if last:
            info["success"] = bool(success)
            info["is_success"] = bool(success)
        return self._observation(obs_raw), reward, terminated, truncated, info

    def render(self) -> np.ndarray | None:
        """With ``render_mode="rgb_array"``: a (360, 640, 3) uint8 frame of the current state from the
        ``render_camera`` (offscreen; set ``MUJOCO_GL=egl`` without a display). Without a render mode: None."""
        if self.render_mode is None:
            return None
        if self._renderer is None:
            self._renderer = FrameRenderer(self.world.model, self.render_camera)
        return self._renderer.render(self.world.data)

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
        super().close()

    def mallet_contact(self) -> bool:
        """Puck-mallet contact at any millisecond of the last step (``world.puck_mallet_contact(1)``)."""
        return self.world.puck_mallet_contact(1)

    def _observation(self, obs_raw: np.ndarray) -> np.ndarray:
        if self.observation_kind == "challenge":
            sp = self.observation_space
            return np.clip(obs_raw, sp.low, sp.high)
        ee_robot = self.world.ee_position(1, "robot")
        weights = np.array([self.coefficients[k] for k in self.features]) if self.observe_weights else None
        return self._layout.build(obs_raw, ee_robot, self._ee_velocity, self._contact, weights)

    # ------------------------------------------------------------------------------------------------ task rules
    @property
    def hit_step(self) -> int | None:
        """The step of the episode's first hit (None before it)."""
        return self._hit_step

    @property
    def far_end_miss(self) -> bool:
        """Whether the puck, after our hit, has reached the opponent's end rim outside the goal mouth."""
        return self._far_end_miss is not None

    def success_now(self) -> bool:
        """The task's success test on the current puck state, as if the episode ended now (a training wrapper that
        cuts an episode short judges it with this)."""
        return bool(self._success(self._puck, self._puck_velocity))

    def _task_end(self, puck: np.ndarray, v: np.ndarray) -> bool:
        raise NotImplementedError

    def _success(self, puck: np.ndarray, v: np.ndarray) -> bool:
        raise NotImplementedError
