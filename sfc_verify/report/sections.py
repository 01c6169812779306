"""One builder per report section: each turns part of the typed
:class:`~sfc_verify.record.Record` into blocks (paragraphs, tables, display math, figures). Nothing
here computes a result: every number is read from the record and only formatted."""

from __future__ import annotations

from typing import Any

from sfc_verify.record import (
    AnyResolvedTrajectory,
    Record,
    ResolvedFourier,
    ResolvedQuintic,
    ResolvedTrajectory,
)
from sfc_verify.report.blocks import Box, Figure, Math, Para, Section, Table
from sfc_verify.report.certificate import certificate_summary
from sfc_verify.report.format import VOLATILE_KEYS, enclosure, num
from sfc_verify.stability.conditions import Condition

STATUS_WORD = {
    "proven": "PROVEN",
    "fails": "FAILS",
    "unproven": "UNPROVEN (holds only on uncertified constants)",
    "undecided": "UNDECIDED (bound too loose)",
}
COND_HEADER = ["id", "condition", "lhs", "", "rhs", "margin", "rel. margin", "status"]


def _kv(d: dict[str, Any]) -> str:
    """``key = value; ...`` of a descriptive block of the record (volatile keys left out)."""
    return "; ".join(f"{k} = {_val(v)}" for k, v in d.items() if k not in VOLATILE_KEYS)


def _val(v: Any) -> str:
    if isinstance(v, dict):
        return (
            "{" + ", ".join(f"{k}: {_val(x)}" for k, x in v.items() if k not in VOLATILE_KEYS) + "}"
        )
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_val(x) for x in v) + "]"
    return num(v)


def _joined(xs: list[float], digits: int = 6) -> str:
    return ", ".join(num(x, digits) for x in xs)


def _cond_rows(conds: list[Condition]) -> list[list[str]]:
    return [
        [
            f"({c.id})",
            c.title,
            num(c.lhs),
            c.relation,
            num(c.rhs),
            num(c.margin, 4),
            num(c.relative_margin, 3),
            c.display_status,
        ]
        for c in conds
    ]


def _sim_caption(stem: str) -> str:
    """The caption of a simulation figure (``sim_error``, ``sim_torque``, ``sim_weight_norms``)."""
    captions = {
        "sim_error": "Simulation: position error per joint (PD+FF, SFC+FF, SFC+ANN)",
        "sim_torque": "Simulation: applied torque per joint, effort limits dashed "
        "(PD+FF, SFC+FF, SFC+ANN)",
        "sim_weight_norms": "Simulation: SFC+ANN weight norms",
    }
    return captions.get(stem, "Simulation: " + stem.removeprefix("sim_").replace("_", " "))


def verdict(rec: Record) -> Section:
    v = rec.verdict
    s = Section("Verdict")
    for w in rec.warnings:
        if w.code.startswith("structure."):
            s.blocks.append(Para(f"Structural finding: {w.message}.", strong=True))
    s.blocks.append(
        Para(f"Verdict: {STATUS_WORD.get(v.status, v.status)}. {v.reason}.", strong=True)
    )
    s.blocks.append(
        Table(
            ["constants variant", "outcome of (63), (78a), (78b), (80)"],
            [[k, x] for k, x in v.per_variant.items()],
        )
    )
    b = rec.baseline
    s.blocks.append(
        Para(
            f"Baseline PD+FF (the paper's eq. (17) with the scenario's K_p, K_v), by its own "
            f"sufficient conditions (P63)-(P80) on the same constants: "
            f"{STATUS_WORD.get(b.verdict.status, b.verdict.status)}. {b.verdict.reason}. Like the "
            f"paper's, this analysis ignores torque saturation (section 'Baseline PD+FF').",
            strong=True,
        )
    )
    if rec.certificate is not None:
        s.blocks.append(
            Para(
                certificate_summary(rec.certificate)
                + "; see section 'What can be proven instead'.",
                strong=True,
            )
        )
    if not rec.sfc.sectorial:
        s.blocks.append(
            Para(
                "The fuzzy controller is NOT sectorial: it breaks at least one design guideline "
                "of the paper's section 3, and it was analysed only because this was asked for.",
                strong=True,
            )
        )
    if rec.warnings:
        s.blocks.append(
            Box(
                f"Warnings ({len(rec.warnings)}): legal input that is likely not what was meant",
                [f"{w.element}: {w.message}" if w.element else w.message for w in rec.warnings],
            )
        )
    s.blocks.append(
        Para(
            "These are sufficient conditions of one proof: failing them does not show "
            "instability. 'holds (not proven)' marks a condition that holds on constants not all "
            "certified (a sampled supremum can be too small). The condition on Delta is checked "
            "against an empirical k_omega from simulation only (section 'Delta and k_omega')."
        )
    )
    return s


