"""The real arms of example-robot-data (a test dependency): every fixed-base arm it ships, with the
locks of grippers and the tip that picks one arm of a multi-arm robot, as a user would give them."""

from __future__ import annotations

import importlib.metadata
from dataclasses import dataclass, field
from pathlib import Path


def robots_dir() -> Path:
    """The ``robots/`` folder of the installed example-robot-data distribution."""
    dist = importlib.metadata.distribution("example-robot-data")
    return Path(str(dist.locate_file("cmeel.prefix/share/example-robot-data/robots")))


@dataclass(frozen=True)
class Arm:
    """One arm: its URDF (relative to :func:`robots_dir`), locks (rad or m), tip, joints left."""

    id: str
    file: str
    dof: int
    lock: dict[str, float] = field(default_factory=dict)
    tip: str | None = None

    @property
    def path(self) -> Path:
        return robots_dir() / self.file


_PANDA_FINGERS = {"panda_finger_joint1": 0.0, "panda_finger_joint2": 0.0}

#: Every fixed-base arm of example-robot-data 6.0 (``ur3.urdf`` is an empty xacro leftover, not a
#: robot), then mobile manipulators and a hand reduced to one arm or finger with ``tip``.
ARMS = [
    Arm("ur3", "ur_description/urdf/ur3_robot.urdf", 6),
    Arm("ur3_limited", "ur_description/urdf/ur3_joint_limited_robot.urdf", 6),
    Arm("ur3_gripper", "ur_description/urdf/ur3_gripper.urdf", 6),
    Arm("ur5", "ur_description/urdf/ur5_robot.urdf", 6),
    Arm("ur5_limited", "ur_description/urdf/ur5_joint_limited_robot.urdf", 6),
    Arm("ur5_gripper", "ur_description/urdf/ur5_gripper.urdf", 6),
    Arm("ur10", "ur_description/urdf/ur10_robot.urdf", 6),
    Arm("ur10_limited", "ur_description/urdf/ur10_joint_limited_robot.urdf", 6),
    Arm("panda", "panda_description/urdf/panda.urdf", 7, _PANDA_FINGERS),
    Arm("panda_collision", "panda_description/urdf/panda_collision.urdf", 7, _PANDA_FINGERS),
    Arm("kinova", "kinova_description/robots/kinova.urdf", 6),
    Arm("xarm7", "xarm_description/urdf/xarm7.urdf", 7),
    Arm("z1", "z1_description/urdf/z1.urdf", 6, {"jointGripper": 0.0}),
    Arm("so100", "so_arm_description/urdf/so100.urdf", 5, {"gripper": 0.0}),
    Arm("so101", "so_arm_description/urdf/so101.urdf", 5, {"gripper": 0.0}),
    Arm("talos_left_arm", "talos_data/robots/talos_left_arm.urdf", 6, {"gripper_left_joint": 0.0}),
    Arm("baxter_left", "baxter_description/urdf/baxter.urdf", 7, tip="left_gripper"),
    Arm("double_pendulum", "double_pendulum_description/urdf/double_pendulum.urdf", 2),
    Arm(
        "double_pendulum_continuous",
        "double_pendulum_description/urdf/double_pendulum_continuous.urdf",
        2,
    ),
    Arm(
        "double_pendulum_simple", "double_pendulum_description/urdf/double_pendulum_simple.urdf", 2
    ),
    Arm("asr_twodofs", "asr_twodof_description/urdf/TwoDofs.urdf", 2),
    Arm("finger_edu", "finger_edu_description/robots/finger_edu.urdf", 3),
    # beyond the fixed-base arms: one arm of a mobile manipulator or a humanoid, one finger
    Arm(
        "tiago_arm",
        "tiago_description/robots/tiago.urdf",
        7,
        {"torso_lift_joint": 0.15},
        tip="arm_7_link",
    ),
    Arm(
        "pr2_left_arm",
        "pr2_description/urdf/pr2.urdf",
        7,
        {"torso_lift_joint": 0.1},
        tip="l_wrist_roll_link",
    ),
    Arm("talos_torso_left_arm", "talos_data/robots/talos_reduced.urdf", 9, tip="arm_left_7_link"),
    Arm(
        "allegro_index",
        "allegro_hand_description/urdf/allegro_left_hand.urdf",
        4,
        {"joint_12.0": 0.3},
        tip="link_3.0_tip",
    ),
]
#: The fixed-base arms proper (the issue's "every fixed-base arm of example-robot-data").
FIXED_BASE = [
    a
    for a in ARMS
    if a.id not in {"tiago_arm", "pr2_left_arm", "talos_torso_left_arm", "allegro_index"}
]
BY_ID = {a.id: a for a in ARMS}


