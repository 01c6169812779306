"""``sfc-verify certify``: a Lyapunov certificate of the real closed loop, or its obstruction."""

from __future__ import annotations

import argparse
import math

from sfc_verify import jsonout, warn
from sfc_verify.commands.common import (
    add_arm_selection,
    add_scenario,
    arm_selection,
    progress_printer,
)
from sfc_verify.errors import InputError
from sfc_verify.scenario.load import load_scenario

HELP = (
    "a certified invariant set and ultimate bound of the real closed loop (SFC+FF or PD+FF), or "
    "the obstruction as a witness; exit 0 proven, 1 none/undecided, 2 bad input"
)
DESCRIPTION = """Search a quadratic Lyapunov function V = x^T P x of the tracking error
x = (q~, dq~) of the loop the simulation integrates: actuator saturation, asymmetric Coulomb and
viscous friction from [plant], the full fuzzy controller (or PD), the feedforward of eq. (17).

  1. P from an LMI over trajectory samples of [0, T] (T = [simulation] horizon_s): the loop
     linearised at x = 0, Coulomb friction as a bounded disturbance (invariant-ellipsoid
     S-procedure), saturation by the generalized sector condition with each sample's torque
     margin m(t) = limit - |tau_ff(t)| (cvxpy + Clarabel);
  2. dV/dt of the real (nonlinear, saturated) loop sampled on level sets V = c;
  3. interval branch and bound over the shell c_in <= V <= c_out and t in [0, T].

Status (JSON schema sfc-verify/certificate/1):
  proven     step 3 proves dV/dt <= -eta < 0 on the shell for every t in [0, T]: V <= c_out is
             invariant and V <= c_in is entered within (c_out - c_in) / eta s when that is <= T
             (else method.entry gives V's bound at t = T; the entry is not claimed) (exit 0)
  none       a point (t, q~, dq~) with dV/dt > 0 for the best V found: the witness, with the
             joint, its saturation margin, its Coulomb friction and the residual named (exit 1)
  undecided  no sample has dV/dt >= 0 but the proof did not close, or dV/dt > 0 was found only at
             round-off scale (a point below 1e-3 of the SFC's first partition cell, or dV/dt
             within 1e3 eps of its terms): no obstruction, no certificate; the reason is in
             method.undecided_reason (exit 1)
Bad input (scenario, an unknown controller, non-finite numbers) exits 2. Progress on stderr."""


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "certify",
        help=HELP,
        description=DESCRIPTION,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    add_scenario(p)
    add_arm_selection(p)
    p.add_argument(
        "--controller",
        default="sfc-ff",
        choices=["sfc-ff", "pd-ff"],
        help="the controller whose loop is certified (default: sfc-ff)",
    )
    p.add_argument(
        "--json", action="store_true", help="print the record as JSON (sfc-verify/certificate/1)"
    )
    p.add_argument(
        "--no-proof",
        action="store_true",
        help="skip the interval proof (step 3): the status is then at best undecided",
    )
    p.add_argument(
        "--proof-boxes",
        type=int,
        default=None,
        metavar="N",
        help="work budget of the interval proof in boxes (default 200000, about 20 s for 2 "
        "joints here; the paper's arm with half its Coulomb friction needs 10.9 million for all "
        "of t in [0, 10] s, about 17 min)",
    )
    p.add_argument(
        "--start-box",
        default=None,
        metavar="DEG[,DEG...]",
        help="the invariant set must contain every start at rest (dq~ = 0) with |q~_i| <= DEG "
        "(one value for all joints, or one per joint): the level scan is extended to the box's "
        "level and the shell's c_out put there when the sampled dV/dt is negative up to it "
        "(a larger shell: the proof may need more boxes). Without it the widest sampled shell; "
        "the record gives the largest such box either way (method.largest_start_box_deg)",
    )
    p.set_defaults(func=run)


def exit_code(status: str) -> int:
    return 0 if status == "proven" else 1


