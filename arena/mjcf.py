"""MJCF models of the table, the puck and both robot kinds, written from the facts in :mod:`arena.specs`.

The models are generated text rather than files on disk so that robot 1 and robot 2 (two name prefixes, two
bases) and the robot-only controller models come from one description. :func:`scene_xml` returns the XML that
MuJoCo compiles, so a user can save it and open it in MuJoCo's viewer.

Design choices (documented in docs/arena.md):
- Only the mallets, the puck and the rims collide. The table surface never touches the puck or the robots (the
  reference excludes those contacts: the puck slides on joint damping alone), and arm links are display-only.
- The iiwa mallet hangs on a passive universal joint (hinges about y, then x). Two position actuators with the
  reference plugin's gains (Kp 4, Kd 0.31, +-10 N m) hold it level; their targets come from the link-7
  orientation once per control step, and MuJoCo runs the PD every millisecond.
- Gravity of the links is compensated by MuJoCo (``gravcomp`` routed through the actuators, so the torque limits
  clip it with the PD), which is exactly the gravity part of the robot-only model's inverse dynamics.
"""

from __future__ import annotations

import numpy as np

from arena.specs import BASE_X, BASE_Z, IIWA14, MALLET, PLANAR3, PUCK, TABLE, RobotSpec, robot_spec

# ---------------------------------------------------------------------------------------------------------------
# iiwa14 kinematic and inertial chain (body, pos in parent, quat in parent, range, mass, com, fullinertia,
# damping, frictionloss)
_IIWA_CHAIN = [
    ("link_1", "0 0 0.1575", "1 0 0 0", 2.96706, 8.240527, "4.0e-06 -0.033936 0.122467",
     "0.021981 0.022182 0.008234 -2.9e-07 6.3e-07 0.003285", 0.33032, 0.384477),
    ("link_2", "0 0 0.2025", "0 0 0.707107 0.707107", 2.0944, 6.357896, "0.003402 0.034792 0.046725",
     "0.015565 0.005180 0.015484 -4.1e-06 1.19e-05 0.002538", 0.21216, 0.496333),
    ("link_3", "0 0.2045 0", "0 0 0.707107 0.707107", 2.96706, 4.042756, "-0.001452 0.031526 0.133584",
     "0.010914 0.010381 0.003139 -3.5e-06 -9.1e-06 -0.002128", 0.1, 0.173951),
    ("link_4", "0 0 0.2155", "0.707107 0.707107 0 0", 2.0944, 3.642249, "-0.002527 0.053508 0.037205",
     "0.007536 0.002538 0.007206 -5.7e-06 2.8e-06 0.001256", 0.219041, 0.3751),
    ("link_5", "0 0.1845 0", "0 0 0.707107 0.707107", 2.96706, 2.580896, "0.001855 0.024573 0.080131",
     "0.005201 0.004488 0.002242 1.1e-07 9.0e-07 -0.001613", 0.185923, 0.481099),
    ("link_6", "0 0 0.2155", "0.707107 0.707107 0 0", 2.0944, 2.760564, "-0.001739 -0.001973 -0.002502",
     "0.002534 0.001821 0.002393 -1.3e-06 9.5e-07 0.000134", 0.1, 0.196149),
    ("link_7", "0 0.081 0", "0 0 0.707107 0.707107", 3.05433, 1.285417, "0.000735 0.000387 0.026460",
     "0.000151 0.000150 0.000187 -7.2e-08 2.0e-06 -3.4e-07", 0.1, 0.299238),
]
#: position of the next body in each link's frame (for the display capsules)
_IIWA_NEXT = ["0 0 0.2025", "0 0.2045 0", "0 0 0.2155", "0 0.1845 0", "0 0 0.2155", "0 0.081 0", "0 0 0.05"]
_LINK_RADII = [0.075, 0.07, 0.07, 0.065, 0.06, 0.055, 0.045]

MALLET_LEVEL_KP = 4.0
MALLET_LEVEL_KD = 0.31
MALLET_LEVEL_TORQUE = 10.0


def _fmt(v: np.ndarray | list[float]) -> str:
    return " ".join(f"{float(x):.10g}" for x in v)


#: sample slots of each arm motor's ctrl history in the "fast" controller mode: the 20 samples written per control
#: step plus one older slot for MuJoCo's per-step append to evict first (measured: the same trajectory as 40 slots;
#: fewer slots make the per-millisecond history lookup cheaper)
CTRL_HISTORY_SAMPLES = 21
#: delay of the arm motors in the "fast" mode: at sim time t a motor applies the history value stamped t - delay
CTRL_DELAY = 0.02