def _reference_models(arm: Arm, names: list[str]):
    """Pinocchio's own models of ``arm``, built from the original file without sfc-verify: the full
    model (continuous joints as (cos, sin)), the locked joint ids (``lock`` plus, for ``tip``, every
    joint off Pinocchio's support path of the tip frame), the reference configuration, and the
    reduced model of ``pinocchio.buildReducedModel`` (None when Pinocchio cannot build it)."""
    import numpy as np
    import pinocchio as pin

    full = pin.buildModelFromUrdf(str(arm.path))
    keep = set(names)
    if arm.tip is not None:
        support = set(full.supports[full.frames[full.getFrameId(arm.tip)].parentJoint])
        held = [j for j in range(1, full.njoints) if j not in support or full.names[j] in arm.lock]
    else:
        held = [j for j in range(1, full.njoints) if full.names[j] in arm.lock]
    assert {full.names[j] for j in range(1, full.njoints)} - {full.names[j] for j in held} == keep
    q_ref = pin.neutral(full)
    for j in held:
        value = arm.lock.get(full.names[j], 0.0)
        i, nq = full.idx_qs[j], full.nqs[j]
        q_ref[i : i + nq] = [np.cos(value), np.sin(value)] if nq == 2 else [value]
    try:
        reduced = pin.buildReducedModel(full, held, q_ref)
    except ValueError:  # so100/so101: a joint and a link share a name ("Several frames match")
        reduced = None
    return full, held, q_ref, reduced


def _set_angles(model, q_model, names: list[str], q) -> None:
    import numpy as np

    for name, value in zip(names, q, strict=True):
        j = model.getJointId(name)
        i, nq = model.idx_qs[j], model.nqs[j]
        q_model[i : i + nq] = [np.cos(value), np.sin(value)] if nq == 2 else [value]


def compare_with_pinocchio(robot, arm: Arm, samples: int = 20, seed: int = 0) -> dict[str, float]:
    """Largest difference of M(q), C(q, dq), g(q) of ``robot`` (a RobotModel) and of its CasADi
    dynamics to Pinocchio's reduced model, relative to the largest |entry| of Pinocchio's over the
    seeded random samples (q uniform inside the position limits, else in [-pi, pi]; dq ~ N(0, 1)).
    Keys: ``M``, ``C``, ``g`` (RobotModel vs buildReducedModel, or vs the rows and columns of the
    full model where Pinocchio cannot reduce it), ``M_full``, ``C_full``, ``g_full`` (vs the full
    model's rows/columns, locked joints at rest), ``M_casadi``, ``C_casadi``, ``g_casadi``, and
    ``reduced`` (1.0 when buildReducedModel was the reference)."""
    import numpy as np
    import pinocchio as pin

    from sfc_verify.robot.casadi_dynamics import build_casadi_dynamics

    names = [j.name for j in robot.joints]
    full, held, q_ref, reduced = _reference_models(arm, names)
    cd = build_casadi_dynamics(robot.tree)
    fdata = full.createData()
    rdata = reduced.createData() if reduced is not None else None
    iv = [full.idx_vs[full.getJointId(nm)] for nm in names]
    lo = np.array([-np.pi if j.lower is None else j.lower for j in robot.joints])
    hi = np.array([np.pi if j.upper is None else j.upper for j in robot.joints])
    rng = np.random.default_rng(seed)
    diff: dict[str, float] = {}
    scale: dict[str, float] = {}

    def acc(key: str, ours, ref) -> None:
        diff[key] = max(diff.get(key, 0.0), float(np.max(np.abs(np.asarray(ours) - ref))))
        scale[key] = max(scale.get(key, 0.0), float(np.max(np.abs(ref))))

    def sym(M):
        return np.triu(M) + np.triu(M, 1).T

    for _ in range(samples):
        q, dq = rng.uniform(lo, hi), rng.normal(0.0, 1.0, robot.n)
        qf = q_ref.copy()
        _set_angles(full, qf, names, q)
        dqf = np.zeros(full.nv)
        dqf[iv] = dq
        Mf = sym(pin.crba(full, fdata, qf))[np.ix_(iv, iv)]
        Cf = np.array(pin.computeCoriolisMatrix(full, fdata, qf, dqf))[np.ix_(iv, iv)]
        gf = np.array(pin.computeGeneralizedGravity(full, fdata, qf))[iv]
        if reduced is not None:
            qr = pin.neutral(reduced)
            _set_angles(reduced, qr, names, q)
            Mr = sym(pin.crba(reduced, rdata, qr))
            Cr = np.array(pin.computeCoriolisMatrix(reduced, rdata, qr, dq))
            gr = np.array(pin.computeGeneralizedGravity(reduced, rdata, qr))
        else:
            Mr, Cr, gr = Mf, Cf, gf
        M, C, g = robot.M(q), robot.C(q, dq), robot.g(q)
        for key, ours, ref in (("M", M, Mr), ("C", C, Cr), ("g", g, gr)):
            acc(key, ours, ref)
        for key, ours, ref in (("M_full", M, Mf), ("C_full", C, Cf), ("g_full", g, gf)):
            acc(key, ours, ref)
        acc("M_casadi", np.array(cd.M(q)), Mr)
        acc("C_casadi", np.array(cd.C(q, dq)), Cr)
        acc("g_casadi", np.array(cd.g(q)).ravel(), gr)
    out = {k: diff[k] / scale[k] if scale[k] > 0 else diff[k] for k in diff}
    out["reduced"] = 1.0 if reduced is not None else 0.0
    return out