def inputs(rec: Record) -> Section:
    sc, arm = rec.scenario, rec.arm
    res = sc.resolved
    s = Section("Inputs")
    s.blocks.append(
        Para(f"Scenario {sc.name} ({sc.path}, sha256 {sc.sha256[:16]}…): {sc.description}")
    )
    s.blocks.append(
        Para(
            f"Arm {arm.robot}, {arm.dof} DOF, URDF {res.urdf} "
            f"(sha256 {rec.reproducibility.urdf_sha256[:16]}…), "
            f"gravity {num(-arm.gravity_m_s2[2])} m/s^2."
        )
    )
    fr = res.friction
    s.blocks.append(
        Table(
            [
                "joint",
                "type",
                "moved mass (kg)",
                "f_v (N m s/rad)",
                "f_c (N m) URDF",
                "f_c+ / f_c− plant (N m)",
                "torque limit (N m)",
            ],
            [
                [
                    j.name,
                    j.type,
                    num(j.moved_mass_kg),
                    num(j.viscous_N_m_s_per_rad),
                    num(j.coulomb_N_m),
                    f"{num(fr.coulomb_positive_N_m[i])} / {num(fr.coulomb_negative_N_m[i])}",
                    num(j.effort_limit_N_m),
                ]
                for i, j in enumerate(arm.joints)
            ],
            "Arm (from the URDF)",
        )
    )
    s.blocks.append(trajectory_table(res.trajectory, arm.dof))
    s.blocks.append(
        Table(
            ["joint", "P1 (rad)", "P2 (rad/s)", "Y (N m)"],
            [
                [
                    str(i + 1),
                    _joined(j.P1_rad or [], 5),
                    _joined(j.P2_rad_s or [], 5),
                    _joined(j.Y_N_m or [], 5),
                ]
                for i, j in enumerate(res.sfc)
            ],
            "Sectorial fuzzy controller partitions (converted to SI)",
        )
    )
    nn, pd = res.gains.sfc_nn, res.gains.pd_ff
    s.blocks.append(
        Para(
            f"SFC + adaptive NN: gamma = {num(nn.gamma_per_s)} 1/s, Delta = diag("
            f"{_joined(nn.delta_N_m)}) N m, R = {_diag(nn.r_gain)}, F = {_diag(nn.f_gain)}, "
            f"L = {nn.hidden} {nn.activation} neurons. "
            f"PD+FF: K_p = diag({_joined(pd.kp_N_m_per_rad)}) N m/rad, "
            f"K_v = diag({_joined(pd.kv_N_m_s_per_rad)}) N m s/rad."
        )
    )
    return s


