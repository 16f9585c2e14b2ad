"""The simulated world: one scene (table, puck, one or two robots) stepped at 50 Hz through the control pipeline.

:class:`AirHockeyWorld` knows physics, frames, observations and constraints; it knows nothing of rewards,
episodes or game rules, which live in tasks and the match referee.

Frames (:mod:`arena.frames`): the world origin is the centre of the table surface; robot 1 sits at (-1.51, 0, -0.1),
robot 2 at (+1.51, 0, -0.1) turned by pi. Every agent observes in its own base frame.
"""

from __future__ import annotations

import collections
import math
from collections.abc import Sequence

import mujoco
import numpy as np

from arena import physics_log
from arena.constraints import ConstraintList
from arena.control import JointController, validate_action
from arena.env_info import build_env_info, default_env_name
from arena.frames import Frame, wrap_angle
from arena.kinematics import RobotModel
from arena.mjcf import CTRL_DELAY, CTRL_HISTORY_SAMPLES, scene_xml
from arena.realism import RealismProfile, load_realism
from arena.specs import BASE_X, CONTROL_DT, SUBSTEPS, VELOCITY_FILTER_GAIN, RobotSpec, robot_spec

#: physics warnings a world keeps until they are taken (a runaway simulation warns every millisecond)
MAX_KEPT_WARNINGS = 100


class InvalidAction(ValueError):  # noqa: N818 (a public name other modules use)
    """An agent's command was rejected (wrong shape, NaN, ...); ``robot_id`` says whose."""

    def __init__(self, robot_id: int, message: str) -> None:
        super().__init__(f"robot {robot_id}: {message}")
        self.robot_id = robot_id


class _Robot:
    """Per-robot indices and pipeline state inside a world."""

    def __init__(self, world: AirHockeyWorld, robot_id: int, order: int | None) -> None:
        m, spec = world.model, world.spec
        prefix = spec.prefix(robot_id)
        self.id = robot_id
        self.frame = Frame(robot_id)
        self.qpos_idx = np.array([m.jnt_qposadr[m.joint(f"{prefix}joint_{i + 1}").id] for i in range(spec.n_joints)])
        self.dof_idx = np.array([m.jnt_dofadr[m.joint(f"{prefix}joint_{i + 1}").id] for i in range(spec.n_joints)])
        # One robot-only model (gravity off: kinematics and M, C only) serves controller, constraints and FK.
        self.kinematics = RobotModel(spec.kind, gravity=False)
        self.controller = JointController(spec, order, self.kinematics)
        self.constraints = ConstraintList(spec, self.kinematics)
        self.dq_filtered = np.zeros(spec.n_joints)
        self.ee_body = m.body(prefix + spec.ee_body).id
        if spec.kind == "iiwa14":
            self.level_qpos = np.array([m.jnt_qposadr[m.joint(f"{prefix}striker_joint_{j}").id] for j in (1, 2)])
            self.level_ctrl = np.array([m.actuator(f"{prefix}striker_level_{j}").id for j in (1, 2)])
        else:
            self.level_qpos = self.level_ctrl = None
        self.obs_history: collections.deque[np.ndarray] = collections.deque()
        self.last_noisy_puck: np.ndarray | None = None