def _actuator_block(spec: RobotSpec, prefix: str, fast: bool) -> tuple[str, str]:
    """Arm motors (one affine actuator per joint: force = ctrl - Kp*q; the pipeline writes ctrl = Kp*q_c + D term
    + ff) and the mallet-levelling actuators. All motors come before all levelling actuators in a scene, so the
    arm controls of every robot form one contiguous block of ``ctrl``."""
    lines, level = [], []
    for i in range(spec.n_joints):
        # fast mode: force = ctrl - Kp q - Kd dq with the D term on MuJoCo's joint velocity and ctrl read from a
        # timeline written once per control step; exact mode: force = ctrl - Kp q, D term written every ms.
        kd = spec.kd[i] if fast else 0.0
        timeline = (f' delay="{CTRL_DELAY}" nsample="{CTRL_HISTORY_SAMPLES}" interp="zoh"' if fast else "")
        lines.append(
            f'<general name="{prefix}motor_{i + 1}" joint="{prefix}joint_{i + 1}" gainprm="1" '
            f'biastype="affine" biasprm="0 {-spec.kp[i]:.10g} {-kd:.10g}" ctrllimited="false" '
            f'forcelimited="false"{timeline}/>'
        )
    if spec.kind == "iiwa14":
        for j in (1, 2):
            level.append(
                f'<position name="{prefix}striker_level_{j}" joint="{prefix}striker_joint_{j}" '
                f'kp="{MALLET_LEVEL_KP}" kv="{MALLET_LEVEL_KD}" forcelimited="true" '
                f'forcerange="{-MALLET_LEVEL_TORQUE} {MALLET_LEVEL_TORQUE}" ctrllimited="false"/>'
            )
    return "\n".join(lines), "\n".join(level)


def _joint(spec: RobotSpec, prefix: str, i: int, rng: float, damping: float, friction: float,
           armature: float, with_actuation: bool) -> str:
    extra = ""
    if with_actuation:
        tau = spec.torque_limit[i]
        extra = (f' actuatorgravcomp="true" actuatorfrclimited="true" actuatorfrcrange="{-tau:.10g} {tau:.10g}"'
                 f' damping="{damping:.10g}" frictionloss="{friction:.10g}" armature="{armature:.10g}"')
    return (f'<joint name="{prefix}joint_{i + 1}" type="hinge" axis="0 0 1" limited="true" '
            f'range="{-rng:.10g} {rng:.10g}"{extra}/>')


def iiwa_body_xml(prefix: str, pos: str, quat: str, *, with_mallet: bool, with_actuation: bool) -> str:
    """The iiwa14 chain under a base body; ``with_mallet`` adds the universal joint and the mallet."""
    vis = 'contype="0" conaffinity="0" group="1" density="0"'
    parts = [f'<body name="{prefix}base" pos="{pos}" quat="{quat}">',
             f'<geom type="cylinder" size="0.09 0.05" pos="0 0 0.05" rgba="0.55 0.55 0.55 1" {vis}/>']
    for i, (name, bpos, bquat, rng, mass, com, inertia, damping, friction) in enumerate(_IIWA_CHAIN):
        armature = 0.01 if i == 6 else 0.0
        parts.append(f'<body name="{prefix}{name}" pos="{bpos}" quat="{bquat}" gravcomp="1">')
        parts.append(f'<inertial pos="{com}" mass="{mass}" fullinertia="{inertia}"/>')
        parts.append(_joint(IIWA14, prefix, i, rng, damping, friction, armature, with_actuation))
        parts.append(f'<geom type="capsule" size="{_LINK_RADII[i]}" fromto="0 0 0 {_IIWA_NEXT[i]}" '
                     f'rgba="0.95 0.5 0.1 1" {vis}/>')
    # Striker rod to the universal-joint point (the end-effector), 0.585 m along link-7 z.
    parts.append(f'<geom type="capsule" size="0.015" fromto="0 0 0.05 0 0 0.585" rgba="0.3 0.3 0.3 1" {vis}/>')
    parts.append(f'<body name="{prefix}striker_joint_link" pos="0 0 0.585" gravcomp="1">')
    parts.append('<inertial pos="0 0 0" mass="0.1" diaginertia="0.001 0.001 0.001"/>')
    if with_mallet:
        parts.append(f'<body name="{prefix}striker_mallet" pos="0 0 0">')
        parts.append('<inertial pos="0 0 0.0682827" mass="0.283" diaginertia="0.005 0.005 0.005"/>')
        for j, axis in ((1, "0 1 0"), (2, "1 0 0")):
            parts.append(f'<joint name="{prefix}striker_joint_{j}" type="hinge" axis="{axis}" limited="true" '
                         f'range="-1.5708 1.5708" damping="0"/>')
        parts.append(f'<geom type="capsule" size="0.012" fromto="0 0 0 0 0 0.02" rgba="0.3 0.3 0.3 1" {vis}/>')
        parts.append(f'<geom name="{prefix}mallet" type="cylinder" size="{MALLET.radius} 0.03" pos="0 0 0.0505" '
                     f'contype="1" conaffinity="1" condim="4" priority="0" friction="0 0 0" density="0" '
                     f'rgba="0.8 0.1 0.1 1"/>')
        parts.append('</body>')
    parts.append('</body>')
    parts.extend(['</body>'] * 7)
    parts.append('</body>')
    return "\n".join(parts)


