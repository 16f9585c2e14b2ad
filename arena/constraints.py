"""The challenge's constraints (docs/arena.md, "Constraints"), evaluated on the observed joint state in the robot frame.

Each constraint kind is a vector function of (q, dq); a component > 0 is a violation. The same definitions serve
the penalty accounting (every control step), ``env_info['constraints']`` (for agents that plan with them, with
Jacobians with respect to [q, dq]) and the ATACOM controller's tests.

| kind | rows | meaning |
|---|---|---|
| joint_pos_constr | 2n | q beyond 95 % of the joint position limits |
| joint_vel_constr | 2n | dq beyond 95 % of the joint velocity limits |
| ee_constr | 5 | EE x > 0.58415, -0.47085 < y < 0.47085, z within ee_desired_height +- 0.02 |
| link_constr | 2 | wrist (link 7) and elbow (link 4) frame z > 0.25 (iiwa only) |
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass

import numpy as np

from arena.kinematics import RobotModel
from arena.specs import BASE_X, MALLET, TABLE, RobotSpec

LIMIT_FRACTION = 0.95
EE_X_LOWER = BASE_X - (TABLE.half_length - MALLET.radius)  # 0.58415
EE_Y_BOUND = TABLE.half_width - MALLET.radius  # 0.47085
EE_Z_TOLERANCE = 0.02
LINK_MIN_HEIGHT = 0.25

#: penalty kinds and the name of the constraint behind each
KIND_OF_CONSTRAINT = {"joint_pos_constr": "joint_pos", "joint_vel_constr": "joint_vel", "ee_constr": "ee",
                      "link_constr": "link"}


@dataclass
class Constraint:
    """One constraint kind: ``fun(q, dq)`` (> 0 violates) and its Jacobian with respect to [q, dq]."""

    name: str
    output_dim: int
    fun: Callable[[np.ndarray, np.ndarray], np.ndarray]
    jacobian: Callable[[np.ndarray, np.ndarray], np.ndarray]


class ConstraintList:
    """The constraints of one robot, keyed like the reference's ``ConstraintList``."""

    def __init__(self, spec: RobotSpec, kinematics: RobotModel | None = None) -> None:
        self.spec = spec
        self.kin = kinematics if kinematics is not None else RobotModel(spec.kind)
        n = spec.n_joints
        self.q_bound = LIMIT_FRACTION * spec.joint_pos_limit[1]
        self.v_bound = LIMIT_FRACTION * spec.joint_vel_limit[1]
        h = spec.ee_desired_height
        self.z_band = (h - EE_Z_TOLERANCE, h + EE_Z_TOLERANCE)
        eye = np.eye(n)
        zero = np.zeros((n, n))
        self._constraints: dict[str, Constraint] = {
            "joint_pos_constr": Constraint(
                "joint_pos_constr", 2 * n, self.joint_pos,
                lambda q, dq: np.block([[eye, zero], [-eye, zero]])),
            "joint_vel_constr": Constraint(
                "joint_vel_constr", 2 * n, self.joint_vel,
                lambda q, dq: np.block([[zero, eye], [zero, -eye]])),
            "ee_constr": Constraint("ee_constr", 5, self.ee, self._ee_jacobian),
        }
        if spec.link_bodies:
            self._constraints["link_constr"] = Constraint("link_constr", len(spec.link_bodies), self.link,
                                                          self._link_jacobian)

    # -- values ---------------------------------------------------------------------------------------------
    def joint_pos(self, q: np.ndarray, dq: np.ndarray | None = None) -> np.ndarray:
        return np.concatenate([q - self.q_bound, -self.q_bound - q])

    def joint_vel(self, q: np.ndarray | None, dq: np.ndarray) -> np.ndarray:
        return np.concatenate([dq - self.v_bound, -self.v_bound - dq])

    @staticmethod
    def ee_from_position(p: np.ndarray, z_band: tuple[float, float]) -> np.ndarray:
        return np.array([EE_X_LOWER - p[0], -EE_Y_BOUND - p[1], p[1] - EE_Y_BOUND, z_band[0] - p[2],
                         p[2] - z_band[1]])

    def ee(self, q: np.ndarray, dq: np.ndarray | None = None) -> np.ndarray:
        return self.ee_from_position(self.kin.ee_position(q), self.z_band)

    def link(self, q: np.ndarray, dq: np.ndarray | None = None) -> np.ndarray:
        self.kin.set_state(q)
        return LINK_MIN_HEIGHT - self.kin.link_heights()

    def _ee_jacobian(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        self.kin.set_state(q)
        jp = self.kin.jacobian()
        rows = np.stack([-jp[0], -jp[1], jp[1], -jp[2], jp[2]])
        return np.hstack([rows, np.zeros_like(rows)])

    def _link_jacobian(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        self.kin.set_state(q)
        rows = np.stack([-self.kin.jacobian(b)[2] for b in self.kin.link_ids])
        return np.hstack([rows, np.zeros_like(rows)])

    # -- mapping interface ------------------------------------------------------------------------------------
    def keys(self) -> list[str]:
        return list(self._constraints)

    def get(self, name: str) -> Constraint:
        try:
            return self._constraints[name]
        except KeyError:
            raise KeyError(f"unknown constraint {name!r}; have {self.keys()}") from None

    def __iter__(self) -> Iterator[str]:
        return iter(self._constraints)

    def __contains__(self, name: object) -> bool:
        return name in self._constraints

    def fun(self, q: np.ndarray, dq: np.ndarray) -> dict[str, np.ndarray]:
        return {k: c.fun(q, dq) for k, c in self._constraints.items()}

    def jacobian(self, q: np.ndarray, dq: np.ndarray) -> dict[str, np.ndarray]:
        return {k: c.jacobian(q, dq) for k, c in self._constraints.items()}

    # -- per-step evaluation ----------------------------------------------------------------------------------
    def worst_by_kind(self, q: np.ndarray, dq: np.ndarray) -> dict[str, float]:
        """The largest component of each kind (> 0 = violated), with one forward-kinematics pass."""
        self.kin.set_state(q)
        xpos = self.kin.data.xpos
        x, y, z = xpos[self.kin.ee_id]
        out = {
            "joint_pos": float((np.abs(q) - self.q_bound).max()),
            "joint_vel": float((np.abs(dq) - self.v_bound).max()),
            "ee": float(max(EE_X_LOWER - x, abs(y) - EE_Y_BOUND, self.z_band[0] - z, z - self.z_band[1])),
        }
        if self.kin.link_ids:
            out["link"] = float(LINK_MIN_HEIGHT - min(xpos[b, 2] for b in self.kin.link_ids))
        return out
