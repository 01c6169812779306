"""The whole pipeline for one scenario, as one JSON-able record (schema ``sfc-verify/report/1``).

scenario -> robot model -> SFC (guidelines, constants) -> robot constants (book, tight) ->
conditions (63), (78a), (78b), (80) per variant -> feasible gamma set -> what-if -> simulation
(optional) -> record. Renderers (Markdown, LaTeX, JSON) read the record and compute nothing
themselves.
"""

from __future__ import annotations

import hashlib
import math
import platform
import sys
from dataclasses import dataclass
from datetime import datetime, timezone
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np

from sfc_verify import __version__, whatif
from sfc_verify.analysis import AnalysisSpec, parse_analysis  # noqa: F401  (re-exported)
from sfc_verify.bounds.robot_constants import robot_constants
from sfc_verify.conditions import INPUTS, Quantity, evaluate, feasible_gamma, overall_verdict
from sfc_verify.experiment import load_experiment
from sfc_verify.fuzzy import load_sfc
from sfc_verify.fuzzy_constants import spec_constants
from sfc_verify.fuzzy_guidelines import require_sectorial
from sfc_verify.inputs import load_checked
from sfc_verify.report.format import VOLATILE_KEYS  # noqa: F401  (re-exported for comparisons)
from sfc_verify.resources import sim_dir, urdf_dir
from sfc_verify.robot.model import RobotModel
from sfc_verify.scenario import Scenario

SCHEMA = "sfc-verify/report/1"
VARIANTS = ("book", "tight")


@dataclass(frozen=True)
class Verification:
    """The record plus the objects the plots are drawn from (not part of the record)."""

    record: dict[str, Any]
    scenario: Scenario
    robot: RobotModel
    sfc: Any
    constants: Any
    simulation: Any | None


def display_path(path: Path) -> str:
    """``bundled:NAME`` for the bundled files (so records do not depend on the install location)."""
    path = Path(path).resolve()
    for folder in (urdf_dir(), sim_dir()):
        try:
            return f"bundled:{path.relative_to(folder.resolve())}"
        except ValueError:
            continue
    return str(path)