def _fmt(values: list[float] | None, unit: str) -> str:
    if values is None:
        return "-"
    return ", ".join(f"{v:.4g}" for v in values) + f" {unit}"


def _degrees(text: str) -> tuple[float, ...]:
    """--start-box's comma-separated degrees (checked for count and sign by the stage)."""
    try:
        return tuple(float(v) for v in text.split(","))
    except ValueError:
        raise InputError("--start-box", text, "expected DEG or DEG,DEG,... (numbers)") from None


def run(args: argparse.Namespace) -> int:
    from sfc_verify.certificate.stage import CertifyOptions, certify

    if args.proof_boxes is not None and args.proof_boxes < 1:
        raise InputError("--proof-boxes", "", f"must be >= 1, got {args.proof_boxes}")
    lock, tip = arm_selection(args)
    sc = load_scenario(args.scenario, lock, tip)
    warn.emit(sc.warnings)
    budget: dict = {} if args.proof_boxes is None else {"proof_max_boxes": args.proof_boxes}
    if args.start_box is not None:
        budget["start_box_deg"] = _degrees(args.start_box)
    res = certify(
        sc,
        args.controller,
        CertifyOptions(prove=not args.no_proof, **budget),
        progress=progress_printer("sfc-verify certify: "),
    )
    d = res.to_dict()
    if args.json:
        print(jsonout.dumps(d, indent=1))
        return exit_code(res.status)
    print(f"scenario {sc.name}, controller {res.controller}: {res.status.upper()}")
    print(f"  method: {d['method'].get('description', '')}")
    if "undecided_reason" in d["method"]:
        print(f"  undecided: {d['method']['undecided_reason']}")
    if res.c_in is not None and res.c_out is not None:
        print(f"  shell {res.c_in:.4g} <= V <= {res.c_out:.4g}, dV/dt <= -{res.eta_per_s:.4g}")
        inv = d["invariant_set"]
        print(f"  invariant set |q~|: {_fmt(inv['q_error_deg'], 'deg')}")
        print(f"                |dq~|: {_fmt(inv['rate_error_deg_s'], 'deg/s')}")
        print(f"  ultimate bound |q~|: {_fmt(d['ultimate_bound_deg'], 'deg')}")
        big = d["method"].get("largest_start_box_deg")
        if big is not None:
            print(f"  every start at rest with |q~_i| <= {big:.4g} deg lies in V <= c_out")
        entry = res.entry_time_s
        beyond = d["method"].get("entry", {})
        if beyond and not beyond["within_time_domain"]:
            T = d["method"]["time_domain_s"][1]
            print(
                f"  entry into V <= {res.c_in:.4g}: after {entry:.4g} s at the proven rates, "
                f"beyond the time domain [0, {T:g}] s, so NOT proven; from V <= {res.c_out:.4g} "
                f"at t = 0, V <= {beyond['level_at_end']:.4g} at t = {T:g} s"
            )
        else:
            print(
                f"  entry time <= {entry:.4g} s"
                if entry is not None and math.isfinite(entry)
                else ""
            )
    box = d["method"].get("start_box")
    if box is not None:
        where = "inside" if box.get("inside") else "NOT inside"
        print(
            f"  start box |q~| <= {_fmt(box['q_error_deg'], 'deg')} at rest (level V = "
            f"{box['level']:.4g}): {where} V <= c_out; {box.get('shell', '')}"
        )
    proof = d["method"].get("proof")
    if proof is not None:
        lo, hi = proof["proven_for_t_s"]
        print(
            f"  interval proof: {'closed' if proof['proven'] else 'open'}, dV/dt <= "
            f"-{proof['eta_required_per_s']:.4g} proven on the shell for t in [{lo:g}, {hi:g}] s, "
            f"{proof['boxes']} boxes, {proof['seconds']:.1f} s"
            + (f"; {proof['reason']}" if proof["reason"] else "")
        )
    if res.witness is not None:
        print(f"  witness: {res.witness.explanation}")
    print(f"  {res.seconds:.1f} s")
    return exit_code(res.status)