class AirHockeyWorld:
    """A table with a puck and one or two robots of one kind, stepped at 50 Hz.

    ``interpolation_orders``: one order for all robots, or one per robot (default 3; docs/arena.md).
    ``realism``: a profile name ('ideal', 'noisy'), a :class:`RealismProfile` or a YAML path.
    ``controller_mode``: 'fast' (default) writes each control step's 20 motor commands into MuJoCo's actuator
    history and lets MuJoCo run the 20 millisecond steps alone, with the PD's D term on the simulator's joint
    velocity; 'exact' runs a Python loop every millisecond with the D term on the filtered velocity, exactly like
    the reference. Agents observe the same filtered velocity in both modes (docs/arena.md compares them).
    """

    def __init__(self, robot: str = "iiwa14", n_robots: int = 1,
                 interpolation_orders: int | None | Sequence[int | None] = 3,
                 realism: str | RealismProfile = "ideal", seed: int | None = None,
                 controller_mode: str = "fast") -> None:
        self.spec: RobotSpec = robot_spec(robot)
        self.n_robots = n_robots
        self.controller_mode = controller_mode
        self.model = mujoco.MjModel.from_xml_string(scene_xml(robot, n_robots, controller_mode))
        self.data = mujoco.MjData(self.model)
        self.realism = load_realism(realism)
        self.rng = np.random.default_rng(seed)
        if isinstance(interpolation_orders, Sequence):
            orders = list(interpolation_orders)
            if len(orders) != n_robots:
                raise ValueError(f"need {n_robots} interpolation orders, got {len(orders)}")
        else:
            orders = [interpolation_orders] * n_robots
        self.robots = [_Robot(self, rid, order) for rid, order in enumerate(orders, start=1)]
        m = self.model
        self.puck_qpos = np.array([m.jnt_qposadr[m.joint(j).id] for j in ("puck_x", "puck_y", "puck_yaw")])
        self.puck_dof = np.array([m.jnt_dofadr[m.joint(j).id] for j in ("puck_x", "puck_y", "puck_yaw")])
        # Contiguous views used by the millisecond loop (all arm motors come first in ctrl, see arena.mjcf).
        n = self.spec.n_joints
        self._n_arm = n * n_robots
        self._arm_dofs = np.concatenate([r.dof_idx for r in self.robots])
        self._kd = np.tile(self.spec.kd, n_robots)
        self._filter_a = VELOCITY_FILTER_GAIN
        if controller_mode == "fast":
            self._setup_timeline()
        # Nominal values the realism profile scales.
        self._nominal_puck_damping = m.dof_damping[self.puck_dof[:2]].copy()
        self._rim_geoms = np.array([g for g in range(m.ngeom) if m.geom_priority[g] == 1])
        self._nominal_rim_solref = m.geom_solref[self._rim_geoms].copy()
        self._link_bodies = np.array([b for b in range(m.nbody)
                                      if m.body_gravcomp[b] > 0 and m.body_mass[b] > 0.5])
        self._nominal_link_mass = m.body_mass[self._link_bodies].copy()
        self._nominal_link_inertia = m.body_inertia[self._link_bodies].copy()
        self._obs_len = 6 + 2 * n + (3 if n_robots == 2 and self.spec.kind == "iiwa14" else 0)
        # Puck-mallet contact sensors (arena.mjcf): any contact in the last control step, per robot.
        contact_ids = [m.sensor(f"{self.spec.prefix(r.id)}mallet_puck").id for r in self.robots]
        self._contact_adr = np.array([m.sensor_adr[i] for i in contact_ids])
        self._contact_hist_idx = np.array([m.sensor_historyadr[i] + 2 + SUBSTEPS + np.arange(SUBSTEPS)
                                           for i in contact_ids]) if controller_mode == "fast" else None
        self._touched = np.zeros(n_robots, dtype=bool)
        self.steps = 0
        physics_log.install()
        #: MuJoCo's warnings since the last :meth:`take_physics_warnings`: (control step, message)
        self.physics_warnings: list[tuple[int, str]] = []
        self.dropped_physics_warnings = 0
        self.reset()

    # ------------------------------------------------------------------------------------------------ reset
    def reset(self, puck_position: Sequence[float] = (0.0, 0.0), puck_velocity: Sequence[float] = (0.0, 0.0, 0.0),
              puck_yaw: float = 0.0, seed: int | None = None) -> None:
        """Robots at home (q0, zero velocity), the puck at a world-frame pose and velocity (vx, vy, omega)."""
        if seed is not None:
            self.rng = np.random.default_rng(seed)
        mujoco.mj_resetData(self.model, self.data)
        self._draw_model_gap()
        self.teleport_robots_home()
        self.set_puck(puck_position, puck_velocity, puck_yaw)
        for r in self.robots:
            r.obs_history.clear()
            r.last_noisy_puck = None
        self._touched = np.zeros(self.n_robots, dtype=bool)
        self.steps = 0
        self._keep_physics_warnings()

    def _keep_physics_warnings(self) -> None:
        for message in physics_log.take_pending():
            if len(self.physics_warnings) < MAX_KEPT_WARNINGS:
                self.physics_warnings.append((self.steps, message))
            else:
                self.dropped_physics_warnings += 1

    def take_physics_warnings(self) -> tuple[list[tuple[int, str]], int]:
        """MuJoCo's warnings (control step, message) since the last call, and how many more were dropped beyond
        :data:`MAX_KEPT_WARNINGS`; empties the log. They are never printed (see arena.physics_log)."""
        kept, dropped = self.physics_warnings, self.dropped_physics_warnings
        self.physics_warnings, self.dropped_physics_warnings = [], 0
        return kept, dropped

    def teleport_robots_home(self) -> None:
        """Every robot to q0 with zero velocity; the controllers restart from there."""
        d = self.data
        for r in self.robots:
            q0 = self.spec.q0
            d.qpos[r.qpos_idx] = q0
            d.qvel[r.dof_idx] = 0.0
            r.dq_filtered[:] = 0.0
            r.controller.reset(q0)
        mujoco.mj_kinematics(self.model, d)
        for r in self.robots:
            if r.level_qpos is not None:
                d.qpos[r.level_qpos] = self._level_targets(r)
        self._update_level_targets()
        mujoco.mj_forward(self.model, d)

    def set_puck(self, position: Sequence[float], velocity: Sequence[float] = (0.0, 0.0, 0.0),
                 yaw: float = 0.0) -> None:
        """Place the puck at world (x, y) with yaw, and give it (vx, vy, omega)."""
        d = self.data
        d.qpos[self.puck_qpos] = [position[0], position[1], yaw]
        d.qvel[self.puck_dof] = velocity
        mujoco.mj_forward(self.model, d)
        for r in self.robots:
            r.obs_history.clear()
            r.last_noisy_puck = None

    def _draw_model_gap(self) -> None:
        p, m = self.realism, self.model
        if not p.perturbs_model:
            return
        m.dof_damping[self.puck_dof[:2]] = self._nominal_puck_damping * self.rng.uniform(*p.puck_damping_scale)
        solref = self._nominal_rim_solref.copy()
        solref[:, 1] *= self.rng.uniform(*p.rim_damping_ratio_scale)
        m.geom_solref[self._rim_geoms] = solref
        scale = self.rng.uniform(*p.link_mass_scale, size=len(self._link_bodies))
        m.body_mass[self._link_bodies] = self._nominal_link_mass * scale
        m.body_inertia[self._link_bodies] = self._nominal_link_inertia * scale[:, None]

    # ------------------------------------------------------------------------------------------------ step
    def _level_targets(self, r: _Robot) -> np.ndarray:
        """Universal-joint angles that make the mallet axis vertical, given the rod (striker link) orientation."""
        # world -z expressed in the striker-link frame is minus the third row of the link's rotation matrix
        _, _, _, _, _, _, r20, r21, r22 = self.data.xmat[r.ee_body]
        return np.array([math.atan2(-r20, -r22), -math.asin(max(-1.0, min(1.0, -r21)))])

    def _update_level_targets(self) -> None:
        for r in self.robots:
            if r.level_ctrl is not None:
                self.data.ctrl[r.level_ctrl] = self._level_targets(r)

    def step(self, actions: Sequence[np.ndarray], validated: bool = False) -> None:
        """Advance 20 ms: each robot's action (in its interpolation order's shape) through the pipeline.

        Raises :class:`InvalidAction` (before touching the physics) if an action has the wrong shape or is not
        finite. ``validated``: the caller has already passed every action through
        :func:`arena.control.validate_action` (float arrays of the right shape, finite), so they are used as given.
        """
        if len(actions) != self.n_robots:
            raise ValueError(f"step needs {self.n_robots} actions, got {len(actions)}")
        n = self.spec.n_joints
        plans = []
        for r, action in zip(self.robots, actions, strict=True):
            if validated:
                plans.append((r, action))
                continue
            try:
                a = validate_action(action, r.controller.order, n)
            except ValueError as exc:
                raise InvalidAction(r.id, str(exc)) from None
            plans.append((r, a))
        d = self.data
        if len(plans) == 1:
            r, a = plans[0]
            base = r.controller.plan(a, d.qpos[r.qpos_idx], r.dq_filtered)
        else:
            base = np.hstack([r.controller.plan(a, d.qpos[r.qpos_idx], r.dq_filtered) for r, a in plans])
        self._update_level_targets()
        self._run_substeps(base)
        self.steps += 1
        self._keep_physics_warnings()

    def hold(self) -> None:
        """Advance 20 ms with every robot holding its last commanded position at zero velocity."""
        self.step([self.hold_command(r.id) for r in self.robots])

    def hold_command(self, robot_id: int) -> np.ndarray:
        """A command in the robot's interpolation order that holds its last commanded position."""
        r = self.robots[robot_id - 1]
        q = r.controller.segment.pos
        order = r.controller.order
        zeros = np.zeros_like(q)
        if order in (1, 2):
            return q.copy()
        if order in (3, 4, -1):
            return np.stack([q, zeros])
        if order == 5:
            return np.stack([q, zeros, zeros])
        return np.broadcast_to(np.stack([q, zeros, zeros]), (SUBSTEPS, 3, len(q))).copy()

    def _setup_timeline(self) -> None:
        """Index tables for the fast mode: motor ids, history time offsets, velocity-history gather indices."""
        m = self.model
        ns = CTRL_HISTORY_SAMPLES
        # Sample k (k < 20, counted back from the last) is stamped half a millisecond before the time at which the
        # delayed motor reads it, so zero-order hold returns exactly base[k] during sub-step k (k < 0: padding that
        # MuJoCo's per-step appends evict first).
        k = np.arange(ns) - (ns - SUBSTEPS)
        self._timeline_offsets = -CTRL_DELAY + (k - 0.5) * m.opt.timestep
        self._timeline = np.zeros((self._n_arm, ns))
        # Actuator history block = [user slot, cursor, times (ns), values (ns)], as mj_initCtrlHistory leaves it
        # (cursor = ns - 1, oldest first); written for all arm motors in one vectorised assignment.
        motor_adr = m.actuator_historyadr[: self._n_arm]
        self._ctrl_cursor_idx = motor_adr + 1
        self._ctrl_time_idx = motor_adr[:, None] + 2 + np.arange(ns)[None, :]
        self._ctrl_value_idx = self._ctrl_time_idx + ns
        # Velocity sensors: history block = [user slot, cursor, times (20), values (20)].
        adr = m.sensor_historyadr[: self._n_arm]
        self._vel_hist_idx = adr[:, None] + 2 + SUBSTEPS + np.arange(SUBSTEPS)[None, :]
        self._vel_cursor_idx = int(adr[0] + 1)
        a, b = self._filter_a, 1.0 - self._filter_a
        # Weights of the 20 recorded velocities by age (0 = newest = v(t0 + 19 ms)); the oldest, v(t0), was already
        # filtered in at the end of the previous control step, and v(t0 + 20 ms) is read from qvel directly.
        ages = np.arange(SUBSTEPS)
        age_weights = np.where(ages < SUBSTEPS - 1, a * b ** (ages + 1.0), 0.0)
        # One row per cursor position of the circular history buffer: the weight of each slot.
        slots = np.arange(SUBSTEPS)
        self._slot_weights = np.stack([age_weights[(c - slots) % SUBSTEPS] for c in range(SUBSTEPS)])
        self._decay20 = b**SUBSTEPS

    def _run_substeps(self, base: np.ndarray) -> None:
        if self.controller_mode == "fast":
            self._run_fast(base)
        else:
            self._run_exact(base)

    def _run_fast(self, base: np.ndarray) -> None:
        """Write the 20 commands of each arm motor into its ctrl history, then 20 MuJoCo steps in one call."""
        m, d = self.model, self.data
        tl = self._timeline
        tl[:, : CTRL_HISTORY_SAMPLES - SUBSTEPS] = base[0][:, None]
        tl[:, CTRL_HISTORY_SAMPLES - SUBSTEPS:] = base.T
        history = d.history
        history[self._ctrl_cursor_idx] = CTRL_HISTORY_SAMPLES - 1
        history[self._ctrl_time_idx] = self._timeline_offsets + d.time
        history[self._ctrl_value_idx] = tl
        mujoco.mj_step(m, d, SUBSTEPS)
        self._touched = (d.history[self._contact_hist_idx] > 0).any(axis=1)
        # dq_f <- b^20 dq_f + sum_i a b^(20-i) v(t0 + i ms), i = 1..20, exactly the 1 kHz filter.
        weights = self._slot_weights[int(d.history[self._vel_cursor_idx])]
        recorded = d.history[self._vel_hist_idx] @ weights
        dq = self._filter_a * d.qvel[self._arm_dofs] + recorded
        n = self.spec.n_joints
        for k, r in enumerate(self.robots):
            r.dq_filtered *= self._decay20
            r.dq_filtered += dq[k * n:(k + 1) * n]

    def _run_exact(self, base: np.ndarray) -> None:
        """The reference's 1 kHz loop: D term on the filtered velocity, one mj_step, filter update."""
        m, d = self.model, self.data
        ctrl = d.ctrl[: self._n_arm]
        qvel = d.qvel
        dofs = self._arm_dofs
        kd = self._kd
        # Track w = Kd * dq_filtered directly (w <- (1-a) w + a Kd dq): fewer array ops per millisecond.
        w = kd * np.concatenate([r.dq_filtered for r in self.robots])
        akd = self._filter_a * kd
        b = 1.0 - self._filter_a
        touched = np.zeros(self.n_robots, dtype=bool)
        for i in range(SUBSTEPS):
            np.subtract(base[i], w, out=ctrl)
            mujoco.mj_step(m, d)
            touched |= d.sensordata[self._contact_adr] > 0
            w *= b
            w += akd * qvel[dofs]
        self._touched = touched
        dq = w / kd
        n = self.spec.n_joints
        for k, r in enumerate(self.robots):
            r.dq_filtered[:] = dq[k * n:(k + 1) * n]

    # ------------------------------------------------------------------------------------------------ state
    @property
    def time(self) -> float:
        return self.steps * CONTROL_DT

    def puck_state(self) -> tuple[np.ndarray, np.ndarray]:
        """True world-frame puck (x, y, yaw) and (vx, vy, omega)."""
        return self.data.qpos[self.puck_qpos].copy(), self.data.qvel[self.puck_dof].copy()

    def joint_state(self, robot_id: int) -> tuple[np.ndarray, np.ndarray]:
        """Observed (q, filtered dq) of a robot."""
        r = self.robots[robot_id - 1]
        return self.data.qpos[r.qpos_idx].copy(), r.dq_filtered.copy()

    def ee_position(self, robot_id: int, frame: str = "robot") -> np.ndarray:
        """End-effector point from forward kinematics of the observed q, in the robot or the world frame."""
        r = self.robots[robot_id - 1]
        p = r.kinematics.ee_position(self.data.qpos[r.qpos_idx])
        return p if frame == "robot" else r.frame.point_to_world(p)

    def mallet_position(self, robot_id: int) -> np.ndarray:
        """World position of the simulated mallet cylinder centre."""
        gid = self.model.geom(f"{self.spec.prefix(robot_id)}mallet").id
        return self.data.geom_xpos[gid].copy()

    def constraint_worst(self, robot_id: int) -> dict[str, float]:
        """Worst value of each constraint kind for the observed state (> 0 = violated)."""
        r = self.robots[robot_id - 1]
        return r.constraints.worst_by_kind(self.data.qpos[r.qpos_idx], r.dq_filtered)

    def puck_mallet_contact(self, robot_id: int) -> bool:
        """Whether the puck touched this robot's mallet at any millisecond of the last control step (a MuJoCo
        contact sensor; a touch that starts and ends between two control steps counts)."""
        return bool(self._touched[robot_id - 1])

    # ------------------------------------------------------------------------------------------------ observe
    def true_observation(self, robot_id: int) -> np.ndarray:
        """The observation without realism perturbations (the reference layout, own frame; docs/arena.md)."""
        r = self.robots[robot_id - 1]
        n = self.spec.n_joints
        d = self.data
        obs = np.empty(self._obs_len)
        sign = r.frame.sign
        x, y, yaw = d.qpos[self.puck_qpos]
        vx, vy, omega = d.qvel[self.puck_dof]
        obs[0] = sign * x + BASE_X  # robot 1: x + 1.51; robot 2: 1.51 - x
        obs[1] = sign * y
        obs[2] = r.frame.yaw_to_robot(yaw)
        obs[3], obs[4], obs[5] = sign * vx, sign * vy, omega
        obs[6:6 + n] = d.qpos[r.qpos_idx]
        obs[6 + n:6 + 2 * n] = r.dq_filtered
        if self._obs_len > 6 + 2 * n:
            # The opponent's EE in its own frame (x, y, z) is (3.02 - x, -y, z) in ours: the frames are turned by pi.
            other = self.robots[2 - robot_id]
            other.kinematics.set_state(d.qpos[other.qpos_idx])
            ox, oy, oz = other.kinematics.data.xpos[other.kinematics.ee_id]
            obs[6 + 2 * n:] = (2 * BASE_X - ox, -oy, oz)
        return obs

    def observe(self, robot_id: int) -> np.ndarray:
        """The observation an agent sees: own frame, with the realism profile's noise and delay.

        Call once per control step and robot (the noise and the delay buffer advance with each call).
        """
        p = self.realism
        obs = self.true_observation(robot_id)
        r = self.robots[robot_id - 1]
        if any(p.puck_position_noise):
            obs[0:3] += self.rng.normal(0.0, p.puck_position_noise)
            obs[2] = wrap_angle(obs[2])
        if p.puck_velocity_from_positions:
            prev = r.last_noisy_puck
            r.last_noisy_puck = obs[0:3].copy()
            if prev is not None:
                diff = obs[0:3] - prev
                diff[2] = wrap_angle(diff[2])
                obs[3:6] = diff / CONTROL_DT
        if p.observation_delay_steps:
            r.obs_history.append(obs)
            while len(r.obs_history) > p.observation_delay_steps + 1:
                r.obs_history.popleft()
            obs = r.obs_history[0].copy()
        return obs

    @property
    def interpolation_orders(self) -> tuple[int | None, ...]:
        """Each robot's interpolation order, robot 1 first."""
        return tuple(r.controller.order for r in self.robots)

    def env_info(self, robot_id: int = 1, env_name: str | None = None) -> dict:
        """The reference framework's ``env_info`` for one robot (see arena.env_info). ``env_name``: the task's
        name; by default the world's own (``tournament`` for two robots, ``7dof``/``3dof`` for one)."""
        name = default_env_name(self.spec.kind, self.n_robots) if env_name is None else env_name
        return build_env_info(self.spec, self.n_robots, self.interpolation_orders, name, robot_id)
