"""Physical facts of the world: table, puck, mallet and the two robot kinds.

Every number that the models, the controller, the constraints or the observations need lives here, once.
Values follow the Robot Air Hockey Challenge reference (2024 table version, "T-2024"); see docs/arena.md.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

#: Simulator step and control step.
SIM_DT = 0.001
SUBSTEPS = 20
CONTROL_DT = SIM_DT * SUBSTEPS

#: Robot base x offset: robot 1 sits at (-BASE_X, 0, BASE_Z) in the world, robot 2 at (+BASE_X, 0, BASE_Z) turned by pi.
BASE_X = 1.51
BASE_Z = -0.1

#: First-order low-pass filter applied to the joint velocity every 1 ms: dq_f = a*dq + (1-a)*dq_f.
VELOCITY_FILTER_GAIN = 0.274


@dataclass(frozen=True)
class TableSpec:
    """The table in the world frame (origin at the centre of the surface, top at z = 0)."""

    length: float = 1.948
    width: float = 1.038
    goal_width: float = 0.25
    #: inner faces of the rims: |x| = 0.974, |y| = 0.519
    half_length: float = 0.974
    half_width: float = 0.519
    goal_half_width: float = 0.125


@dataclass(frozen=True)
class PuckSpec:
    radius: float = 0.03165
    mass: float = 0.01
    #: slide-joint damping (N s/m); damping / mass = 0.5 1/s exponential speed decay
    linear_damping: float = 0.005
    yaw_damping: float = 2e-6


@dataclass(frozen=True)
class MalletSpec:
    radius: float = 0.04815


TABLE = TableSpec()
PUCK = PuckSpec()
MALLET = MalletSpec()


@dataclass(frozen=True)
class RobotSpec:
    """One robot kind: its joint limits, controller gains and the heights that the constraints use."""

    kind: str
    n_joints: int
    joint_pos_limit: np.ndarray  # (2, n) lower, upper
    joint_vel_limit: np.ndarray  # (2, n)
    torque_limit: np.ndarray  # (n,) symmetric
    kp: np.ndarray
    kd: np.ndarray
    q0: np.ndarray
    #: end-effector height in the robot frame that tasks hold (z of the universal joint / EE body)
    ee_desired_height: float
    #: name prefix of robot 1's bodies and joints (robot 2 uses the same with "_2")
    prefix_stem: str
    ee_body: str
    #: bodies whose frame heights are link constraints, in the reference's order (wrist, elbow); empty for the planar
    #: arm
    link_bodies: tuple[str, ...] = field(default_factory=tuple)
    universal_height: float | None = None

    @property
    def joint_acc_limit(self) -> np.ndarray:
        """The reference's (informational) acceleration limits: iiwa 10 x the velocity limits, planar fixed."""
        if self.kind == "planar3":
            return _sym([2 * np.pi, 2 * np.pi, 8 * np.pi / 3])
        return 10.0 * self.joint_vel_limit

    def prefix(self, robot_id: int) -> str:
        return f"{self.prefix_stem}_{robot_id}/"


def _sym(values: list[float]) -> np.ndarray:
    v = np.asarray(values, dtype=float)
    return np.stack([-v, v])


IIWA14 = RobotSpec(
    kind="iiwa14",
    n_joints=7,
    joint_pos_limit=_sym([2.96706, 2.0944, 2.96706, 2.0944, 2.96706, 2.0944, 3.05433]),
    joint_vel_limit=_sym(list(np.deg2rad([85.0, 85.0, 100.0, 75.0, 130.0, 135.0, 135.0]))),
    torque_limit=np.array([320.0, 320.0, 176.0, 176.0, 110.0, 40.0, 40.0]),
    kp=np.array([1500.0, 1500.0, 1200.0, 1200.0, 1000.0, 1000.0, 500.0]),
    kd=np.array([60.0, 80.0, 60.0, 30.0, 10.0, 1.0, 0.5]),
    # IK for the EE at (0.65, 0, 0.1645) with orientation R_y(5 pi / 6) (tests check the EE position).
    q0=np.array([0.0, -0.196067343, 0.0, -1.84363909, 0.0, 0.970422135, 0.0]),
    ee_desired_height=0.1645,
    prefix_stem="iiwa",
    ee_body="striker_joint_link",
    link_bodies=("link_7", "link_4"),
    universal_height=0.0645,
)

PLANAR3 = RobotSpec(
    kind="planar3",
    n_joints=3,
    joint_pos_limit=_sym([2.96706, 1.8, 2.0944]),
    joint_vel_limit=_sym([np.pi / 2, np.pi / 2, 2 * np.pi / 3]),
    torque_limit=np.array([100.0, 50.0, 30.0]),
    kp=np.array([960.0, 480.0, 240.0]),
    kd=np.array([60.0, 20.0, 4.0]),
    q0=np.array([-1.15570723, 1.30024401, 1.44280414]),
    ee_desired_height=0.1,
    prefix_stem="planar_robot",
    ee_body="body_ee",
)

ROBOTS: dict[str, RobotSpec] = {"iiwa14": IIWA14, "planar3": PLANAR3}


def robot_spec(kind: str) -> RobotSpec:
    """The spec of a robot kind, with a clear error for an unknown name."""
    try:
        return ROBOTS[kind]
    except KeyError:
        raise ValueError(f"unknown robot kind {kind!r}; choose one of {sorted(ROBOTS)}") from None