def trajectory_table(tr: AnyResolvedTrajectory, n: int) -> Table:
    """The desired trajectory's parameters, one row per joint (per waypoint for ``quintic``)."""
    if isinstance(tr, ResolvedTrajectory):
        return Table(
            ["joint", "a (rad)", "b (rad)", "c (rad)", "d (1/s^3)", "w (rad/s)"],
            [
                [
                    str(i + 1),
                    num(tr.a_rad[i]),
                    num(tr.b_rad[i]),
                    num(tr.c_rad[i]),
                    num(tr.d_per_s3[i]),
                    num(tr.w_rad_s[i]),
                ]
                for i in range(n)
            ],
            "Trajectory q_d(t) = a + b(1 − e^(−d t³)) + c(1 − e^(−d t³)) sin(w t)",
        )
    if isinstance(tr, ResolvedFourier):
        N = len(tr.a_rad[0])
        return Table(
            ["joint", "q0 (rad)", "a_k (rad), k = 1.." + str(N), "b_k (rad)"],
            [
                [str(i + 1), num(tr.q0_rad[i]), _joined(tr.a_rad[i], 4), _joined(tr.b_rad[i], 4)]
                for i in range(n)
            ],
            f"Trajectory q_d(t) = q0 + Σ_k a_k sin(k w t) + b_k cos(k w t), w = {num(tr.w_rad_s)} "
            "rad/s",
        )
    if isinstance(tr, ResolvedQuintic):
        return Table(
            ["waypoint", "t (s)", "q (rad), joints 1.." + str(n)],
            [
                [str(k), num(t), _joined(q, 4)]
                for k, (t, q) in enumerate(zip(tr.times_s, tr.waypoints_rad, strict=True))
            ],
            "Trajectory: rest-to-rest quintic segments through the waypoints",
        )
    return Table(
        ["file", "samples", "t range (s)", "interpolation"],
        [[tr.file, str(tr.samples), _joined(tr.t_range_s, 4), tr.interpolation]],
        "Trajectory: samples",
    )


def fuzzy_guidelines(rec: Record, figures: dict[str, str]) -> Section:
    """One table for every joint: per guideline, the joints that pass and those that fail, with the
    reason (of each failing joint, else the first joint's)."""
    s = Section("Fuzzy controller: design guidelines")
    joints = rec.sfc.guidelines.joints
    rows = []
    for k, check in enumerate(joints[0].checks):
        by_joint = [(j.joint + 1, j.checks[k]) for j in joints]
        failing = [(i, c) for i, c in by_joint if not c.passed]
        passing = [str(i) for i, c in by_joint if c.passed]
        result = ("pass: " + ", ".join(passing)) if passing else ""
        if failing:
            result += ("; " if result else "") + "FAIL: " + ", ".join(str(i) for i, _ in failing)
        reason = "; ".join(f"joint {i}: {c.reason}" for i, c in failing) or check.reason
        rows.append([check.name, result, reason])
    sectorial = [str(j.joint + 1) for j in joints if j.passed]
    caption = (
        "Every joint's controller is sectorial"
        if len(sectorial) == len(joints)
        else f"Sectorial: joint(s) {', '.join(sectorial) or 'none'}; the others are NOT"
    )
    s.blocks.append(Table(["guideline", "joints", "reason"], rows, caption))
    if "surfaces" in figures:
        s.blocks.append(Figure(figures["surfaces"], "SFC control surfaces"))
    return s


def fuzzy_constants(rec: Record) -> Section:
    s = Section("Fuzzy controller: constants")
    joints = rec.sfc.constants.joints
    names = ["rho", "zeta_sector", "zeta_origin", "alpha", "alpha_eq23", "varphi", "delta", "beta"]
    first = joints[0]
    # one row per joint, one column per constant: the table's width does not grow with the arm
    s.blocks.append(
        Table(
            ["joint"] + [f"{name} ({getattr(first, name).unit})" for name in names],
            [[str(j.joint + 1)] + [num(getattr(j, name).value) for name in names] for j in joints],
            "Computed from the controller itself (exact per partition cell); alpha_eq23 is the "
            "paper's formula. Methods: "
            + "; ".join(f"{name} {getattr(first, name).method}" for name in names),
        )
    )
    for j in joints:
        if not j.alpha_disagrees:
            continue
        ce = j.alpha_eq23_counterexample
        extra = ""
        if j.alpha_eq23_unsafe and ce:
            extra = (
                f" It is unsafe: Property 7 with it fails at q~ = {num(ce[0], 4)} rad, "
                f"dq~ = {num(ce[1], 4)} rad/s, where the ratio is {num(ce[2], 4)} N m."
            )
        s.blocks.append(
            Para(
                f"Joint {j.joint + 1}: eq. (23) gives alpha = {num(j.alpha_eq23.value)} N m, "
                f"the exact infimum is {num(j.alpha.value)} N m.{extra} "
                "The conditions use the exact value."
            )
        )
    return s


