"""The robot model: numeric dynamics through Pinocchio, plus the arm's friction and limits.

Plant (paper eq. (1)): M(q) ddq + C(q, dq) dq + g(q) + F_v dq + F_c sgn(dq) = tau.
C is the Christoffel factorisation, C_kj = sum_i c_ijk(q) dq_i with
c_ijk = 1/2 (dM_kj/dq_i + dM_ki/dq_j - dM_ij/dq_k), so that dM/dt = C + C^T (Property 3).
Units: q in rad, dq in rad/s, M in kg m^2, C in kg m^2/s, g and tau in N m.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import replace
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from sfc_verify.robot.tree import KinematicTree, tree_from_pinocchio
from sfc_verify.robot.urdf import JointSpec, Selection, UrdfArm, load_urdf
from sfc_verify.warn import InputWarning


class RobotModel:
    """A validated serial revolute arm loaded from URDF (reduced to the arm: locked joints held)."""

    def __init__(self, arm: UrdfArm) -> None:
        self.arm = arm
        self.model = arm.model
        self.data = self.model.createData()
        self.n = self.model.nv

    @classmethod
    def from_urdf(
        cls,
        path: str | Path,
        lock: Mapping[str, float] | None = None,
        tip: str | None = None,
        *,
        selection: Selection | None = None,
    ) -> RobotModel:
        """Load and validate ``path``, reduced to the arm: ``lock`` holds joints at values (rad,
        or m for prismatic joints), ``tip`` ends the arm at a link (see
        :func:`sfc_verify.robot.urdf.load_urdf`)."""
        return cls(load_urdf(path, lock, tip, selection=selection))

    def with_joint_overrides(
        self, overrides: Mapping[str, Mapping[str, Any]], source: str | Path = "<overrides>"
    ) -> RobotModel:
        """The same arm with per-joint values replacing the URDF's (``[robot.joints.NAME]``).

        ``overrides``: joint name -> {field: value} with fields of :class:`JointSpec`: ``effort``
        (N m), ``velocity`` (rad/s), ``lower``/``upper`` (rad), ``damping`` (viscous friction,
        N m s/rad), ``friction`` (Coulomb friction, N m); the caller has checked the values. The
        URDF's placeholder warnings about a value given here are dropped. ``source`` names where
        the overrides come from (for the record of what changed)."""
        by_name = {j.name: j for j in self.joints}
        unknown = [n for n in overrides if n not in by_name]
        if unknown:
            raise KeyError(f"not a joint of the arm: {', '.join(unknown)}")
        joints = tuple(replace(j, **dict(overrides.get(j.name, {}))) for j in self.joints)
        given = {
            (name, key) for name, changes in overrides.items() for key in changes
        }  # placeholder warnings are about effort, velocity, position
        drop = {("effort", "urdf.placeholder-effort"), ("velocity", "urdf.placeholder-velocity")}
        kept = []
        for w in self.arm.warnings:
            name = w.element.split("'")[1] if w.element.startswith("joint '") else None
            if name is not None and any(
                (name, key) in given and w.code == code for key, code in drop
            ):
                continue
            if (
                name is not None
                and w.code == "urdf.placeholder-position"
                and (name, "lower") in given
            ):
                continue
            kept.append(w)
        arm = replace(self.arm, joints=joints, warnings=tuple(kept), overrides_from=str(source))
        return RobotModel(arm)

    # -- description -------------------------------------------------------------------------
    @property
    def name(self) -> str:
        return self.arm.name

    @property
    def joints(self) -> tuple[JointSpec, ...]:
        return self.arm.joints

    @cached_property
    def tree(self) -> KinematicTree:
        """The arm as plain numbers, shared by the CasADi and SymPy builders."""
        return tree_from_pinocchio(self.model)

    @property
    def viscous(self) -> np.ndarray:
        """Viscous friction coefficients f_v (N m s/rad), from ``<dynamics damping>``."""
        return np.array([j.damping for j in self.joints])

    @property
    def coulomb(self) -> np.ndarray:
        """Coulomb friction levels f_c (N m), from ``<dynamics friction>``."""
        return np.array([j.friction for j in self.joints])

    @property
    def effort_limit(self) -> np.ndarray:
        """Actuator torque limits (N m), from ``<limit effort>`` (inf when absent)."""
        return np.array([j.effort for j in self.joints])

    @property
    def warnings(self) -> tuple[InputWarning, ...]:
        """What the intake found legal but suspicious (placeholder limits, odd inertias, ...)."""
        return self.arm.warnings

    @property
    def body_masses(self) -> np.ndarray:
        """Mass of each joint's body (kg): its child link plus every link fixed to it or carried by
        a locked joint before the next movable joint (Pinocchio merges them)."""
        return np.array([float(self.model.inertias[i].mass) for i in range(1, self.model.njoints)])

    @property
    def moved_masses(self) -> np.ndarray:
        """Total mass each joint moves (kg): its body and every body beyond it."""
        body = self.body_masses
        moved = body.copy()
        for i in range(self.n - 1, -1, -1):
            parent = int(self.model.parents[i + 1]) - 1
            if parent >= 0:
                moved[parent] += moved[i]
        return moved

    # -- numeric dynamics (Pinocchio) ------------------------------------------------------------
    def _q(self, q: np.ndarray) -> np.ndarray:
        q = np.asarray(q, dtype=float).reshape(-1)
        if q.shape != (self.n,):
            raise ValueError(f"expected {self.n} joint values, got {q.shape[0]}")
        return q

    def M(self, q: np.ndarray) -> np.ndarray:
        """Inertia matrix M(q) (kg m^2), symmetric."""
        M = pin.crba(self.model, self.data, self._q(q))
        return np.triu(M) + np.triu(M, 1).T

    def C(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """Coriolis/centrifugal matrix C(q, dq) in Christoffel form (kg m^2/s)."""
        return np.array(pin.computeCoriolisMatrix(self.model, self.data, self._q(q), self._q(dq)))

    def g(self, q: np.ndarray) -> np.ndarray:
        """Gravity torque vector g(q) (N m)."""
        return np.array(pin.computeGeneralizedGravity(self.model, self.data, self._q(q)))

    def christoffel(self, q: np.ndarray) -> np.ndarray:
        """Christoffel symbols c[i, j, k] = c_ijk(q) (kg m^2), with C_kj = sum_i c_ijk dq_i."""
        q = self._q(q)
        out = np.empty((self.n, self.n, self.n))
        for i in range(self.n):
            e = np.zeros(self.n)
            e[i] = 1.0
            out[i] = self.C(q, e).T  # C(q, e_i)[k, j] = c_ijk
        return out

    def dM_dq(self, q: np.ndarray) -> np.ndarray:
        """Partial derivatives D[k, i, j] = dM_ij/dq_k (kg m^2/rad), exact (Pinocchio
        derivatives)."""
        q = self._q(q)
        zero = np.zeros(self.n)
        dg = np.array(pin.computeGeneralizedGravityDerivatives(self.model, self.data, q))
        out = np.empty((self.n, self.n, self.n))
        for j in range(self.n):
            e = np.zeros(self.n)
            e[j] = 1.0
            dtau_dq = np.array(pin.computeRNEADerivatives(self.model, self.data, q, zero, e)[0])
            out[:, :, j] = (dtau_dq - dg).T  # dtau_i/dq_k = dM_ij/dq_k (column j)
        return out

    def dg_dq(self, q: np.ndarray) -> np.ndarray:
        """Jacobian of the gravity vector, G[i, j] = dg_i/dq_j (N m/rad)."""
        return np.array(pin.computeGeneralizedGravityDerivatives(self.model, self.data, self._q(q)))

    def inverse_dynamics(self, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray) -> np.ndarray:
        """Rigid-body torque M ddq + C dq + g (N m), no friction."""
        return np.array(pin.rnea(self.model, self.data, self._q(q), self._q(dq), self._q(ddq)))

    def friction(self, dq: np.ndarray) -> np.ndarray:
        """URDF friction torque F_v dq + F_c sgn(dq) (N m), sgn(0) = 0."""
        dq = self._q(dq)
        return self.viscous * dq + self.coulomb * np.sign(dq)

    def forward_dynamics(self, q: np.ndarray, dq: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """Joint accelerations (rad/s^2) of the plant with URDF friction under torque ``tau``
        (N m)."""
        q, dq = self._q(q), self._q(dq)
        return np.array(pin.aba(self.model, self.data, q, dq, self._q(tau) - self.friction(dq)))

    def summary(self, q: np.ndarray | None = None) -> dict:
        """A JSON-able description: joints, masses, friction, limits, and M(q), g(q) at ``q``."""
        q = np.zeros(self.n) if q is None else self._q(q)

        def f(x: float) -> float | str:
            return x if np.isfinite(x) else "inf"

        return {
            "schema": "sfc-verify/model/1",
            "urdf": str(self.arm.path),
            "urdf_sha256": self.arm.sha256,
            "robot": self.name,
            "dof": self.n,
            "gravity_m_s2": [float(x) for x in self.model.gravity.linear],
            "tip": self.arm.tip,
            "locked": [lj.to_dict() for lj in self.arm.locked],
            "joints": [
                {
                    "name": j.name,
                    "type": j.type,
                    "body_mass_kg": float(mb),
                    "moved_mass_kg": float(m),
                    "viscous_N_m_s_per_rad": j.damping,
                    "coulomb_N_m": j.friction,
                    "effort_limit_N_m": f(j.effort),
                    "velocity_limit_rad_s": f(j.velocity),
                    "position_limits_rad": None if j.lower is None else [j.lower, j.upper],
                }
                for j, mb, m in zip(self.joints, self.body_masses, self.moved_masses, strict=True)
            ],
            "q_rad": q.tolist(),
            "M_kg_m2": self.M(q).tolist(),
            "g_N_m": self.g(q).tolist(),
            "warnings": [w.to_dict() for w in self.warnings],
        }
