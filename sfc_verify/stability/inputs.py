"""The inputs of the conditions (:data:`~sfc_verify.stability.conditions.INPUTS`) from the computed
constants, each on its safe side, and the conditions re-evaluated on attained values only.

Robot constants (lambda{M}, k_C1, k_h1, k_h2, ||dq_d||_M) come from
:class:`~sfc_verify.bounds.robot_constants.RobotConstants` (one variant, book or tight: the rigorous
end of each enclosure); the SFC constants from the fuzzy controller (lambda_min{A} = min alpha_i,
lambda_min{AB} = min alpha_i beta_i, lambda_max{Z} = max zeta_i of Property 8); F_v from the URDF;
gamma from the scenario.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sfc_verify.bounds.robot_constants import RobotConstants
from sfc_verify.fuzzy.constants import SpecConstants
from sfc_verify.jsonout import JsonRecord
from sfc_verify.stability.conditions import INPUTS, Condition, Quantity, evaluate

#: Conditions that do not use k_h2 (whose smallest valid value is not bounded from below here).
ROBUST_IDS = ("63", "78b")


#: The robot constants every condition set reads (the paper's and PD+FF's).
ROBOT_QUANTITIES = ("lambda_min_M", "lambda_max_M", "k_C1", "k_h1", "k_h2", "qd_dot_max")


def robot_quantities(constants: RobotConstants, variant: str) -> dict[str, Quantity]:
    """:data:`ROBOT_QUANTITIES` of one variant ("book" or "tight") of the robot constants, each
    the rigorous end of its enclosure, with its unit, method and certification."""
    q: dict[str, Quantity] = {}
    for name in ROBOT_QUANTITIES:
        r = constants.get(name, variant)
        q[name] = Quantity(
            name, float(r.value), r.unit, r.method, bool(r.certified), variant, "bounds"
        )
    return q


def condition_inputs(
    constants: RobotConstants,
    sfc_consts: SpecConstants,
    viscous: np.ndarray,
    gamma: float,
    variant: str,
) -> dict[str, Quantity]:
    """The inputs of the conditions for one variant of the robot constants, each on its safe side.

    Args:
        viscous: the URDF's viscous friction per joint (N m s/rad).
        gamma: the coefficient of tanh(q~) in r (1/s).
        variant: "book" or "tight".
    """
    q = robot_quantities(constants, variant)
    joints = sfc_consts.joints
    alpha = [j.alpha.value for j in joints]
    beta = [j.beta.value for j in joints]
    zeta = [j.zeta_origin.value for j in joints]
    sfc_method = joints[0].alpha.method
    exact = all(math.isfinite(a) for a in alpha + zeta)
    q["lambda_min_A"] = Quantity(
        "lambda_min_A", min(alpha), "N m", sfc_method, exact, "", "SFC: min alpha_i"
    )
    q["lambda_min_AB"] = Quantity(
        "lambda_min_AB",
        min(a * b for a, b in zip(alpha, beta, strict=True)),
        "N m",
        sfc_method,
        exact,
        "",
        "SFC: min alpha_i beta_i",
    )
    q["lambda_max_Z"] = Quantity(
        "lambda_max_Z",
        max(zeta),
        "N m s/rad",
        sfc_method,
        exact,
        "",
        "SFC: max zeta_i (Property 8)",
    )
    fv = np.asarray(viscous, dtype=float)
    urdf_damping = "URDF <dynamics damping>"
    q["lambda_min_Fv"] = Quantity(
        "lambda_min_Fv", float(fv.min()), "N m s/rad", "given", True, "", urdf_damping
    )
    q["lambda_max_Fv"] = Quantity(
        "lambda_max_Fv", float(fv.max()), "N m s/rad", "given", True, "", urdf_damping
    )
    q["gamma"] = Quantity(
        "gamma", float(gamma), "1/s", "given", True, "", "scenario [controllers.sfc_nn].gamma_per_s"
    )
    q["n"] = Quantity("n", float(len(fv)), "", "given", True, "", "URDF")
    assert set(q) == set(INPUTS)
    return q


@dataclass(frozen=True)
class RobustFailures(JsonRecord):
    """(63) and (78b) on attained values: a failure here holds for every valid set of constants."""

    ids: list[str]
    fail_for_every_valid_bound: list[str]
    conditions: list[Condition]
    explanation: str


def attained_robot(constants: RobotConstants, q: dict[str, Quantity]) -> dict[str, Quantity]:
    """``q`` with every robot constant at the attained end of its tight enclosure
    (lambda_min{M}: the upper end; the others: the lower end; k_h1: the necessary lower bound),
    i.e. what a condition would use if the bounds were exact; the other inputs unchanged."""
    att = dict(q)
    for name in ("lambda_min_M", "lambda_max_M", "k_C1", "qd_dot_max", "k_h2"):
        r = constants.get(name, "tight")
        end = r.upper if r.sense == "min" else r.lower
        att[name] = Quantity(
            name,
            float(end if end is not None else r.value),
            r.unit,
            r.method + " (attained)",
            end is not None,
            "tight",
            "attained end of the enclosure",
        )
    nec = constants.get("k_h1_necessary", "tight")
    att["k_h1"] = Quantity(
        "k_h1",
        float(nec.lower if nec.lower is not None else nec.value),
        nec.unit,
        nec.method,
        bool(nec.certified),
        "necessary",
        "necessary lower bound (q~ = 0 in (10))",
    )
    return att


def attained_inputs(
    constants: RobotConstants, sfc_consts: SpecConstants, viscous: np.ndarray, gamma: float
) -> dict[str, Quantity]:
    """The condition inputs with every robot constant at the attained end of its tight enclosure
    (:func:`attained_robot`). Used for the "undecided: bound too loose" verdict
    (:func:`sfc_verify.stability.conditions.overall_verdict`)."""
    return attained_robot(
        constants, condition_inputs(constants, sfc_consts, viscous, gamma, "tight")
    )


def robust_failures(
    constants: RobotConstants, sfc_consts: SpecConstants, viscous: np.ndarray, gamma: float
) -> RobustFailures:
    """(63) and (78b) evaluated on the attained ends of the tight enclosures (values some (t, q)
    reaches, so every valid constant is at least as bad) and on the necessary lower bound of k_h1: a
    condition that fails here fails for every valid choice of the constants, not only for the bounds
    used."""
    # (63) and (78b) do not involve k_h2: its attained end in attained_inputs changes nothing here
    att = attained_inputs(constants, sfc_consts, viscous, gamma)
    conds = {c.id: c for c in evaluate(att) if c.id in ROBUST_IDS}
    return RobustFailures(
        ids=list(ROBUST_IDS),
        fail_for_every_valid_bound=[i for i in ROBUST_IDS if conds[i].status == "fails"],
        conditions=[conds[i] for i in ROBUST_IDS],
        explanation=(
            "evaluated with attained values (lower ends of the tight enclosures; k_h1 = "
            "k_h1_necessary) — a failure here does not depend on how the constants were bounded. "
            "(78a) and (80) use k_h2, for which no lower bound is computed."
        ),
    )