def robot_constants(rec: Record, figures: dict[str, str]) -> Section:
    s = Section("Robot constants")
    rc = rec.constants
    rows = []
    for name, variants in rc.results.items():
        for var, r in variants.items():
            rows.append(
                [
                    name,
                    var,
                    num(r.value),
                    enclosure(r.lower, r.upper),
                    r.unit,
                    r.method,
                    "yes" if r.certified else "NO",
                ]
            )
    s.blocks.append(
        Table(
            ["constant", "variant", "value used", "enclosure", "unit", "method", "certified"],
            rows,
            f"Arm {rc.robot}, trajectory: {rc.trajectory}; requested relative gap "
            f"{num(rc.rel_tol)}. The value used is the rigorous end of the enclosure (upper for a "
            "supremum, lower for lambda_min).",
        )
    )
    notes = [
        [name, var, r.note]
        for name, variants in rc.results.items()
        for var, r in variants.items()
        if r.note and var == "tight"
    ]
    if notes:
        s.blocks.append(
            Table(["constant", "variant", "how"], notes, "How each tight value was obtained")
        )
    if "landscape" in figures:
        s.blocks.append(
            Figure(figures["landscape"], "Eigenvalues of M(q) with the certified bounds")
        )
    return s


def conditions(rec: Record) -> Section:
    s = Section("Stability conditions")
    for var, conds in rec.conditions.items():
        s.blocks.append(
            Table(COND_HEADER, _cond_rows(conds), f"Conditions with the {var} constants")
        )
    rb = rec.robust_failures
    s.blocks.append(
        Table(
            COND_HEADER, _cond_rows(rb.conditions), "With attained values only: " + rb.explanation
        )
    )
    if rb.fail_for_every_valid_bound:
        s.blocks.append(
            Para(
                "Condition(s) "
                + ", ".join(f"({i})" for i in rb.fail_for_every_valid_bound)
                + " fail for every valid choice of the constants, not only for the bounds "
                "used here.",
                strong=True,
            )
        )
    for c in rec.conditions["tight"]:
        s.blocks.append(Math(f"({c.id})\\quad {c.latex}"))
    tight, book = rec.condition_inputs["tight"], rec.condition_inputs["book"]
    s.blocks.append(
        Table(
            [
                "input",
                "value (tight)",
                "value (book)",
                "unit",
                "method (tight)",
                "certified",
                "source",
            ],
            [
                [
                    k,
                    num(x.value),
                    num(book[k].value),
                    x.unit,
                    x.method,
                    "yes" if x.certified else "NO",
                    x.source,
                ]
                for k, x in tight.items()
            ],
            "Inputs of the conditions",
        )
    )
    return s


def gamma_set(rec: Record) -> Section:
    s = Section("Feasible gamma")
    for var, gs in rec.gamma_set.items():
        iv = " ∪ ".join(f"({num(a)}, {num(b)})" for a, b in gs.intervals)
        head = f"gamma ∈ {iv} 1/s" if iv else "no gamma > 0 satisfies all four conditions"
        g78 = (
            f"(78b) needs gamma < {num(gs.gamma_78b)}"
            if gs.gamma_78b is not None
            else "(78b) holds for no gamma > 0"
        )
        if gs.roots_80 and gs.roots_80[1] > 0:
            r80 = f"(80) holds for gamma in ({num(gs.roots_80[0])}, {num(gs.roots_80[1])})"
        elif gs.roots_80:
            r80 = (
                "(80) holds for no gamma > 0 (its quadratic is positive only on "
                f"({num(gs.roots_80[0])}, {num(gs.roots_80[1])}))"
            )
        else:
            r80 = "(80) holds for no gamma"
        s.blocks.append(
            Para(
                f"{var} constants: {head}. {gs.explanation}. (63) needs gamma < "
                f"{num(gs.gamma_63)}; {g78}; {r80} (where (78b) holds). Method: {gs.method}."
            )
        )
    return s


