"""The kinematic tree of a serial revolute arm as plain numbers, extracted from a Pinocchio model.

This is the one description of the arm that the numeric (Pinocchio), symbolic (CasADi SX) and
closed-form (SymPy) dynamics are all built from. Frames follow Pinocchio: joint ``i`` sits at
``placement_R[i], placement_p[i]`` in the frame of its parent joint and rotates about ``axis[i]``
(unit vector, in its own frame); the body rigidly attached to it has mass ``mass[i]`` (kg), centre
of mass ``com[i]`` (m, joint frame) and rotational inertia ``inertia[i]`` about the centre of mass
(kg m^2, joint frame). ``gravity`` is the gravity acceleration vector in the base frame (m/s^2).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin


@dataclass(frozen=True)
class KinematicTree:
    """Serial revolute chain, joint 0 attached to the base (index -1)."""

    parents: tuple[int, ...]
    placement_R: tuple[np.ndarray, ...]
    placement_p: tuple[np.ndarray, ...]
    axis: tuple[np.ndarray, ...]
    mass: tuple[float, ...]
    com: tuple[np.ndarray, ...]
    inertia: tuple[np.ndarray, ...]
    gravity: np.ndarray

    @property
    def n(self) -> int:
        """Number of joints (degrees of freedom)."""
        return len(self.parents)


_AXES = {
    "JointModelRX": (1.0, 0.0, 0.0),
    "JointModelRY": (0.0, 1.0, 0.0),
    "JointModelRZ": (0.0, 0.0, 1.0),
}


def tree_from_pinocchio(model: pin.Model) -> KinematicTree:
    """Extract the chain of a Pinocchio model whose joints are all 1-DOF revolute (nq = nv = 1)."""
    parents, Rs, ps, axes, masses, coms, inertias = [], [], [], [], [], [], []
    for jid in range(1, model.njoints):
        joint = model.joints[jid]
        name = joint.shortname()
        if name in _AXES:
            axis = np.array(_AXES[name])
        elif name == "JointModelRevoluteUnaligned":
            axis = np.array(joint.extract().axis, dtype=float)
        else:  # pragma: no cover - the URDF validator rejects these first
            raise ValueError(f"joint '{model.names[jid]}' is {name}, not a 1-DOF revolute joint")
        placement = model.jointPlacements[jid]
        inertia = model.inertias[jid]
        parents.append(int(model.parents[jid]) - 1)
        Rs.append(np.array(placement.rotation, dtype=float))
        ps.append(np.array(placement.translation, dtype=float))
        axes.append(axis / np.linalg.norm(axis))
        masses.append(float(inertia.mass))
        coms.append(np.array(inertia.lever, dtype=float))
        inertias.append(np.array(inertia.inertia, dtype=float))
    return KinematicTree(
        parents=tuple(parents),
        placement_R=tuple(Rs),
        placement_p=tuple(ps),
        axis=tuple(axes),
        mass=tuple(masses),
        com=tuple(coms),
        inertia=tuple(inertias),
        gravity=np.array(model.gravity.linear, dtype=float),
    )
