"""The report as a format-neutral document built from the verification record.

:func:`build_document` turns the record into sections of paragraphs, tables, display math and
figures; :mod:`sfc_verify.report.render` writes that one document as Markdown and as LaTeX, so the
two formats (and the JSON, which is the record itself) cannot disagree. Nothing here computes a
result: every number comes from the record.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from sfc_verify.report.format import VOLATILE_KEYS as VOLATILE
from sfc_verify.report.format import enclosure, num


def _kv(d: dict) -> str:
    return "; ".join(f"{k} = {_val(v)}" for k, v in d.items() if k not in VOLATILE)


def _val(v: Any) -> str:
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k}: {_val(x)}" for k, x in v.items() if k not in VOLATILE) + "}"
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_val(x) for x in v) + "]"
    return num(v)


@dataclass
class Para:
    text: str
    strong: bool = False


@dataclass
class Math:
    latex: str


@dataclass
class Table:
    header: list[str]
    rows: list[list[str]]
    caption: str = ""


@dataclass
class Figure:
    path: str  # relative to the report folder
    caption: str


@dataclass
class Section:
    title: str
    blocks: list[Any] = field(default_factory=list)


@dataclass
class Document:
    title: str
    subtitle: str
    sections: list[Section]


STATUS_WORD = {
    "proven": "PROVEN",
    "fails": "FAILS",
    "unproven": "UNPROVEN (holds only on uncertified constants)",
}


def _cond_rows(conds: list[dict]) -> list[list[str]]:
    rows = []
    for c in conds:
        rows.append(
            [
                f"({c['id']})",
                c["title"],
                num(c["lhs"]),
                c["relation"],
                num(c["rhs"]),
                num(c["margin"], 4),
                num(c["relative_margin"], 3),
                c["display_status"],
            ]
        )
    return rows


def _sim_caption(stem: str) -> str:
    """'sim_error_joint1' -> 'Simulation: error, joint 1'."""
    words = stem.removeprefix("sim_").split("_")
    joint = [w for w in words if w.startswith("joint")]
    rest = " ".join(w for w in words if not w.startswith("joint"))
    return (
        f"Simulation: {rest}"
        + (f", joint {joint[0][5:]}" if joint else "")
        + " (PD+FF, SFC+FF, SFC+ANN)"
    )


def build_document(rec: dict[str, Any], figures: dict[str, str] | None = None) -> Document:
    """The report of one verification record; ``figures`` maps figure ids to relative paths."""
    figures = figures or {}
    sc, arm, v = rec["scenario"], rec["arm"], rec["verdict"]
    secs: list[Section] = []

    s = Section("Verdict")
    s.blocks.append(
        Para(f"Verdict: {STATUS_WORD.get(v['status'], v['status'])}. {v['reason']}.", strong=True)
    )
    s.blocks.append(
        Table(
            ["constants variant", "outcome of (63), (78a), (78b), (80)"],
            [[k, x] for k, x in v["per_variant"].items()],
        )
    )
    if not rec["sfc"]["sectorial"]:
        s.blocks.append(
            Para(
                "The fuzzy controller is NOT sectorial: it breaks at least one design guideline of "
                "the paper's section 3, and it was analysed only because this was asked for.",
                strong=True,
            )
        )
    s.blocks.append(
        Para(
            "These are sufficient conditions of one proof: failing them does not show instability. "
            "'holds (not proven)' marks a condition that holds on constants not all certified "
            "(a sampled supremum can be too small). The condition on Delta is checked against an "
            "empirical k_omega from simulation only (section 'Delta and k_omega')."
        )
    )
    secs.append(s)

    s = Section("Inputs")
    res = sc["resolved"]
    s.blocks.append(
        Para(
            f"Scenario {sc['name']} ({sc['path']}, sha256 {sc['sha256'][:16]}…): {sc['description']}"
        )
    )
    s.blocks.append(
        Para(
            f"Arm {arm['robot']}, {arm['dof']} DOF, URDF {res['urdf']} "
            f"(sha256 {rec['reproducibility']['urdf_sha256'][:16]}…), gravity {num(-arm['gravity_m_s2'][2])} m/s^2."
        )
    )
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
                    j["name"],
                    j["type"],
                    num(j["moved_mass_kg"]),
                    num(j["viscous_N_m_s_per_rad"]),
                    num(j["coulomb_N_m"]),
                    f"{num(res['friction']['coulomb_positive_N_m'][i])} / {num(res['friction']['coulomb_negative_N_m'][i])}",
                    num(j["effort_limit_N_m"]),
                ]
                for i, j in enumerate(arm["joints"])
            ],
            "Arm (from the URDF)",
        )
    )
    tr = res["trajectory"]
    s.blocks.append(
        Table(
            ["joint", "a (rad)", "b (rad)", "c (rad)", "d (1/s^3)", "w (rad/s)"],
            [
                [
                    str(i + 1),
                    num(tr["a_rad"][i]),
                    num(tr["b_rad"][i]),
                    num(tr["c_rad"][i]),
                    num(tr["d_per_s3"][i]),
                    num(tr["w_rad_s"][i]),
                ]
                for i in range(arm["dof"])
            ],
            "Trajectory q_d(t) = a + b(1 − e^(−d t³)) + c(1 − e^(−d t³)) sin(w t)",
        )
    )
    s.blocks.append(
        Table(
            ["joint", "P1 (rad)", "P2 (rad/s)", "Y (N m)"],
            [
                [
                    str(i + 1),
                    ", ".join(num(x, 5) for x in (j["P1_rad"] or [])),
                    ", ".join(num(x, 5) for x in (j["P2_rad_s"] or [])),
                    ", ".join(num(x, 5) for x in (j["Y_N_m"] or [])),
                ]
                for i, j in enumerate(res["sfc"])
            ],
            "Sectorial fuzzy controller partitions (converted to SI)",
        )
    )
    g = res["gains"]
    s.blocks.append(
        Para(
            f"SFC + adaptive NN: gamma = {num(g['sfc_nn']['gamma_per_s'])} 1/s, Delta = diag("
            f"{', '.join(num(x) for x in g['sfc_nn']['delta_N_m'])}) N m, R = {num(g['sfc_nn']['r_gain'])} I, "
            f"F = {num(g['sfc_nn']['f_gain'])} I, L = {g['sfc_nn']['hidden']} {g['sfc_nn']['activation']} neurons. "
            f"PD+FF: K_p = diag({', '.join(num(x) for x in g['pd_ff']['kp_N_m_per_rad'])}) N m/rad, "
            f"K_v = diag({', '.join(num(x) for x in g['pd_ff']['kv_N_m_s_per_rad'])}) N m s/rad."
        )
    )
    secs.append(s)

    s = Section("Fuzzy controller: design guidelines")
    for j in rec["sfc"]["guidelines"]["joints"]:
        s.blocks.append(
            Table(
                ["guideline", "result", "reason"],
                [[c["name"], "pass" if c["passed"] else "FAIL", c["reason"]] for c in j["checks"]],
                f"Joint {j['joint']}: {'sectorial' if j['sectorial'] else 'NOT sectorial'}",
            )
        )
    if "surfaces" in figures:
        s.blocks.append(Figure(figures["surfaces"], "SFC control surfaces"))
    secs.append(s)

    s = Section("Fuzzy controller: constants")
    sc_c = rec["sfc"]["constants"]
    names = ["rho", "zeta_sector", "zeta_origin", "alpha", "alpha_eq23", "varphi", "delta", "beta"]
    rows = []
    for name in names:
        cs = [j["constants"][name] for j in sc_c["joints"]]
        rows.append([name] + [num(c["value"]) for c in cs] + [cs[0]["unit"], cs[0]["method"]])
    s.blocks.append(
        Table(
            ["constant"] + [f"joint {j['joint']}" for j in sc_c["joints"]] + ["unit", "method"],
            rows,
            "Computed from the controller itself (exact per partition cell); alpha_eq23 is the paper's formula",
        )
    )
    for j in sc_c["joints"]:
        if j["alpha_eq23_disagrees"]:
            ce = j.get("alpha_eq23_counterexample")
            extra = ""
            if j["alpha_eq23_unsafe"] and ce:
                extra = (
                    f" It is unsafe: Property 7 with it fails at q~ = {num(ce['q_rad'], 4)} rad, "
                    f"dq~ = {num(ce['dq_rad_s'], 4)} rad/s, where the ratio is {num(ce['ratio_N_m'], 4)} N m."
                )
            s.blocks.append(
                Para(
                    f"Joint {j['joint']}: eq. (23) gives alpha = {num(j['constants']['alpha_eq23']['value'])} N m, "
                    f"the exact infimum is {num(j['constants']['alpha']['value'])} N m.{extra} "
                    "The conditions use the exact value."
                )
            )
    secs.append(s)

    s = Section("Robot constants")
    cons = rec["constants"]["constants"]
    rows = []
    for name, variants in cons.items():
        for var, r in variants.items():
            rows.append(
                [
                    name,
                    var,
                    num(r["value"]),
                    enclosure(r["lower"], r["upper"]),
                    r["unit"],
                    r["method"],
                    "yes" if r["certified"] else "NO",
                ]
            )
    s.blocks.append(
        Table(
            ["constant", "variant", "value used", "enclosure", "unit", "method", "certified"],
            rows,
            f"Arm {rec['constants']['robot']}, trajectory: {rec['constants']['trajectory']}; requested "
            f"relative gap {num(rec['constants']['rel_tol'])}. The value used is the rigorous end of the "
            "enclosure (upper for a supremum, lower for lambda_min).",
        )
    )
    notes = [
        [name, var, r["note"]]
        for name, variants in cons.items()
        for var, r in variants.items()
        if r.get("note") and var == "tight"
    ]
    if notes:
        s.blocks.append(
            Table(["constant", "variant", "how"], notes, "How each tight value was obtained")
        )
    if "landscape" in figures:
        s.blocks.append(
            Figure(figures["landscape"], "Eigenvalues of M(q) with the certified bounds")
        )
    secs.append(s)

    s = Section("Stability conditions")
    for var in rec["conditions"]:
        s.blocks.append(
            Table(
                ["id", "condition", "lhs", "", "rhs", "margin", "rel. margin", "status"],
                _cond_rows(rec["conditions"][var]),
                f"Conditions with the {var} constants",
            )
        )
    rb = rec.get("robust_failures")
    if rb:
        s.blocks.append(
            Table(
                ["id", "condition", "lhs", "", "rhs", "margin", "rel. margin", "status"],
                _cond_rows(rb["conditions"]),
                "With attained values only: " + rb["explanation"],
            )
        )
        if rb["fail_for_every_valid_bound"]:
            s.blocks.append(
                Para(
                    "Condition(s) "
                    + ", ".join(f"({i})" for i in rb["fail_for_every_valid_bound"])
                    + " fail for every valid choice of the constants, not only for the bounds "
                    "used here.",
                    strong=True,
                )
            )
    for c in rec["conditions"]["tight"]:
        s.blocks.append(Math(f"({c['id']})\\quad {c['latex']}"))
    q = rec["condition_inputs"]["tight"]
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
                    num(x["value"]),
                    num(rec["condition_inputs"]["book"][k]["value"]),
                    x["unit"],
                    x["method"],
                    "yes" if x["certified"] else "NO",
                    x["source"],
                ]
                for k, x in q.items()
            ],
            "Inputs of the conditions",
        )
    )
    secs.append(s)

    s = Section("Feasible gamma")
    for var, gs in rec["gamma_set"].items():
        iv = " ∪ ".join(f"({num(a)}, {num(b)})" for a, b in gs["intervals"])
        head = f"gamma ∈ {iv} 1/s" if iv else "no gamma > 0 satisfies all four conditions"
        g78 = (
            f"(78b) needs gamma < {num(gs['gamma_78b'])}"
            if gs["gamma_78b"] is not None
            else "(78b) holds for no gamma > 0"
        )
        if gs["roots_80"] and gs["roots_80"][1] > 0:
            r80 = f"(80) holds for gamma in ({num(gs['roots_80'][0])}, {num(gs['roots_80'][1])})"
        elif gs["roots_80"]:
            r80 = (
                f"(80) holds for no gamma > 0 (its quadratic is positive only on ({num(gs['roots_80'][0])}, "
                f"{num(gs['roots_80'][1])}))"
            )
        else:
            r80 = "(80) holds for no gamma"
        s.blocks.append(
            Para(
                f"{var} constants: {head}. {gs['explanation']}. (63) needs gamma < {num(gs['gamma_63'])}; "
                f"{g78}; {r80} (where (78b) holds). Method: {gs['method']}."
            )
        )
    secs.append(s)

    s = Section("What would have to change")
    s.blocks.append(
        Table(
            ["question", "answer", "unit", "explanation", "method"],
            [
                [
                    w["question"],
                    num(w["value"]) if w["feasible"] else "nothing in range",
                    w["unit"],
                    w["explanation"],
                    w["method"],
                ]
                for w in rec["whatif"]["items"]
            ],
            f"One factor at a time, the others as given ({rec['whatif']['variant']} constants)",
        )
    )
    for w in rec["whatif"]["items"]:
        if w["id"] == "tradeoff":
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
                            num(r["kappa"]),
                            num(r["lambda_min_Fv"]),
                            num(r["k_h1"], 4),
                            num(r["k_h2"], 4),
                            num(r["s"], 4) if r["s"] is not None else "none up to 1e6",
                        ]
                        for r in w["details"]["rows"]
                    ],
                    "Two factors at a time: the SFC output scale s that a feasible gamma needs",
                )
            )
    secs.append(s)

    s = Section("Delta and k_omega")
    dc = rec.get("delta_condition")
    if dc is None:
        s.blocks.append(
            Para(
                "No simulation was run, so no empirical k_omega is available: the condition "
                "lambda_min{Delta} >= k_omega is not checked."
            )
        )
    else:
        s.blocks.append(
            Table(
                ["residual", "k_omega (empirical, N m)", "lambda_min{Delta} (N m)", "status"],
                [
                    [
                        r["what"],
                        num(r["k_omega_empirical"]),
                        num(dc["lambda_min_Delta"]),
                        r["status"],
                    ]
                    for r in dc["rows"]
                ],
                dc["definition"],
            )
        )
        s.blocks.append(Para(f"Method: {dc['method']}."))
    secs.append(s)

    sim = rec.get("simulation")
    s = Section("Closed-loop simulation")
    if sim is None:
        s.blocks.append(Para("Not run (analysis.simulate = false or --no-simulate)."))
    else:
        integ = sim.get("integration", {})
        s.blocks.append(Para("Integration: " + _kv(integ)))
        rows = []
        spread_note = ""
        for name, m in sim["controllers"].items():
            conv = m["convergence"]
            sp = m.get("rms_deg_spread")

            def cell(key, i, x):
                if sp is None:
                    return num(x, 4)
                return f"{num(x, 4)} ({num(sp[key + '_min'][i], 4)}–{num(sp[key + '_max'][i], 4)})"

            if sp is not None:
                spread_note = (
                    f" In parentheses: the range over {sp['runs']} runs with {sp['perturbation']} "
                    "(a sensitive closed loop: quote the range, not the single run)."
                )
            rows.append(
                [name]
                + [cell("total", i, x) for i, x in enumerate(m["rms_deg"]["total"])]
                + [cell("steady", i, x) for i, x in enumerate(m["rms_deg"]["steady"])]
                + [
                    ", ".join(num(x, 4) for x in m["max_abs_tau_N_m"]),
                    ", ".join(num(x, 3) for x in m["saturation_time_s"]),
                    "yes" if conv["converged"] else "no",
                ]
            )
        n = arm["dof"]
        s.blocks.append(
            Table(
                ["controller"]
                + [f"RMS q~{i + 1} total (deg)" for i in range(n)]
                + [f"RMS q~{i + 1} steady (deg)" for i in range(n)]
                + ["max |tau| (N m)", "saturated (s)", "in band"],
                rows,
                "RMS of the tracking error over the whole run and the steady-state window."
                + spread_note,
            )
        )
        crow = []
        for name, m in sim["controllers"].items():
            for i, j in enumerate(m["convergence"]["joints"]):
                crow.append([name, str(i + 1), num(j["band_deg"], 3), j["verdict"]])
            if "weights" in m["convergence"]:
                w = m["convergence"]["weights"]
                crow.append(
                    [
                        name,
                        "weights",
                        "—",
                        ("settled" if w["settled"] else "NOT settled")
                        + f" (finite: {'yes' if w['finite'] else 'no'})",
                    ]
                )
        s.blocks.append(
            Table(
                ["controller", "joint", "band (deg)", "convergence (empirical, finite horizon)"],
                crow,
            )
        )
        pre = sim.get("pretrain")
        if pre:
            s.blocks.append(Para("NN pre-training: " + _kv(pre)))
        for key, path in figures.items():
            if key.startswith("sim:"):
                s.blocks.append(Figure(path, _sim_caption(key[4:])))
    secs.append(s)

    rp = rec["reproducibility"]
    s = Section("Reproducibility")
    s.blocks.append(Table(["package", "version"], [[k, x] for k, x in rp["versions"].items()]))
    s.blocks.append(
        Para(
            f"URDF {rp['urdf']} sha256 {rp['urdf_sha256']}; scenario sha256 {rp['scenario_sha256']}; "
            f"NN seed {rp['seed']}; requested relative gap {num(rp['rel_tol'])}. The resolved scenario "
            "(SI units) is in the JSON record under scenario.resolved."
        )
    )
    secs.append(s)
    return Document(
        title=f"sfc-verify report: {sc['name']}",
        subtitle=f"Stability conditions (63), (78), (80) of Pizarro-Lerma et al., Mathematics 2025, 13, 977; "
        f"generated {rec['generated_at']}",
        sections=secs,
    )