def baseline(rec: Record) -> Section:
    """The baseline PD+FF's own conditions (:mod:`sfc_verify.stability.pdff`)."""
    b = rec.baseline
    s = Section("Baseline PD+FF")
    s.blocks.append(
        Para(
            f"Theorem: {b.theorem}. gamma is the proof's free parameter (the controller has "
            f"none). Verdict: {STATUS_WORD.get(b.verdict.status, b.verdict.status)}. "
            f"{b.verdict.reason}. Assumptions: {b.assumptions}."
        )
    )
    for var, r in b.per_variant.items():
        gs = r.gamma_set
        iv = " ∪ ".join(f"({num(lo)}, {num(hi)})" for lo, hi in gs.intervals)
        s.blocks.append(
            Table(
                COND_HEADER,
                _cond_rows(r.conditions),
                f"PD+FF conditions with the {var} constants at gamma = {num(r.gamma)} 1/s "
                f"({r.gamma_rule})",
            )
        )
        s.blocks.append(
            Para(
                f"{var} constants: "
                + (f"gamma ∈ {iv} 1/s" if iv else "no gamma > 0 satisfies all four conditions")
                + f". {gs.explanation}. Method: {gs.method}."
            )
        )
    for c in b.conditions:
        s.blocks.append(Math(f"({c.id})\\quad {c.latex}"))
    q = b.per_variant[b.variant].inputs
    s.blocks.append(
        Table(
            ["input", "value", "unit", "method", "certified", "source"],
            [
                [k, num(x.value), x.unit, x.method, "yes" if x.certified else "NO", x.source]
                for k, x in q.items()
            ],
            f"Inputs of the PD+FF conditions ({b.variant} constants)",
        )
    )
    return s


def what_if(rec: Record) -> Section:
    s = Section("What would have to change")
    items = rec.whatif.items
    s.blocks.append(
        Table(
            ["question", "answer", "unit", "explanation", "method"],
            [
                [
                    w.question,
                    num(w.finite_value) if w.feasible else "nothing in range",
                    w.unit,
                    w.explanation,
                    w.method,
                ]
                for w in items
            ],
            f"One factor at a time, the others as given ({rec.whatif.variant} constants)",
        )
    )
    rows = rec.whatif.tradeoff_rows()
    if rows is not None:
        s.blocks.append(
            Table(
                [
                    "slow-down kappa",
                    "lambda_min{F_v} (N m s/rad)",
                    "k_h1 (N m s/rad)",
                    "k_h2 (N m)",
                    "SFC output scale s needed",
                ],
                [
                    [
                        num(r.kappa),
                        num(r.lambda_min_Fv),
                        num(r.k_h1, 4),
                        num(r.k_h2, 4),
                        num(r.s, 4) if r.s is not None else "none up to 1e6",
                    ]
                    for r in rows
                ],
                "Two factors at a time: the SFC output scale s that a feasible gamma needs",
            )
        )
    return s


def delta(rec: Record) -> Section:
    s = Section("Delta and k_omega")
    dc = rec.delta_condition
    if dc is None:
        s.blocks.append(
            Para(
                "No simulation was run, so no empirical k_omega is available: the condition "
                "lambda_min{Delta} >= k_omega is not checked."
            )
        )
        return s
    s.blocks.append(
        Table(
            ["residual", "k_omega (empirical, N m)", "lambda_min{Delta} (N m)", "status"],
            [
                [r.what, num(r.k_omega_empirical), num(dc.lambda_min_Delta), r.status]
                for r in dc.rows
            ],
            dc.definition,
        )
    )
    s.blocks.append(Para(f"Method: {dc.method}."))
    return s