def planar_body_xml(prefix: str, pos: str, quat: str, *, with_mallet: bool, with_actuation: bool) -> str:
    """The planar 3-DoF arm: three z hinges 0.25 above the base, links 0.55, 0.44, 0.44, EE 0.15 below the hand."""
    vis = 'contype="0" conaffinity="0" group="1" density="0"'
    ranges = PLANAR3.joint_pos_limit[1]
    bodies = [("body_1", "0 0 0.25", 3.0, "0.25 0 0", "0.064375 0.064375 0.00375", "0 0 0 0.55 0 0"),
              ("body_2", "0.55 0 0", 2.0, "0.2 0 0", "0.0335 0.0335 0.003", "0 0 0 0.44 0 0"),
              ("body_3", "0.44 0 0", 2.0, "0.2 0 0", "0.0335 0.0335 0.003", "0 0 0 0.44 0 0")]
    parts = [f'<body name="{prefix}base" pos="{pos}" quat="{quat}">',
             f'<geom type="cylinder" size="0.06 0.125" pos="0 0 0.125" rgba="0.55 0.55 0.55 1" {vis}/>']
    for i, (name, bpos, mass, com, inertia, fromto) in enumerate(bodies):
        parts.append(f'<body name="{prefix}{name}" pos="{bpos}" gravcomp="1">')
        parts.append(f'<inertial pos="{com}" mass="{mass}" diaginertia="{inertia}"/>')
        parts.append(_joint(PLANAR3, prefix, i, ranges[i], 0.0, 0.0, 0.0, with_actuation))
        parts.append(f'<geom type="capsule" size="0.03" fromto="{fromto}" rgba="0.2 0.4 0.9 1" {vis}/>')
    parts.append(f'<body name="{prefix}body_hand" pos="0.44 0 0" gravcomp="1">')
    parts.append('<inertial pos="0 0 0" mass="0.1" diaginertia="0.001 0.001 0.001"/>')
    parts.append(f'<geom type="capsule" size="0.015" fromto="0 0 0 0 0 -0.15" rgba="0.3 0.3 0.3 1" {vis}/>')
    parts.append(f'<body name="{prefix}body_ee" pos="0 0 -0.15" gravcomp="1">')
    parts.append('<inertial pos="0 0 0" mass="0.1" diaginertia="0.001 0.001 0.001"/>')
    if with_mallet:
        parts.append(f'<geom name="{prefix}mallet" type="cylinder" size="{MALLET.radius} 0.01" pos="0 0 0.01" '
                     f'contype="1" conaffinity="1" condim="4" priority="2" friction="0 0 0" density="0" '
                     f'rgba="0.8 0.1 0.1 1"/>')
    parts.extend(['</body>'] * 5)
    parts.append('</body>')
    return "\n".join(parts)


_BODY_BUILDERS = {"iiwa14": iiwa_body_xml, "planar3": planar_body_xml}
#: the goal-mouth corners (posts and bar) override the rims' sticking friction (see _table_xml)
POST_FRICTION = 'friction="0 0 0"'


