"""The section "What can be proven instead": what ``sfc-verify certify`` found for the real closed
loop (saturation, Coulomb friction; :mod:`sfc_verify.certificate`), beside the paper's verdict.
Like :mod:`sfc_verify.report.sections`, it only formats what the record holds."""

from __future__ import annotations

import math

from sfc_verify.certificate.result import CertificateResult
from sfc_verify.certificate.witness import Witness
from sfc_verify.record import CertificatePlant, CertificateRecord, Record
from sfc_verify.report.blocks import Block, Para, Section, Table
from sfc_verify.report.format import num

CERT_STATUS_WORD = {
    "proven": "PROVEN",
    "none": "NONE (an obstruction was found)",
    "undecided": "UNDECIDED (no counterexample sampled, the proof did not close)",
}
CONTROLLER_LABEL = {"sfc-ff": "SFC+FF", "pd-ff": "PD+FF", "sfc-nn": "SFC+ANN"}


def _plant_words(p: CertificatePlant) -> str:
    """What the certified loop has beyond the paper's model, in words."""
    has = []
    if p.saturation:
        has.append("actuator saturation")
    if any(x > 0 for x in p.coulomb_positive_N_m + p.coulomb_negative_N_m):
        has.append("Coulomb friction")
    if not has:
        return "the real loop (no saturation, no friction)"
    return "the real loop with " + " and ".join(has)


def _degs(xs: list[float] | None, unit: str = "deg") -> str:
    """``(a, b) unit`` of per-joint values already in degrees."""
    return "—" if xs is None else "(" + ", ".join(num(x, 4) for x in xs) + f") {unit}"


def _time_domain(r: CertificateResult) -> str:
    lo, hi = r.method.get("time_domain_s", [0.0, float("nan")])
    return f"t ∈ [{num(lo, 4)}, {num(hi, 4)}] s"


def certificate_summary(c: CertificateRecord) -> str:
    """One sentence: what ``certify`` found (the verdict's line and the section's headline)."""
    who = CONTROLLER_LABEL.get(c.controller, c.controller)
    head = f"What can be proven instead, for {who} on {_plant_words(c.plant)} (sfc-verify certify)"
    r = c.result
    if r is None:
        return f"{head}: not run on this {len(c.plant.effort_limit_N_m)}-joint arm"
    word = CERT_STATUS_WORD.get(r.status, r.status.upper())
    d = r.to_dict()
    if r.status == "proven":
        if not _entry_within(r):
            return (
                f"{head}: {word}: an invariant set for {_time_domain(r)}; the ultimate bound "
                f"|q~| ≤ {_degs(d['ultimate_bound_deg'])} would be entered after "
                f"{num(r.entry_time_s, 4)} s, beyond that time domain (not proven)"
            )
        return (
            f"{head}: {word}: an invariant set and the ultimate bound |q~| ≤ "
            f"{_degs(d['ultimate_bound_deg'])}, entered within {num(r.entry_time_s, 4)} s, for "
            f"{_time_domain(r)}"
        )
    if r.status == "undecided" and "undecided_reason" in r.method:
        return (
            f"{head}: UNDECIDED (dV/dt > 0 only at round-off scale): {r.method['undecided_reason']}"
        )
    if r.status == "undecided":
        return (
            f"{head}: {word}: sampled (not proven) ultimate bound |q~| ≤ "
            f"{_degs(d['ultimate_bound_deg'])}"
        )
    w = r.witness
    if w is None:
        return f"{head}: {word}: {r.method.get('description', 'no quadratic V')}"
    j = w.joint - 1
    margin = (
        f", where the saturation margin is {num(w.margin_N_m[j], 4)} N m against "
        f"{num(abs(w.coulomb_N_m[j]), 4)} N m of Coulomb friction"
        if math.isfinite(w.margin_N_m[j])
        else ""
    )
    free = "positive" if w.vdot_without_saturation > 0 else "negative"
    return (
        f"{head}: {word}: for the best quadratic V found, dV/dt = {w.vdot:+.4g} > 0 at "
        f"t = {num(w.t_s, 4)} s, at joint {w.joint} ({w.joint_name}){margin}; without "
        f"saturation dV/dt would be {free} there ({w.vdot_without_saturation:+.4g})"
    )


