"""Tests of the ATACOM controller on the real iiwa14 model: the method's nine properties (structure, tangent and
forward invariance, error correction, braking, basis continuity, authority, height band, Jacobians; docs/atacom.md),
J_dot dq against MuJoCo, the warm-up and the API. Timing is a benchmark (benchmarks/atacom.py).

Rollouts here integrate the controller's own command (perfect tracking), so they test the method itself; the arena
with its PD tracking and filtered velocities is tested in test_atacom_arena.py. All randomness is seeded.
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest
from scipy.optimize import least_squares, lsq_linear

from arena.constraints import ConstraintList
from arena.kinematics import RobotModel
from arena.specs import IIWA14, PLANAR3
from control.atacom import AtacomConfig, AtacomController, load_atacom_config
from control.atacom.controller import box_quadratic_minimum
from control.atacom.rows import ConstraintRows

N = IIWA14.n_joints
H = IIWA14.ee_desired_height
#: forward-invariance tolerance on the controller's own (margined) rows: 5 mm or 1e-3 normalised
TOL_M = 5e-3
TOL_NORMALISED = 1e-3


@pytest.fixture(scope="module")
def ctrl() -> AtacomController:
    return AtacomController("iiwa14", load_atacom_config())


def ik(ctrl: AtacomController, target: np.ndarray) -> np.ndarray:
    """A joint configuration with the EE at ``target`` (robot frame), close to q0."""
    def residual(q: np.ndarray) -> np.ndarray:
        return np.r_[ctrl.rows.cartesian(q, np.zeros(N))[0][0] - target, 1e-3 * (q - IIWA14.q0)]
    q = least_squares(residual, IIWA14.q0, xtol=1e-12, ftol=1e-12).x
    assert np.allclose(ctrl.rows.cartesian(q, np.zeros(N))[0][0], target, atol=1e-5)
    return q


def rollout(ctrl: AtacomController, actions: np.ndarray, q: np.ndarray, dq: np.ndarray
            ) -> tuple[np.ndarray, np.ndarray]:
    """Perfect-tracking rollout: the command is fed back as the observation. Returns the visited (q, dq)."""
    ctrl.reset(q, dq)
    qs, dqs = [], []
    for a in actions:
        q, dq = ctrl.step(a, q, dq)
        qs.append(q)
        dqs.append(dq)
    return np.array(qs), np.array(dqs)


def feasible_states(ctrl: AtacomController, count: int, seed: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """Moving, feasible states drawn from a random-action rollout that starts at q0."""
    rng = np.random.default_rng(seed)
    qs, dqs = rollout(ctrl, rng.uniform(-1, 1, (40 * count, ctrl.action_dim)), IIWA14.q0.copy(), np.zeros(N))
    picks = rng.choice(len(qs), count, replace=False)
    return [(qs[i], dqs[i]) for i in picks]


def row_violation(ctrl: AtacomController, q: np.ndarray, dq: np.ndarray) -> tuple[float, float]:
    """Worst position-row value (joint rows normalised, Cartesian rows in metres) and worst velocity row."""
    rs = ctrl.rows.evaluate(q, dq)
    k = rs.inequality.k
    joint_worst = k[:N].max() / TOL_NORMALISED * TOL_M  # put both on the metre scale of TOL_M
    return max(joint_worst, k[N:].max()), rs.vel_k.max()


# ---------------------------------------------------------------------------------------------- config and API
def test_config_defaults_load_and_validate(tmp_path: Path) -> None:
    cfg = load_atacom_config(None)
    assert isinstance(cfg, AtacomConfig) and cfg.level == "acceleration"
    path = tmp_path / "atacom.yaml"
    path.write_text("slack_type: linear\nslack_beta: 20\nee_x_upper: null\n")
    cfg = load_atacom_config(path)
    assert (cfg.slack_type, cfg.slack_beta, cfg.ee_x_upper) == ("linear", 20.0, None)
    for text, key in [("zeta_ee: 0\n", "zeta_ee"), ("no_such_key: 1\n", "no_such_key"),
                      ("drift_clipping: 1\n", "drift_clipping"), ("slack_type: cubic\n", "slack_type"),
                      ("error_gain: 80\n", "error_gain"), ("acc_scale: fast\n", "acc_scale")]:
        path.write_text(text)
        with pytest.raises(ValueError, match=key):
            load_atacom_config(path)


def test_action_sanitising_and_command_shape(ctrl: AtacomController) -> None:
    c = AtacomController("iiwa14", load_atacom_config())
    q, dq = IIWA14.q0.copy(), np.zeros(N)
    c.reset(q, dq)
    cmd = c.step(np.full(N, np.nan), q, dq)
    assert cmd.shape == (2, N) and np.isfinite(cmd).all()
    assert c.warnings["nonfinite_action"] == 1
    np.testing.assert_allclose(cmd[0], q, atol=1e-3)  # a zero action from rest stays (almost) at rest
    cmd = c.step(np.full(N, 5.0), *cmd)
    assert c.warnings["clipped_action"] == 1 and np.isfinite(cmd).all()
    with pytest.raises(ValueError):
        c.step(np.zeros(N + 1), q, dq)


@pytest.mark.parametrize("joint", range(N))
def test_a_joint_past_its_limit_is_driven_back(joint: int) -> None:
    # past the limit the joint's safety bounds meet (both clipped to full speed back inside): the box-constrained
    # solve must still run (a from-scratch counter-attack run crashed there) and the command turns the joint back
    c = AtacomController("iiwa14", load_atacom_config())
    q, dq = IIWA14.q0.copy(), np.zeros(N)
    q[joint] = c.q_high[joint] + 0.3
    c.reset(q, dq)
    for action in (np.zeros(c.action_dim), np.ones(c.action_dim), -np.ones(c.action_dim)):
        c.reset(q, dq)
        cmd = c.step(action, q, dq)
        assert np.isfinite(cmd).all() and cmd[1][joint] < 0.0 and cmd[0][joint] < q[joint]
    assert c.warnings["box_solve"] > 0


@pytest.mark.parametrize("height_mode", ["band", "equality"])
def test_the_fused_rows_are_the_stacked_rows(height_mode: str) -> None:
    # the controller's one-pass rows (ConstraintRows.stacked) must equal its row-by-row stack of evaluate(), the
    # equality row of the EE height included
    c = AtacomController("iiwa14", load_atacom_config(height_mode=height_mode))
    assert c.n_equality == (height_mode == "equality")
    rng = np.random.default_rng(5)
    for _ in range(100):
        q = c.q_low + (c.q_high - c.q_low) * rng.uniform(0.05, 0.95, N)
        dq = c.vel_bar * rng.uniform(-1.0, 1.0, N)
        fused = c.rows.stacked(q, dq, c.gain)
        c_tilde, psi, JG, n_ineq = c._stack_rows(c.rows.evaluate(q, dq), dq)
        assert n_ineq == c.n_slack
        for a, b in zip(fused, (c_tilde, psi, JG), strict=True):
            np.testing.assert_array_equal(a, b)


def test_structured_solve_equals_the_general_path() -> None:
    # the structured solve (one thin QR of [I; C]) must give the least-norm command and the aligned tangent basis of
    # the general path's full QR of J_u^T, at states near the bounds too
    fast = AtacomController("iiwa14", load_atacom_config())
    general = AtacomController("iiwa14", load_atacom_config())
    general._structured = False
    rng = np.random.default_rng(11)
    for _ in range(300):
        q = fast.q_low + (fast.q_high - fast.q_low) * rng.uniform(0.05, 0.95, N)
        dq = fast.vel_bar * rng.uniform(-0.95, 0.95, N)
        action = rng.uniform(-1.0, 1.0, fast.action_dim)
        a, b = fast.solve(q, dq, action), general.solve(q, dq, action)
        np.testing.assert_allclose(a.u_aux, b.u_aux, atol=1e-9)
        np.testing.assert_allclose(a.B, b.B, atol=1e-9)
        np.testing.assert_allclose(a.command, b.command, atol=1e-7)


def test_box_quadratic_minimum_matches_bvls() -> None:
    # the box-constrained fallback's solver against SciPy's BVLS on random least-squares problems, some variables
    # pinned (low == high, a joint past its limit) and most solutions on several bounds
    rng = np.random.default_rng(3)
    on_bound = 0
    for trial in range(200):
        n = int(rng.integers(1, 9))
        A, b = rng.normal(size=(n + 4, n)), 3.0 * rng.normal(size=n + 4)
        low = -rng.uniform(0.0, 1.0, n)
        high = rng.uniform(0.0, 1.0, n)
        pinned = rng.random(n) < 0.15
        high[pinned] = low[pinned]
        x = box_quadratic_minimum(A.T @ A + 1e-6 * np.eye(n), A.T @ b, low, high)
        fit = lsq_linear(np.vstack([A, 1e-3 * np.eye(n)]), np.r_[b, np.zeros(n)],
                         bounds=(low, np.maximum(high, low + 1e-12)), method="bvls", tol=1e-14)
        np.testing.assert_allclose(x, np.clip(fit.x, low, high), atol=1e-7, err_msg=f"trial {trial}")
        assert (x >= low).all() and (x <= high).all()
        on_bound += int(((x == low) | (x == high)).sum() >= 2)
    assert on_bound > 50  # the problems exercise the active set, not only the unconstrained minimum
    with pytest.raises(ValueError, match="low > high"):
        box_quadratic_minimum(np.eye(2), np.zeros(2), np.ones(2), np.zeros(2))


def full_objective(J_u: np.ndarray, rhs: np.ndarray, joints: np.ndarray) -> float:
    """|J_u w - rhs|^2 + 1e-6 |w|^2 of the box-constrained fallback, with the slack rates at their best for these
    joint commands (each slack rate acts in its own row: s = -alpha e / (alpha^2 + 1e-6))."""
    k = J_u.shape[1] - N
    alpha = np.diag(J_u[:k, N:])
    e = J_u[:k, :N] @ joints - rhs[:k]
    w = np.r_[joints, -alpha * e / (alpha * alpha + 1e-6)]
    return float(np.sum((J_u @ w - rhs) ** 2) + 1e-6 * np.sum(w * w))


def test_box_solve_is_the_full_problems_minimum() -> None:
    # the fallback eliminates the free slack rates in closed form: its joint command must be the joint part of the
    # full (joints + slacks) box-constrained least squares, solved here by BVLS
    c = AtacomController("iiwa14", load_atacom_config(height_mode="equality"))
    q, dq = IIWA14.q0.copy(), np.zeros(N)
    q[3] = c.q_high[3] + 0.2
    dq[1] = 0.9 * c.vel_bar[1]
    problems = []
    solve = c._box_correction

    def record(J_u: np.ndarray, rhs: np.ndarray, low: np.ndarray, high: np.ndarray) -> np.ndarray:
        x = solve(J_u, rhs, low, high)
        problems.append((J_u.copy(), rhs.copy(), low.copy(), high.copy(), x))
        return x
    c._box_correction = record  # type: ignore[method-assign]
    c.reset(q, dq)
    c.step(np.ones(c.action_dim), q, dq)
    assert problems
    for J_u, rhs, low, high, x in problems:
        width = J_u.shape[1]
        free = np.full(width - N, np.inf)
        A, b = np.vstack([J_u, 1e-3 * np.eye(width)]), np.r_[rhs, np.zeros(width)]
        fit = lsq_linear(A, b, bounds=(np.r_[low, -free], np.r_[np.maximum(high, low + 1e-12), free]),
                         method="bvls", tol=1e-14)
        # the objective is flat to 1e-9 along some joints here (BVLS stops up to 5e-7 away): compare its values
        reference = np.clip(fit.x[:N], low, high)
        assert full_objective(J_u, rhs, x) <= full_objective(J_u, rhs, reference) * (1.0 + 1e-12)
        np.testing.assert_allclose(x, reference, atol=1e-5)


@pytest.mark.parametrize("level", ["acceleration", "velocity"])
def test_planar_and_velocity_level_stay_feasible(level: str) -> None:
    rng = np.random.default_rng(7)
    for kind, spec in (("planar3", PLANAR3), ("iiwa14", IIWA14)):
        c = AtacomController(kind, load_atacom_config(level=level))
        assert c.action_dim == spec.n_joints
        constraints = ConstraintList(spec, c.kin)
        q, dq = spec.q0.copy(), np.zeros(spec.n_joints)
        c.reset(q, dq)
        for _ in range(300):
            q, dq = c.step(rng.uniform(-1, 1, c.action_dim), q, dq)
            worst = constraints.worst_by_kind(q, dq)
            assert max(worst.values()) <= 0.0, (kind, level, worst)


def test_equality_mode_removes_one_dimension() -> None:
    c = AtacomController("iiwa14", load_atacom_config(height_mode="equality"))
    assert c.action_dim == N - 1
    rng = np.random.default_rng(2)
    qs, dqs = rollout(c, rng.uniform(-1, 1, (300, c.action_dim)), IIWA14.q0.copy(), np.zeros(N))
    z = np.array([c.rows.cartesian(q, dq)[0][0, 2] for q, dq in zip(qs[::5], dqs[::5], strict=True)])
    assert np.abs(z - H).max() < 0.01


def test_skill_projections_move_the_right_way(ctrl: AtacomController) -> None:
    q, dq = ik(ctrl, np.array([0.9, 0.0, H])), np.zeros(N)
    c = AtacomController("iiwa14", load_atacom_config())
    c.reset(q, dq)
    for _ in range(15):
        a = c.project_ee_velocity(*c.command_state, np.array([0.0, 0.5]))
        assert np.abs(a).max() <= 1.0
        q, dq = c.step(a, q, dq)
    v = c.rows.cartesian(q, dq)[1][0] @ dq
    assert v[1] > 0.35 and abs(v[0]) < 0.1 and abs(v[2]) < 0.05, v
    ddq = np.zeros(N)
    ddq[0] = 3.0
    a = ctrl.project_joint_acceleration(q, np.zeros(N), ddq)
    info = ctrl.solve(q, np.zeros(N), a)
    assert info.command[0] > 1.5 and np.abs(info.command[1:]).max() < 1.5


def test_joint_acceleration_bounds_are_the_solves_box_with_the_safety_net(
        ctrl: AtacomController) -> None:
    q = ik(ctrl, np.array([0.9, 0.0, H]))
    # the EE moving along the table, its fastest joint k at 0.95 of the bound: the safety net caps k's acceleration
    dq = np.linalg.pinv(ctrl.rows.cartesian(q, np.zeros(N))[1][0]) @ np.array([0.0, 1.0, 0.0])
    k = int(np.argmax(np.abs(dq) / ctrl.vel_bar))
    dq *= 0.95 * ctrl.vel_bar[k] / dq[k]
    low, high = ctrl.joint_acceleration_bounds(q, dq)
    assert high[k] == pytest.approx(ctrl.cfg.safety_kv * 0.05 * ctrl.vel_bar[k])
    assert (high <= ctrl.acc_bar).all() and np.allclose(low, -ctrl.acc_bar)  # moving away from a bound: the box
    # they are the box the solve keeps its command in
    info = ctrl.solve(q, dq, np.zeros(ctrl.action_dim))
    assert np.allclose(info.low * ctrl.acc_bar, low) and np.allclose(info.high * ctrl.acc_bar, high)
    velocity = AtacomController("iiwa14", load_atacom_config(None, level="velocity"))
    low, high = velocity.joint_acceleration_bounds(q, dq)
    assert np.allclose(high * velocity.dt + dq, velocity.vel_bar)  # the acceleration that reaches the bound


def test_posture_scaling_keeps_the_ee_motion_while_a_far_posture_is_pulled() -> None:
    """A posture 1.2 rad away, pulled hard, drives joints into the velocity bound: the rows then clip the EE motion
    with it (mean error 0.043 m/s of the 0.3 asked, measured); with posture_scaling the posture term yields and the
    EE moves as asked (0.008)."""
    errors = {}
    for scaling in (False, True):
        c = AtacomController("iiwa14", load_atacom_config(None, posture_scaling=scaling))
        q = ik(c, np.array([0.9, 0.0, H]))
        c.reset(q, np.zeros(N))
        posture = q + np.array([0.0, 1.0, 0.0, -1.2, 0.0, 1.2, 0.0])
        worst = []
        for step in range(40):
            q_cmd, dq_cmd = c.command_state
            a = c.project_ee_velocity(q_cmd, dq_cmd, np.array([0.0, 0.3]), posture=posture, posture_gain=30.0)
            q, dq = c.step(a, q, dq_cmd)
            if step > 10:
                v = c.rows.cartesian(q, dq)[1][0] @ dq
                worst.append(float(np.linalg.norm(v[:2] - (0.0, 0.3))))
        errors[scaling] = float(np.mean(worst))
    assert errors[False] > 0.03 and errors[True] < 0.015, errors


@pytest.mark.skipif(not hasattr(mujoco, "mj_jacDot"), reason="mj_jacDot is newer than MuJoCo 3.1.1")
def test_bias_acceleration_equals_mujoco_jac_dot(ctrl: AtacomController) -> None:
    """J_dot dq of the rows (from mj_rnePostConstraint's cacc, which MuJoCo 3.1.1 has) is mj_jacDot's J_dot times dq
    to rounding (measured worst 3.6e-15 m/s^2 over these 300 states, where |J_dot dq| reaches 18 m/s^2)."""
    model, data = ctrl.kin.model, ctrl.kin.data
    jac_dot = np.zeros((3, model.nv))
    rng = np.random.default_rng(12)
    low, high = IIWA14.joint_pos_limit
    worst = 0.0
    for _ in range(300):
        q = rng.uniform(low, high)
        dq = rng.uniform(-1.0, 1.0, N) * IIWA14.joint_vel_limit[1]
        pos, _, acc = ctrl.rows.cartesian(q, dq)  # leaves data after mj_kinematics, mj_comPos, mj_comVel at (q, dq)
        for i, body in enumerate(ctrl.rows.body_ids):
            mujoco.mj_jacDot(model, data, jac_dot, None, pos[i], body)
            worst = max(worst, float(np.abs(acc[i] - jac_dot[:, :N] @ dq).max()))
    assert worst < 1e-12, worst


def test_rows_refuse_a_model_with_gravity() -> None:
    # cacc starts from -gravity: with gravity the bias acceleration would not be J_dot dq
    with pytest.raises(ValueError, match="without gravity"):
        ConstraintRows(RobotModel("iiwa14", gravity=True), load_atacom_config())


def test_constructor_warm_up_leaves_no_trace() -> None:
    """The constructor runs a projection and a solve at q0 (the first calls of LAPACK, MuJoCo and BVLS are slow) and
    forgets them: a new controller has zero counters and no last solve, and stepping it from q0 at rest without a
    reset gives exactly the commands of a controller that has played an episode and been reset there."""
    fresh = AtacomController("iiwa14", load_atacom_config())
    assert not any(fresh.warnings.values()) and fresh.last_info is None
    used = AtacomController("iiwa14", load_atacom_config())
    rng = np.random.default_rng(13)
    rollout(used, rng.uniform(-1, 1, (60, N)), IIWA14.q0.copy(), np.zeros(N))
    used.reset(IIWA14.q0.copy(), np.zeros(N))
    states = [(IIWA14.q0.copy(), np.zeros(N))] * 2
    for _ in range(20):
        a = rng.uniform(-1, 1, N)
        commands = [c.step(a, *state) for c, state in zip((fresh, used), states, strict=True)]
        np.testing.assert_array_equal(commands[0], commands[1])
        states = [(cmd[0], cmd[1]) for cmd in commands]


# ------------------------------------------------------------------------------------------ the method's properties
def test_copy_state_from_makes_the_next_commands_equal() -> None:
    """A controller that took over another's episode state sends the same commands for the same actions; a
    controller of another config is refused."""
    rng = np.random.default_rng(12)
    source, copy = AtacomController("iiwa14"), AtacomController("iiwa14")
    q, dq = IIWA14.q0.copy(), np.zeros(7)
    source.reset(q, dq)
    copy.reset(q + 0.1, dq)  # another state that the copy must forget
    for _ in range(5):
        command = source.step(rng.uniform(-1, 1, 7), q, dq)
        q, dq = command[0], command[1]
    copy.copy_state_from(source)
    np.testing.assert_array_equal(copy.command_observation(), source.command_observation())
    for _ in range(5):
        action = rng.uniform(-1, 1, 7)
        expected = source.step(action, q, dq)
        np.testing.assert_array_equal(copy.step(action, q, dq), expected)
        q, dq = expected[0], expected[1]
    with pytest.raises(ValueError, match="same robot and ATACOM config"):
        AtacomController("iiwa14", load_atacom_config(None, ee_x_upper=1.45)).copy_state_from(source)


def test_1_structure(ctrl: AtacomController) -> None:
    rng = np.random.default_rng(11)
    K = ctrl.n_slack
    for q, dq in feasible_states(ctrl, 25, seed=1):
        info = ctrl.solve(q, dq, rng.uniform(-1, 1, ctrl.action_dim))
        B = info.B
        assert B.shape == (N + K, ctrl.action_dim)
        np.testing.assert_allclose(B.T @ B, np.eye(ctrl.action_dim), atol=1e-10)
        assert np.abs(info.J_u @ B).max() < 1e-9
        assert np.linalg.matrix_rank(info.J_u) == K == info.rank
        assert 0.0 <= info.scale <= 1.0 and np.abs(info.u).max() <= 1.0


def test_2_tangent_invariance() -> None:
    c = AtacomController("iiwa14", load_atacom_config(release_receding_rows=False))
    eps = 1e-6
    worst = 0.0
    for q, dq in feasible_states(c, 10, seed=2):
        info = c.solve(q, dq, np.zeros(N))
        alpha = np.diag(info.J_u[:, N:])
        for j in range(c.action_dim):
            b_u, b_mu = info.B[:N, j], info.B[N:, j]
            # s = (q, dq), G = [0; diag(a_bar)]: a tangent step moves dq by eps a_bar B_u and mu by eps alpha B_mu
            dq2 = dq + eps * c.acc_bar * b_u
            c2 = c._stack_rows(c.rows.evaluate(q, dq2), dq2)[0]
            # c = k_tilde + mu on the inequality rows (mu here is the solve's variable, not rebuilt)
            delta = (c2 + 0.0) - info.c_tilde + eps * alpha * b_mu
            worst = max(worst, np.abs(delta).max() / eps)
    assert worst < 1e-4, worst


@pytest.mark.parametrize("kind", ["random", "constant", "bang_bang"])
def test_3_forward_invariance(ctrl: AtacomController, kind: str) -> None:
    rng = np.random.default_rng({"random": 3, "constant": 4, "bang_bang": 5}[kind])
    episodes, steps = (50, 300) if kind == "random" else (16, 300)
    constraints = ConstraintList(IIWA14, ctrl.kin)
    worst_row = worst_vel = -np.inf
    worst_eval = -np.inf
    for _ in range(episodes):
        if kind == "random":
            actions = rng.uniform(-1, 1, (steps, N))
        elif kind == "constant":
            actions = np.tile(rng.choice([-1.0, 1.0], N), (steps, 1))
        else:
            actions = rng.choice([-1.0, 1.0], N) * (-1.0) ** (np.arange(steps)[:, None] // 5)
        qs, dqs = rollout(ctrl, actions, IIWA14.q0.copy(), np.zeros(N))
        for q, dq in zip(qs, dqs, strict=True):
            row, vel = row_violation(ctrl, q, dq)
            worst_row, worst_vel = max(worst_row, row), max(worst_vel, vel)
            worst_eval = max(worst_eval, max(constraints.worst_by_kind(q, dq).values()))
    assert worst_row <= TOL_M, worst_row
    assert worst_vel <= 0.0, worst_vel  # |dq| within the controller's velocity bound, below v_max
    assert worst_eval < 0.0, worst_eval


def test_4_error_correction() -> None:
    c = AtacomController("iiwa14", load_atacom_config())
    q = ik(c, np.array([0.85, 0.1, H + 0.015]))  # 1 cm above the 5 mm band
    c.reset(q, np.zeros(N))
    residuals = []
    dq = np.zeros(N)
    for _ in range(25):
        q, dq = c.step(np.zeros(N), q, dq)
        residuals.append(c.last_info.residual.max())
    residuals = np.array(residuals)
    assert residuals[0] > 0.05
    assert (np.diff(residuals) <= 1e-9).all(), residuals
    assert residuals[-1] <= c.cfg.slack_tol, residuals
    z = c.rows.cartesian(q, dq)[0][0, 2]
    assert abs(z - H) <= c.cfg.height_band + 1e-3


@pytest.mark.parametrize("clipping", [True, False])
def test_5_braking_before_the_wall(clipping: bool) -> None:
    c = AtacomController("iiwa14", load_atacom_config(drift_clipping=clipping))
    q = ik(c, np.array([0.9, 0.0, H]))
    dq = np.zeros(N)
    dq[0] = 0.8 * IIWA14.joint_vel_limit[1, 0]  # joint 1 swings the EE toward +y (the wall) at ~0.7 m/s
    assert (c.rows.cartesian(q, dq)[1][0] @ dq)[1] > 0.5
    c.reset(q, dq)
    ys, effort = [], 0.0
    for _ in range(100):
        q, dq = c.step(np.zeros(N), q, dq)
        ys.append(c.rows.cartesian(q, dq)[0][0, 1])
        effort += np.abs(c.last_info.u).sum()
    assert max(ys) <= c.rows.y_bound + 1e-3, max(ys)
    # at the end the approach speed respects the viability row: v_y <= zeta (y_bound - y)
    row = c.rows.inequality_names.index("ee_y_upper")
    assert c.last_info.c_tilde[row] <= 1e-3
    print(f"drift clipping {clipping}: max y {max(ys):.4f} (bound {c.rows.y_bound:.4f}), effort {effort:.2f}")


def test_6_basis_continuity() -> None:
    # Row release switches rows on and off by design; this test is about the basis of one fixed set of rows. With the
    # height band, the pinned height direction leaves N^T T0 (nearly) singular, where the Procrustes solution is not
    # unique: test the basis with the height as an equality row, where N^T T0 is well conditioned.
    options = {"release_receding_rows": False, "height_mode": "equality"}
    smooth = AtacomController("iiwa14", load_atacom_config(**options))
    raw = AtacomController("iiwa14", load_atacom_config(**options, basis_smoothing=False))
    rng = np.random.default_rng(6)
    q_start = ik(smooth, np.array([0.9, 0.0, H]))
    worst_smooth = worst_raw = 0.0
    for _ in range(3):
        direction = rng.normal(size=N)
        direction *= 0.01 / np.linalg.norm(direction)  # |dq step| = 0.01 rad
        previous = None
        for i in range(30):
            q = q_start + i * direction
            b_s = smooth.solve(q, np.zeros(N), np.zeros(N - 1)).B
            b_r = raw.solve(q, np.zeros(N), np.zeros(N - 1)).B
            if previous is not None:
                worst_smooth = max(worst_smooth, np.abs(b_s - previous[0]).max())
                worst_raw = max(worst_raw, np.abs(b_r - previous[1]).max())
            previous = (b_s, b_r)
    assert worst_smooth < 0.2, worst_smooth
    assert worst_raw > 5 * worst_smooth, (worst_raw, worst_smooth)


def test_7_authority() -> None:
    c = AtacomController("iiwa14", load_atacom_config())
    q = ik(c, np.array([0.9, 0.0, H]))
    # all rows slack: a very large slack gain makes the action a plain normalised joint acceleration
    loose = AtacomController("iiwa14", load_atacom_config(slack_vs=1000.0, height_band=0.0199))
    sigma = np.linalg.svd(loose.solve(q, np.zeros(N), np.zeros(N)).B[:N], compute_uv=False)
    assert sigma.min() > 0.95, sigma
    # shipped gains, interior state: the height band pins one direction by design; the other six keep authority
    sigma = np.linalg.svd(c.solve(q, np.zeros(N), np.zeros(N)).B[:N], compute_uv=False)
    assert sigma[: N - 1].min() > 0.5, sigma
    eq = AtacomController("iiwa14", load_atacom_config(height_mode="equality"))
    sigma = np.linalg.svd(eq.solve(q, np.zeros(N), np.zeros(N - 1)).B[:N], compute_uv=False)
    assert sigma.min() > 0.5, sigma


def test_8_height_band(ctrl: AtacomController) -> None:
    rng = np.random.default_rng(8)
    qs, dqs = rollout(ctrl, rng.uniform(-1, 1, (500, N)), IIWA14.q0.copy(), np.zeros(N))
    z = np.array([ctrl.rows.cartesian(q, dq)[0][0, 2] for q, dq in zip(qs, dqs, strict=True)])
    assert np.abs(z - H).max() <= ctrl.cfg.height_band + 2e-3, np.abs(z - H).max()


def test_9_jacobians_against_finite_differences(ctrl: AtacomController) -> None:
    h1, h2 = 1e-6, 1e-3
    for q, dq in feasible_states(ctrl, 5, seed=9):
        rows = ctrl.rows.evaluate(q, dq).inequality
        J_fd = np.empty_like(rows.J)
        for j in range(N):
            e = np.zeros(N)
            e[j] = h1
            J_fd[:, j] = (ctrl.rows.evaluate(q + e, dq).inequality.k - ctrl.rows.evaluate(q - e, dq).inequality.k)
        np.testing.assert_allclose(rows.J, J_fd / (2 * h1), atol=1e-5)
        # d2k/dt2 along q(t) = q + t dq (zero acceleration) is J_dot dq
        k_plus = ctrl.rows.evaluate(q + h2 * dq, dq).inequality.k
        k_minus = ctrl.rows.evaluate(q - h2 * dq, dq).inequality.k
        b_fd = (k_plus - 2 * rows.k + k_minus) / h2**2
        np.testing.assert_allclose(rows.b, b_fd, atol=1e-5)