def _table_xml() -> str:
    """Surface (display only), long rims, short rims with 5 mm rounded goal-mouth corners (T-2024), the puck."""
    t, p = TABLE, PUCK
    rim = ('class="rim"')
    y_in, x_in, gy = t.half_width, t.half_length, t.goal_half_width
    thick = 0.045
    corner_r = 0.005
    # Short rim: block from the goal-mouth edge (plus the rounded corner) to the long rim.
    block_lo = gy + corner_r
    block_hy = (y_in + thick - block_lo) / 2
    block_cy = block_lo + block_hy
    parts = [
        '<geom name="table_surface" type="box" size="1.064 0.609 0.0505" pos="0 0 -0.0505" '
        'contype="0" conaffinity="0" rgba="0.85 0.88 0.92 1"/>',
        '<geom name="centre_line" type="box" size="0.003 0.519 0.0002" pos="0 0 0.0002" contype="0" '
        'conaffinity="0" rgba="0.9 0.2 0.2 1"/>',
    ]
    for sign, side in ((1, "left"), (-1, "right")):
        parts.append(f'<geom name="rim_{side}" type="box" size="1.064 {thick} 0.015" '
                     f'pos="0 {sign * (y_in + thick)} 0.005" {rim}/>')
    for sx, end in ((1, "away"), (-1, "home")):
        cx = sx * (x_in + thick)
        for sy, side in ((1, "left"), (-1, "right")):
            parts.append(f'<geom name="rim_{end}_{side}" type="box" size="{thick} {block_hy:.6g} 0.015" '
                         f'pos="{cx:.6g} {sy * block_cy:.6g} 0.005" {rim}/>')
            # Rounded goal-mouth end: two 5 mm posts at the inner and outer corners, a bar between them. They are
            # frictionless: a puck at the corner touches a post and the block's face at once, and two sticking
            # contacts with different normals on a 3-DoF puck throw it out faster than it came, spinning at up to
            # 1000 rad/s (docs/arena.md, "Goal posts").
            for x_c, where in ((x_in + corner_r, "inner"), (x_in + 2 * thick - corner_r, "outer")):
                parts.append(f'<geom name="post_{end}_{side}_{where}" type="cylinder" size="{corner_r} 0.015" '
                             f'pos="{sx * x_c:.6g} {sy * block_lo:.6g} 0.005" {rim} {POST_FRICTION}/>')
            parts.append(f'<geom name="post_{end}_{side}_bar" type="box" '
                         f'size="{thick - corner_r:.6g} {corner_r} 0.015" '
                         f'pos="{cx:.6g} {sy * block_lo:.6g} 0.005" {rim} {POST_FRICTION}/>')
    parts.append('<body name="puck" pos="0 0 0">')
    parts.append(f'<inertial pos="0 0 0" mass="{p.mass}" diaginertia="2.5e-6 2.5e-6 5e-6"/>')
    parts.append(f'<joint name="puck_x" type="slide" axis="1 0 0" damping="{p.linear_damping}" limited="false"/>')
    parts.append(f'<joint name="puck_y" type="slide" axis="0 1 0" damping="{p.linear_damping}" limited="false"/>')
    parts.append(f'<joint name="puck_yaw" type="hinge" axis="0 0 1" damping="{p.yaw_damping}" limited="false"/>')
    parts.append(f'<geom name="puck" type="cylinder" size="{p.radius} 0.01" pos="0 0 0.01" condim="4" '
                 f'friction="1 0.005 0.0001" contype="1" conaffinity="1" density="0" rgba="0.1 0.1 0.1 1"/>')
    parts.append('<geom type="box" size="0.008 0.002 0.0005" pos="0.018 0 0.0205" contype="0" conaffinity="0" '
                 'density="0" rgba="0.9 0.9 0.9 1"/>')
    parts.append('</body>')
    return "\n".join(parts)


_HEADER = """<mujoco model="{name}">
<compiler angle="radian" autolimits="true"/>
<option timestep="{dt}" cone="elliptic" impratio="1" gravity="0 0 -9.81" integrator="{integrator}"/>
<size memory="4M"/>
<visual><global offwidth="1280" offheight="720"/><quality shadowsize="2048"/></visual>
<default>
  <geom condim="4" solref="0.02 0.3"/>
  <default class="rim">
    <geom type="box" priority="1" condim="6" friction="10000 0 0" solref="0.0075 0.1"
          solimp="0.99 0.999 0.001 0.5 2" contype="1" conaffinity="1" rgba="0.3 0.35 0.45 1"/>
  </default>
</default>
<asset>
  <texture name="sky" type="skybox" builtin="gradient" rgb1="0.35 0.45 0.6" rgb2="0.05 0.05 0.1" width="64"
           height="64"/>
  <texture name="floor" type="2d" builtin="checker" rgb1="0.25 0.25 0.28" rgb2="0.3 0.3 0.33" width="128"
           height="128"/>
  <material name="floor" texture="floor" texrepeat="8 8"/>
</asset>
"""