def _cert_question(c: CertificateRecord, r: CertificateResult | None) -> str:
    """What is asked, and of which loop (the assumptions)."""
    who = CONTROLLER_LABEL.get(c.controller, c.controller)
    domain = "every t of the trajectory's horizon" if r is None else f"every {_time_domain(r)}"
    return (
        "The paper's conditions are about SFC+ANN on a model without actuator saturation or "
        f"Coulomb friction. This section asks what can be proven for {_plant_words(c.plant)} that "
        f"the simulation integrates, with {who}: the same fuzzy controller (the full rule base, "
        "not its sector bounds) with the feedforward of eq. (17) and no NN (SFC+ANN's adaptive "
        "weights are a state of their own: no certificate is computed for it). The plant is the "
        "scenario's [plant] (table). The statement sought: a quadratic Lyapunov function V = x^T "
        "P x of the tracking error x = (q~, dq~) (rad, rad/s) with dV/dt ≤ −η < 0 on a shell "
        f"c_in ≤ V ≤ c_out for {domain}; then V ≤ c_out is invariant and V ≤ c_in (the ultimate "
        "bound) is entered within (c_out − c_in)/η s."
    )


def _cert_plant_table(names: list[str], p: CertificatePlant) -> Table:
    return Table(
        ["joint", "torque limit (N m)", "f_c+ / f_c− (N m)", "F_v (N m s/rad)"],
        [
            [
                name,
                num(p.effort_limit_N_m[i]) if p.saturation else "none (no saturation)",
                f"{num(p.coulomb_positive_N_m[i])} / {num(p.coulomb_negative_N_m[i])}",
                num(p.viscous_N_m_s_per_rad[i]),
            ]
            for i, name in enumerate(names)
        ],
        "Plant of the certificate: the scenario's [plant], as the simulation integrates it",
    )


def _cert_sets_table(names: list[str], r: CertificateResult, how: str) -> Table:
    d = r.to_dict()
    inv, ult = d["invariant_set"] or {}, d["ultimate_bound_deg"]
    q, dq = inv.get("q_error_deg"), inv.get("rate_error_deg_s")
    return Table(
        ["joint", "invariant set |q~| (deg)", "invariant set |dq~| (deg/s)", "ultimate |q~| (deg)"],
        [
            [
                name,
                "—" if q is None else num(q[i], 4),
                "—" if dq is None else num(dq[i], 4),
                "—" if ult is None else num(ult[i], 4),
            ]
            for i, name in enumerate(names)
        ],
        f"Per-joint extents of V ≤ c_out (invariant set) and V ≤ c_in (ultimate bound), {how}",
    )


def _entry_within(r: CertificateResult) -> bool:
    """Whether the entry into V <= c_in fits in the proven time domain."""
    lo, hi = r.method.get("time_domain_s", [0.0, math.inf])
    return r.entry_time_s is not None and r.entry_time_s <= hi - lo


def _cert_proven(names: list[str], r: CertificateResult) -> list[Block]:
    proof = r.method.get("proof", {})
    if _entry_within(r):
        entry = f"V ≤ {num(r.c_in, 4)} is entered within {num(r.entry_time_s, 4)} s"
    else:
        hi = r.method.get("time_domain_s", [0.0, math.nan])[1]
        level = r.method.get("entry", {}).get("level_at_end")
        entry = (
            f"V decreases at the proven rates, from V ≤ {num(r.c_out, 4)} at t = 0 to "
            + (f"V ≤ {num(level, 4)} " if level is not None else "below it ")
            + f"by t = {num(hi, 4)} s; the entry into V ≤ {num(r.c_in, 4)} (after "
            f"{num(r.entry_time_s, 4)} s at those rates) lies beyond the time domain and is NOT "
            "proven"
        )
    return [
        _cert_sets_table(names, r, "rounded up from P in exact rationals"),
        Para(
            f"Proven: dV/dt ≤ −{num(r.eta_per_s, 4)} on the shell {num(r.c_in, 4)} ≤ V ≤ "
            f"{num(r.c_out, 4)} for every {_time_domain(r)}, by interval branch and bound "
            f"({proof.get('boxes', '—')} boxes), with P positive definite in exact rationals. So "
            f"V ≤ {num(r.c_out, 4)} is invariant and {entry}. Nothing is claimed beyond the "
            "time domain, nor for starts outside V ≤ c_out."
        ),
    ]