def _sha256(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def _versions() -> dict[str, str]:
    out = {"python": sys.version.split()[0], "sfc-verify": __version__}
    for dist in (
        "numpy",
        "scipy",
        "pin",
        "casadi",
        "sympy",
        "cvxpy",
        "clarabel",
        "python-flint",
        "matplotlib",
        "jinja2",
    ):
        try:
            out[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            out[dist] = "not installed"
    return out


def condition_inputs(
    constants, sfc_consts, robot: RobotModel, gamma: float, variant: str
) -> dict[str, Quantity]:
    """The inputs of the conditions for one variant of the robot constants, each on its safe side."""
    q: dict[str, Quantity] = {}
    for name in ("lambda_min_M", "lambda_max_M", "k_C1", "k_h1", "k_h2", "qd_dot_max"):
        r = constants.get(name, variant)
        q[name] = Quantity(
            name, float(r.value), r.unit, r.method, bool(r.certified), variant, "bounds"
        )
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
    fv = robot.viscous
    q["lambda_min_Fv"] = Quantity(
        "lambda_min_Fv", float(fv.min()), "N m s/rad", "given", True, "", "URDF <dynamics damping>"
    )
    q["lambda_max_Fv"] = Quantity(
        "lambda_max_Fv", float(fv.max()), "N m s/rad", "given", True, "", "URDF <dynamics damping>"
    )
    q["gamma"] = Quantity(
        "gamma", float(gamma), "1/s", "given", True, "", "scenario [controllers.sfc_nn].gamma_per_s"
    )
    q["n"] = Quantity("n", float(robot.n), "", "given", True, "", "URDF")
    assert set(q) == set(INPUTS)
    return q


#: Conditions that do not use k_h2 (whose smallest valid value is not bounded from below here).
ROBUST_IDS = ("63", "78b")


def robust_failures(constants, sfc_consts, robot: RobotModel, gamma: float) -> dict[str, Any]:
    """(63) and (78b) evaluated on the attained ends of the tight enclosures (values some (t, q)
    reaches, so every valid constant is at least as bad) and on the necessary lower bound of k_h1: a
    condition that fails here fails for every valid choice of the constants, not only for the bounds
    used."""
    q = condition_inputs(constants, sfc_consts, robot, gamma, "tight")
    att: dict[str, Quantity] = dict(q)
    for name in ("lambda_min_M", "lambda_max_M", "k_C1", "qd_dot_max"):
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
        float(nec.lower),
        nec.unit,
        nec.method,
        bool(nec.certified),
        "necessary",
        "necessary lower bound (q~ = 0 in (10))",
    )
    conds = {c.id: c for c in evaluate(att) if c.id in ROBUST_IDS}
    fails = [i for i in ROBUST_IDS if conds[i].status == "fails"]
    return {
        "ids": list(ROBUST_IDS),
        "fail_for_every_valid_bound": fails,
        "conditions": [conds[i].to_dict() for i in ROBUST_IDS],
        "explanation": (
            "evaluated with attained values (lower ends of the tight enclosures; k_h1 = "
            "k_h1_necessary) — a failure here does not depend on how the constants were bounded. "
            "(78a) and (80) use k_h2, for which no lower bound is computed."
        ),
    }


def verify(
    scenario: str | Path | Scenario | None = None,
    *,
    allow_non_sectorial: bool = False,
    simulate: bool | None = None,
    progress=None,
) -> Verification:
    """Run the pipeline on a scenario (``None``: the bundled default).

    Args:
        allow_non_sectorial: analyse an SFC that breaks a design guideline (marked in every output)
            instead of raising :class:`~sfc_verify.fuzzy_guidelines.NotSectorialError`.
        simulate: override ``[analysis].simulate``.
        progress: optional callable(str) told about each stage.
    """
    say = progress or (lambda _msg: None)
    sc, robot = load_checked(scenario)
    analysis = parse_analysis(sc.section("analysis"), sc.path)
    spec = load_sfc(sc)
    guidelines = require_sectorial(spec, allow=allow_non_sectorial)
    sectorial = guidelines.sectorial
    experiment = load_experiment(sc, robot)
    gamma = experiment.controllers.sfc_nn.gamma

    say("SFC constants")
    sfc_consts = spec_constants(spec, sectorial=sectorial)
    say("robot constants")
    constants = robot_constants(
        robot,
        sc.trajectory,
        rel_tol=analysis.rel_tol,
        budget_s=analysis.budget_s,
        trajectory_label=f"scenario {sc.name}",
    )
    say("conditions")
    inputs = {v: condition_inputs(constants, sfc_consts, robot, gamma, v) for v in VARIANTS}
    conds = {v: evaluate(inputs[v]) for v in VARIANTS}
    gsets = {v: feasible_gamma(inputs[v]) for v in VARIANTS}
    verdict = overall_verdict(conds)
    verdict_d = verdict.to_dict()
    if not sectorial:
        verdict_d["reason"] += (
            "; the controller is NOT sectorial (it breaks a design guideline), so Properties "
            "1-8 behind the conditions are not guaranteed"
        )
        if verdict_d["status"] == "proven":
            verdict_d["status"] = "unproven"

    robust = robust_failures(constants, sfc_consts, robot, gamma)

    say("what-if")
    q = inputs["tight"]

    def residual(kappa: float) -> tuple[float, float]:
        r = constants.residual_at(kappa, "tight")
        return r["k_h1"], r["k_h2"]

    delta_max = max(j.delta.value for j in sfc_consts.joints)
    what = [
        whatif.slow_down(q, residual),
        whatif.friction(q),
        whatif.fuzzy_gain(q, delta_max, [float(x) for x in robot.effort_limit]),
        whatif.lambda_min_A_needed(q),
        whatif.necessary_ad_bc(q),
        whatif.fuzzy_gain_tradeoff(q, residual),
    ]

    sim_record = sim_result = None
    do_sim = analysis.simulate if simulate is None else simulate
    if do_sim:
        say("simulation")
        from sfc_verify.simulate import run_scenario

        sim_result = run_scenario(sc)
        sim_record = sim_result.to_dict()
        sim_record.pop("plots", None)  # drawn by the report writer

    delta_check = None
    if sim_record is not None and sim_record.get("k_omega_empirical"):
        k_om = sim_record["k_omega_empirical"]
        lam_delta = float(np.min(experiment.controllers.sfc_nn.delta))
        rows = []
        for key, label in (
            ("nn_only_N_m", "NN residual only"),
            ("with_friction_N_m", "NN residual + Coulomb friction"),
        ):
            val = float(k_om[key])
            rows.append(
                {
                    "what": label,
                    "k_omega_empirical": val,
                    "status": "holds (empirical)" if lam_delta >= val else "fails (empirical)",
                }
            )
        delta_check = {
            "lambda_min_Delta": lam_delta,
            "unit": "N m",
            "rows": rows,
            "method": "sampled (simulation): an estimate, never a bound",
            "definition": k_om.get("definition", ""),
        }

    urdf_path = Path(sc.urdf)
    record = {
        "schema": SCHEMA,
        "generated_at": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        "scenario": {
            "name": sc.name,
            "description": sc.description,
            "path": display_path(sc.path),
            "sha256": _sha256(sc.path),
            "resolved": _resolved(sc, robot, spec, experiment),
        },
        "arm": {**robot.summary(), "urdf": display_path(urdf_path)},  # not the install location
        "sfc": {
            "sectorial": sectorial,
            "guidelines": guidelines.to_dict(),
            "constants": sfc_consts.to_dict(),
        },
        "constants": constants.to_dict(),
        "condition_inputs": {v: {k: x.to_dict() for k, x in inputs[v].items()} for v in VARIANTS},
        "conditions": {v: [c.to_dict() for c in conds[v]] for v in VARIANTS},
        "gamma_set": {v: gsets[v].to_dict() for v in VARIANTS},
        "verdict": verdict_d,
        "robust_failures": robust,
        "whatif": {"variant": "tight", "items": [w.to_dict() for w in what]},
        "delta_condition": delta_check,
        "simulation": sim_record,
        "reproducibility": {
            "versions": _versions(),
            "urdf": display_path(urdf_path),
            "urdf_sha256": _sha256(urdf_path),
            "scenario_sha256": _sha256(sc.path),
            "seed": experiment.controllers.sfc_nn.pretrain.seed,
            "platform": platform.platform(),
            "rel_tol": analysis.rel_tol,
        },
        "landscape": _landscape(robot, constants),
    }
    return Verification(record, sc, robot, spec, constants, sim_result)


def _landscape(robot: RobotModel, constants) -> dict[str, Any]:
    """Eigenvalues of M(q) for the plot: M of a serial arm does not depend on q1; for n = 2 it
    depends on q2 only, so a 1-D sweep is the whole landscape. For n > 2: seeded random
    configurations, sorted (an illustration, not a bound). The certified bounds are drawn over it.
    """
    if robot.n == 2:
        q2 = np.linspace(-np.pi, np.pi, 181)
        lam = np.array([np.linalg.eigvalsh(robot.M(np.array([0.0, x]))) for x in q2])
        kind, axis = "sweep over q2 (M depends on q2 only)", q2.tolist()
    else:
        rng = np.random.default_rng(0)
        qs = rng.uniform(-np.pi, np.pi, (2000, robot.n))
        lam = np.array([np.linalg.eigvalsh(robot.M(q))[[0, -1]] for q in qs])
        order = np.argsort(lam[:, 0])
        lam = lam[order]
        kind, axis = "2000 seeded random configurations, sorted by lambda_min", list(range(len(qs)))
    return {
        "kind": kind,
        "axis": axis,
        "lambda_min": lam[:, 0].tolist(),
        "lambda_max": lam[:, -1].tolist(),
        "bound_lambda_min": constants.get("lambda_min_M", "tight").value,
        "bound_lambda_max": constants.get("lambda_max_M", "tight").value,
        "unit": "kg m^2",
    }


def _resolved(sc: Scenario, robot: RobotModel, spec, experiment) -> dict[str, Any]:
    """The scenario after unit resolution (SI, rad)."""
    tr = sc.trajectory
    c = experiment.controllers
    return {
        "urdf": display_path(sc.urdf),
        "trajectory": {
            "kind": tr.kind,
            "a_rad": tr.a.tolist(),
            "b_rad": tr.b.tolist(),
            "c_rad": tr.c.tolist(),
            "d_per_s3": tr.d.tolist(),
            "w_rad_s": tr.w.tolist(),
            "slow_down": tr.slow_down,
        },
        "sfc": [
            {
                "P1_rad": None if j.partition is None else list(j.partition[0]),
                "P2_rad_s": None if j.partition is None else list(j.partition[1]),
                "Y_N_m": None if j.partition is None else list(j.partition[2]),
            }
            for j in spec.joints
        ],
        "gains": {
            "pd_ff": {
                "kp_N_m_per_rad": c.pd_ff.kp.tolist(),
                "kv_N_m_s_per_rad": c.pd_ff.kv.tolist(),
            },
            "sfc_nn": {
                "gamma_per_s": c.sfc_nn.gamma,
                "delta_N_m": c.sfc_nn.delta.tolist(),
                "r_gain": c.sfc_nn.r_gain,
                "f_gain": c.sfc_nn.f_gain,
                "hidden": c.sfc_nn.hidden,
                "activation": c.sfc_nn.activation,
            },
        },
        "friction": {
            "viscous_N_m_s_per_rad": robot.viscous.tolist(),
            "coulomb_positive_N_m": experiment.plant.coulomb_positive.tolist(),
            "coulomb_negative_N_m": experiment.plant.coulomb_negative.tolist(),
        },
    }