def _base_pose(robot_id: int) -> tuple[str, str]:
    x = -BASE_X if robot_id == 1 else BASE_X
    quat = "1 0 0 0" if robot_id == 1 else "0 0 0 1"
    return f"{x} 0 {BASE_Z}", quat


def scene_xml(robot: str = "iiwa14", n_robots: int = 1, controller_mode: str = "fast") -> str:
    """The MJCF of a scene: the table, the puck and one (tasks) or two (matches) robots of one kind.

    ``controller_mode`` 'fast' gives the arm motors a ctrl timeline and a native D term and adds joint-velocity
    sensors with a 20-sample history (for the observed, filtered velocity); 'exact' leaves both to Python.
    """
    if controller_mode not in ("fast", "exact"):
        raise ValueError(f"controller_mode must be 'fast' or 'exact', got {controller_mode!r}")
    fast = controller_mode == "fast"
    spec = robot_spec(robot)
    if n_robots not in (1, 2):
        raise ValueError(f"n_robots must be 1 or 2, got {n_robots}")
    build = _BODY_BUILDERS[spec.kind]
    bodies, motors, levels = [], [], []
    for rid in range(1, n_robots + 1):
        pos, quat = _base_pose(rid)
        prefix = spec.prefix(rid)
        bodies.append(build(prefix, pos, quat, with_mallet=True, with_actuation=True))
        motor_block, level_block = _actuator_block(spec, prefix, fast)
        motors.append(motor_block)
        levels.append(level_block)
    return "\n".join([
        # fast mode: the PD's D term is an actuator velocity term, which only an implicit integrator keeps stable
        # (joints 1 and 3 of the iiwa have nearly aligned axes near q0: a coupled mode with a tiny inertia);
        # exact mode applies the D term from Python as a constant torque per millisecond, like the reference.
        _HEADER.format(name=f"air_hockey_{spec.kind}_{n_robots}", dt=0.001,
                       integrator="implicitfast" if fast else "Euler"),
        "<worldbody>",
        '<light pos="0 0 3" dir="0 0 -1" diffuse="0.8 0.8 0.8" castshadow="true"/>',
        '<geom name="floor" type="plane" size="4 3 0.1" pos="0 0 -0.9" material="floor" contype="0" '
        'conaffinity="0"/>',
        '<camera name="top" pos="0 0 2.6" xyaxes="1 0 0 0 1 0" fovy="55"/>',
        '<camera name="side" pos="0 -2.6 1.6" xyaxes="1 0 0 0 0.55 0.835" fovy="50"/>',
        _table_xml(),
        *bodies,
        "</worldbody>",
        "<actuator>",
        *motors,
        *levels,
        "</actuator>",
        _sensors(spec, n_robots, fast),
        "</mujoco>",
    ])


def _sensors(spec: RobotSpec, n_robots: int, fast: bool) -> str:
    """Sensors with a 20-sample history, so one control step's every millisecond can be read back at once:
    joint velocities (fast mode: for the 1 kHz velocity filter), then puck-mallet contact of each robot (a touch
    that starts and ends between two control steps is still seen)."""
    lines = ["<sensor>"]
    history = 'nsample="20" interp="zoh"' if fast else ""
    if fast:
        for rid in range(1, n_robots + 1):
            prefix = spec.prefix(rid)
            for i in range(spec.n_joints):
                lines.append(f'<jointvel name="{prefix}dq_{i + 1}" joint="{prefix}joint_{i + 1}" {history}/>')
    for rid in range(1, n_robots + 1):
        prefix = spec.prefix(rid)
        lines.append(f'<contact name="{prefix}mallet_puck" geom1="{prefix}mallet" geom2="puck" data="found" '
                     f'num="1" {history}/>')
    lines.append("</sensor>")
    return "\n".join(lines)


def robot_only_xml(robot: str = "iiwa14", gravity: bool = True) -> str:
    """The robot alone at the origin, without mallet or table: the model the controller and agents use for
    kinematics and dynamics (``env_info['robot']['robot_model']``). Names are robot 1's."""
    spec = robot_spec(robot)
    g = "0 0 -9.81" if gravity else "0 0 0"
    body = _BODY_BUILDERS[spec.kind](spec.prefix(1), "0 0 0", "1 0 0 0", with_mallet=False, with_actuation=False)
    return "\n".join([
        f'<mujoco model="{spec.kind}_only"><compiler angle="radian" autolimits="true"/>',
        f'<option timestep="0.001" gravity="{g}"/>',
        "<worldbody>", body, "</worldbody></mujoco>",
    ])
