"""Cost of the interval proof of ``certify`` per 0.01 s time window (issue 23).

Run: ``PYTHONPATH=.:tests python benchmarks/bench_proof.py [--budget N] [--windows 0,5]
[--variants 4,6,7,8,10] [--reach] [--json FILE]``

On the target case (the paper's arm, Coulomb friction x 0.5 in [robot] and [plant], SFC+FF) the
LMI candidate and the sampled shell of ``certify`` are computed once; then every proof variant
runs on the same windows [t0, t0 + 0.01] s in this process: boxes evaluated, seconds, and whether
the window closed within ``--budget`` boxes. Ratios are against the first variant run (all: the
graph as the simulation builds it; ``--variants 4,6,7,8,10``: the clipped product form, issue
23's second round's default, against the shell multiplier, the SFC's central-cell form, the joint
y_j terms and sign cases, the third's). ``--reach``: certify's own proof run per variant. The
machine is shared: the load average is printed with the timings.
"""

from __future__ import annotations

import argparse
import json
import os

from certificate_reference import paper_scenario

from sfc_verify.certificate.proof import prove_shell
from sfc_verify.certificate.stage import CertifyOptions, certify

#: (name, keyword arguments of prove_shell)
_OLD = {
    "sign_cases": False,
    "clip": False,
    "shell_multiplier": False,
    "local_sfc_form": False,
    "joint_terms": False,
}
_CLIP = {
    "cancel": True,
    "product": True,
    "clip": True,
    "local_sfc_form": False,
    "joint_terms": False,
    "sign_cases": False,
}
VARIANTS: list[tuple[str, dict]] = [
    ("as built, centred", {**_OLD, "cancel": False, "product": False}),
    ("cancelled, centred", {**_OLD, "cancel": True, "product": False}),
    ("cancelled, sequential", {**_OLD, "cancel": True, "product": False, "sequential": True}),
    ("cancelled, product", {**_OLD, "cancel": True, "product": True}),
    ("+ clipped to the ball", {**_CLIP, "shell_multiplier": False}),
    ("+ sign cases (before)", {**_CLIP, "shell_multiplier": False, "sign_cases": True}),
    ("+ shell multiplier", {**_CLIP, "shell_multiplier": True}),
    ("+ SFC central-cell form", {**_CLIP, "shell_multiplier": True, "local_sfc_form": True}),
    (
        "+ joint y_j terms",
        {**_CLIP, "shell_multiplier": True, "local_sfc_form": True, "joint_terms": True},
    ),
    ("central-cell form only", {**_CLIP, "shell_multiplier": False, "local_sfc_form": True}),
    (
        "+ sign cases (default)",
        {
            **_CLIP,
            "shell_multiplier": True,
            "local_sfc_form": True,
            "joint_terms": True,
            "sign_cases": True,
        },
    ),
]


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--budget", type=int, default=150_000)
    ap.add_argument("--windows", default="0,5")
    ap.add_argument("--width", type=float, default=0.01)
    ap.add_argument("--json")
    ap.add_argument(
        "--reach",
        action="store_true",
        help="instead of the windows: certify's own proof run (t in [0, T] s in 1000 pieces, "
        "--budget boxes, 200 000 by certify's default): how far [0, t] it closes",
    )
    ap.add_argument(
        "--variants",
        help="comma-separated indices into VARIANTS (0-based, the first is the ratios' base); "
        "default all",
    )
    a = ap.parse_args()
    sc = paper_scenario(0.5)
    res = certify(sc, "sfc-ff", CertifyOptions(prove=False))
    assert res.P is not None and res.c_in is not None and res.c_out is not None
    assert res.eta_per_s is not None
    eta = CertifyOptions().eta_fraction * res.eta_per_s
    print(f"shell {res.c_in:.4g} <= V <= {res.c_out:.4g}, eta required {eta:.4g}/s")
    chosen = VARIANTS if not a.variants else [VARIANTS[int(i)] for i in a.variants.split(",")]
    rows = []
    if a.reach:
        opt = CertifyOptions()
        for name, kw in chosen:
            pr = prove_shell(
                sc,
                "sfc-ff",
                res.P,
                res.c_in,
                res.c_out,
                (0.0, float(sc.simulation.horizon_s)),
                a.budget,
                t_pieces=opt.proof_t_pieces,
                eta_required=eta,
                **kw,
            )
            print(
                f"reach {name:34s} proven on t in [0, {pr.proven_until_s:g}] s, {pr.boxes} boxes, "
                f"{pr.seconds:.1f} s  load {os.getloadavg()[0]:.2f}"
            )
            rows.append(
                {
                    "variant": name,
                    "proven_until_s": pr.proven_until_s,
                    "boxes": pr.boxes,
                    "seconds": round(pr.seconds, 2),
                }
            )
        if a.json:
            with open(a.json, "w") as f:
                json.dump(rows, f, indent=1)
        return
    for t0 in (float(v) for v in a.windows.split(",")):
        base = None
        for name, kw in chosen:
            pr = prove_shell(
                sc,
                "sfc-ff",
                res.P,
                res.c_in,
                res.c_out,
                (t0, t0 + a.width),
                a.budget,
                t_pieces=1,
                eta_required=eta,
                **kw,
            )
            row = {
                "t0_s": t0,
                "variant": name,
                "proven": pr.proven,
                "boxes": pr.boxes,
                "seconds": round(pr.seconds, 2),
                "load": os.getloadavg()[0],
            }
            if base is None:
                base = row
            ratio = base["boxes"] / pr.boxes, base["seconds"] / pr.seconds
            print(
                f"t in [{t0:g}, {t0 + a.width:g}] s  {name:30s} proven={pr.proven!s:5s} "
                f"boxes {pr.boxes:8d}  {pr.seconds:7.1f} s  (x{ratio[0]:.3g} fewer boxes, "
                f"x{ratio[1]:.3g} faster than '{base['variant']}'"
                f"{'' if base['proven'] else ', a lower bound: it did not close'})  "
                f"load {row['load']:.2f}"
            )
            rows.append(row)
    if a.json:
        with open(a.json, "w") as f:
            json.dump(rows, f, indent=1)


if __name__ == "__main__":
    main()