def simulation(rec: Record, figures: dict[str, str]) -> Section:
    sim = rec.simulation
    s = Section("Closed-loop simulation")
    if sim is None:
        s.blocks.append(Para("Not run (analysis.simulate = false or --no-simulate)."))
        return s
    s.blocks.append(Para("Integration: " + _kv(sim.integration.to_dict())))
    rows = []
    spread_note = ""
    for name, m in sim.metrics.items():
        sp = m.rms_deg_spread
        if sp is None:
            total = [num(x, 4) for x in m.rms_deg.total]
            steady = [num(x, 4) for x in m.rms_deg.steady]
        else:
            total = [
                f"{num(x, 4)} ({num(sp.total_min[i], 4)}–{num(sp.total_max[i], 4)})"
                for i, x in enumerate(m.rms_deg.total)
            ]
            steady = [
                f"{num(x, 4)} ({num(sp.steady_min[i], 4)}–{num(sp.steady_max[i], 4)})"
                for i, x in enumerate(m.rms_deg.steady)
            ]
            spread_note = (
                f" In parentheses: the range over {sp.runs} runs with {sp.perturbation} "
                "(a sensitive closed loop: quote the range, not the single run)."
            )
        status = (
            f"DIVERGED at {num(m.divergence.at_s, 4)} s" if m.divergence is not None else m.status
        )
        for i in range(len(total)):  # one row per controller and joint: fits any number of joints
            rows.append(
                [
                    name if i == 0 else "",
                    str(i + 1),
                    total[i],
                    steady[i],
                    num(m.max_abs_tau_N_m[i], 4),
                    num(m.saturation_time_s[i], 3),
                    status if i == 0 else "",
                ]
            )
    s.blocks.append(
        Table(
            [
                "controller",
                "joint",
                "RMS total (deg)",
                "RMS steady (deg)",
                "max |tau| (N m)",
                "saturated (s)",
                "status",
            ],
            rows,
            "RMS of the tracking error over the whole run and the steady-state window; status: "
            "converged when every joint ends in its convergence band." + spread_note,
        )
    )
    for name, m in sim.metrics.items():
        if m.divergence is not None:
            s.blocks.append(
                Para(
                    f"{name} DIVERGED: {m.divergence.reason}. Its RMS figures describe a run that "
                    "blew up, not tracking.",
                    strong=True,
                )
            )
    crow = []
    for name, m in sim.metrics.items():
        for i, j in enumerate(m.convergence.joints):
            crow.append([name, str(i + 1), num(j.band_deg, 3), j.verdict])
        w = m.convergence.weights
        if w is not None:
            state = "settled" if w.settled else "NOT settled"
            crow.append([name, "weights", "—", f"{state} (finite: {'yes' if w.finite else 'no'})"])
    s.blocks.append(
        Table(
            ["controller", "joint", "band (deg)", "convergence (empirical, finite horizon)"], crow
        )
    )
    if sim.pretrain:
        s.blocks.append(Para("NN pre-training: " + _kv(sim.pretrain)))
    for key, path in figures.items():
        if key.startswith("sim:"):
            s.blocks.append(Figure(path, _sim_caption(key[4:])))
    return s


def reproducibility(rec: Record) -> Section:
    rp = rec.reproducibility
    s = Section("Reproducibility")
    s.blocks.append(Table(["package", "version"], [[k, x] for k, x in rp.versions.items()]))
    s.blocks.append(
        Para(
            f"URDF {rp.urdf} sha256 {rp.urdf_sha256}; scenario sha256 {rp.scenario_sha256}; "
            f"NN seed {rp.seed}; requested relative gap {num(rp.rel_tol)}. The resolved scenario "
            "(SI units) is in the JSON record under scenario.resolved."
        )
    )
    return s


def _diag(x: float | list[float]) -> str:
    """A diagonal gain: "2.6 I" or "diag(a, b, ...)"."""
    return f"{num(x)} I" if isinstance(x, (int, float)) else f"diag({_joined(x)})"