def _cert_undecided(names: list[str], r: CertificateResult) -> list[Block]:
    if "undecided_reason" in r.method:  # a witness at round-off scale: no shell, no obstruction
        out: list[Block] = [Para(f"Undecided: {r.method['undecided_reason']}.")]
        if r.witness is not None:
            out.append(Para(f"The point: {r.witness.explanation}"))
        return out
    proof = r.method.get("proof")
    if proof is None:
        closed = "The interval proof was not run, so nothing of the shell is proven."
    else:
        lo, hi = proof["proven_for_t_s"]
        end = r.method.get("time_domain_s", [0.0, hi])[1]
        closed = (
            f"Closed by the interval proof: dV/dt ≤ −{num(proof['eta_required_per_s'], 4)} on "
            f"the shell for t ∈ [{num(lo, 4)}, {num(hi, 4)}] s ({proof['boxes']} boxes). Not "
            f"closed: t ∈ ({num(hi, 4)}, {num(end, 4)}] s"
            + (f" ({proof['reason']})" if proof.get("reason") else "")
            + "."
        )
    return [
        _cert_sets_table(names, r, "from the floating-point P (sampled, NOT proven)"),
        Para(
            f"Sampled: dV/dt ≤ −{num(r.eta_per_s, 4)} at every sample of the shell "
            f"{num(r.c_in, 4)} ≤ V ≤ {num(r.c_out, 4)} for {_time_domain(r)}, and no sample with "
            f"dV/dt ≥ 0; entry into V ≤ {num(r.c_in, 4)} within {num(r.entry_time_s, 4)} s if "
            f"that held everywhere. {closed}"
        ),
    ]


def _cert_witness_table(names: list[str], w: Witness) -> Table:
    d = w.to_dict()
    return Table(
        [
            "joint",
            "q~ (deg)",
            "dq~ (deg/s)",
            "tau_ff (N m)",
            "saturation margin (N m)",
            "Coulomb f_c there (N m)",
            "u asked (N m)",
            "u applied (N m)",
            "residual r (N m)",
            "share of dV/dt",
        ],
        [
            [
                name,
                num(d["q_error_deg"][i], 4),
                num(d["rate_error_deg_s"][i], 4),
                num(w.tau_ff_N_m[i], 4),
                num(w.margin_N_m[i], 4),
                num(w.coulomb_N_m[i], 4),
                num(w.feedback_N_m[i], 4),
                num(w.applied_N_m[i], 4),
                num(w.residual_N_m[i], 4),
                num(w.share[i], 4),
            ]
            for i, name in enumerate(names)
        ],
        f"The witness at t = {num(w.t_s, 4)} s: per joint, margin = limit − |tau_ff|; u is the "
        "feedback the controller asks, u applied what saturation lets through",
    )


def _cert_none(names: list[str], r: CertificateResult) -> list[Block]:
    w = r.witness
    lmi = r.method.get("lmi", {})
    if w is None:
        return [Para(f"No certificate: {r.method.get('description', 'no quadratic V')}.")]
    which = (
        "V is the LMI's."
        if lmi.get("feasible")
        else "The LMI was infeasible at every (c_out, α) tried; V is the best of a relaxed loop: "
        f"{lmi.get('fallback', 'a fallback P')}."
    )
    found = (
        "The point was found by the interval proof (its enclosure of dV/dt there is ≥ 0)."
        if "interval proof" in r.method.get("description", "")
        else "The point was found by sampling level sets and a local ascent, evaluated in "
        "floating point."
    )
    d = w.to_dict()
    return [
        Para(
            f"No certificate. The witness (obstruction): at t = {num(w.t_s, 4)} s, q~ = "
            f"{_degs(d['q_error_deg'])}, dq~ = {_degs(d['rate_error_deg_s'], 'deg/s')}, on the "
            f"level V = {num(w.level, 4)}, dV/dt = {w.vdot:+.4g} > 0: V grows there, so V ≤ "
            f"{num(w.level, 4)} is not invariant. {which} {found} Joint {w.joint} "
            f"({w.joint_name}) makes dV/dt positive; in words: {w.explanation}"
        ),
        _cert_witness_table(names, w),
        Para(
            "What the witness shows: this V is not a certificate of the real loop on that level. "
            "It does not show that no other Lyapunov function exists, nor that the loop is "
            "unstable."
        ),
    ]


def _cert_lmi(r: CertificateResult) -> str:
    lmi = r.method.get("lmi")
    if not lmi:
        return ""
    tried = "; ".join(
        f"c_out = {num(a['c_out'])}, α = {num(a['alpha_per_s'])}/s: {a['status']}"
        + (f", rejected ({a['rejected']})" if "rejected" in a else "")
        for a in lmi.get("attempts", [])
    )
    fallback = f" Fallback: {lmi['fallback']}." if "fallback" in lmi else ""
    if "normalisation" in lmi:
        fallback += f" Normalisation: {lmi['normalisation']}."
    return (
        f"Candidate: {r.method.get('lyapunov', 'V = x^T P x')}, P from an LMI over "
        f"{lmi.get('samples', '—')} trajectory samples (the loop linearised at x = 0, Coulomb "
        "friction as a bounded disturbance, saturation by the generalized sector condition with "
        f"each sample's torque margin). Attempts: {tried}.{fallback}"
    )


def _cert_floating_point(r: CertificateResult) -> str:
    """Where a floating-point or sampled value stands, and that it is not a proof."""
    base = (
        "Floating point is not proof: the LMI's P is a floating-point SDP solution (a candidate), "
        "and dV/dt on level sets is sampled."
    )
    if r.status == "proven":
        return (
            base + " 'proven' rests on neither: it comes from the interval branch and bound "
            "(outward rounding, sgn(dq_i) as [−1, 1] where dq_i may vanish) on the rounded P, "
            "checked positive definite in exact rationals; the extents are rounded up."
        )
    if r.status == "undecided" and "undecided_reason" in r.method:
        return (
            base + " The point above is one floating-point evaluation at round-off scale: it "
            "neither refutes this V nor supports it."
        )
    if r.status == "undecided":
        return (
            base + " The sets, η and the entry time above are sampled values: they are NOT "
            "proven (a sampled dV/dt < 0 says nothing between the samples)."
        )
    return (
        base + " The witness is one point evaluated in floating point: it refutes this V there "
        "(a point, not an enclosure), it proves nothing about other V."
    )


def what_can_be_proven(rec: Record) -> Section:
    """The certificate of the real closed loop (``sfc-verify certify``, issue 23), beside the
    paper's verdict: status, the sets or the witness, the assumptions, how it ran."""
    return certificate_section(rec.certificate, [j.name for j in rec.arm.joints])


def certificate_section(c: CertificateRecord | None, names: list[str]) -> Section:
    """The section "What can be proven instead" of one certificate record (``names``: joints)."""
    s = Section("What can be proven instead")
    if c is None:
        s.blocks.append(Para("Not run (--no-certify, or the Python API without certify=True)."))
        return s
    r = c.result
    s.blocks.append(Para(certificate_summary(c) + ".", strong=True))
    s.blocks.append(Para(_cert_question(c, r)))
    s.blocks.append(_cert_plant_table(names, c.plant))
    if r is None:
        s.blocks.append(Para(f"Certify was {c.note}."))
        return s
    body = {"proven": _cert_proven, "undecided": _cert_undecided, "none": _cert_none}
    s.blocks += body.get(r.status, _cert_none)(names, r)
    lmi = _cert_lmi(r)
    if lmi:
        s.blocks.append(Para(lmi))
    s.blocks.append(Para(_cert_floating_point(r)))
    s.blocks.append(Para(f"How it ran: {c.note}."))
    return s
