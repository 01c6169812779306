"""The certificate stage: scenario + controller -> :class:`CertificateResult` (issue 23).

1. the error dynamics of the loop the simulation integrates (:mod:`.dynamics`);
2. a candidate P from the LMI (:mod:`.lmi`) over trajectory samples of [0, T] (T = the scenario's
   simulation horizon), the samples of smallest torque margin included;
3. dV/dt sampled on level sets of V (:mod:`.sampled`): the widest shell c_in <= V <= c_out with no
   sample of dV/dt >= 0, or the worst point as a witness (:mod:`.witness`);
4. the shell proven by interval branch and bound (:mod:`.proof`) — the only way to "proven".

The levels are those of the LMI: V <= 1 is the set the Coulomb disturbance (normalised by its
bound) keeps attracting, V <= c_out the set where the sector condition of the torque margins holds
(:mod:`.lmi`), so they carry the arm's friction and torque scale. What ties them to the arm's error
scale is :mod:`.scale` (cells: the SFC's first breakpoints P1 rad and R1 rad/s per joint): a P
whose V <= c_out is thinner than 1e-3 cell in some direction is a collapsed SDP solution and is
rejected; without Coulomb friction (P free up to a factor) P is scaled up until V <= c_out lies in
the first cell; a witness below 1e-3 cell (or at round-off of dV/dt) is reported as "undecided"
with the reason, never as an obstruction. With Coulomb friction nothing is rescaled.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from sfc_verify.certificate.dynamics import CERTIFIED_CONTROLLERS, ErrorDynamics
from sfc_verify.certificate.lmi import LinearSample, LmiSolution, LmiSolver
from sfc_verify.certificate.result import CertificateResult, ellipsoid_extents, level_after
from sfc_verify.certificate.sampled import refine_maximum, scan_levels
from sfc_verify.certificate.scale import (
    MIN_EXTENT,
    arm_scale,
    below_scale,
    fit_to_cells,
    smallest_extent,
)
from sfc_verify.certificate.start_box import largest_start_box_deg, start_level
from sfc_verify.certificate.witness import explain
from sfc_verify.errors import InputError
from sfc_verify.scenario.load import LoadedScenario

Progress = Callable[[str], None]


@dataclass(frozen=True)
class CertifyOptions:
    """Work settings of :func:`certify` (the result depends on them, not on the clock)."""

    lmi_uniform: int = 40  #: uniform LMI samples over [0, T]
    lmi_worst: int = 10  #: + the samples of smallest margin, per joint
    c_outs: tuple[float, ...] = (2.0, 1.5)  #: outer levels tried, largest first
    alphas: tuple[float, ...] = (10.0, 5.0, 1.0)  #: decay rates tried (1/s)
    scan_times: int = 300  #: uniform time samples of the level scan (+ the LMI samples)
    scan_points: int = 100  #: sphere points per level and time
    level_factors: tuple[float, ...] = tuple(float(x) for x in np.geomspace(0.25, 2.0, 13))
    seed: int = 0
    prove: bool = True
    proof_max_boxes: int = 200_000  #: work budget of the interval proof (boxes)
    proof_t_pieces: int = 1000  #: t pieces, proven one after the other
    #: the proof requires dV/dt <= -this x the sampled eta (a floor: the record's eta is the proven
    #: one). The sampled eta over-estimates the worst margin: on the paper's arm with half its
    #: Coulomb friction it is 1.64/s, while dV/dt = -0.12/s at t = 6.159 s on V = 1; at 0.25 the
    #: proof stuck at t = 3.24 s, at 0.05 it proved all of [0, 10] s (10.9 M boxes, 1 033 s).
    eta_fraction: float = 0.05
    grid: int = 2001  #: fine time grid for margins and the LMI's sample choice
    #: reject a P whose V <= c_out is thinner than this many partition cells (:mod:`.scale`; 0:
    #: accept every P the solver returns)
    min_extent: float = MIN_EXTENT
    #: starts at rest |q~_i| <= these (deg; one value, or one per joint) that V <= c_out must
    #: contain (:mod:`.start_box`): the scan is extended to their level and the shell's c_out is
    #: put there when the sampled dV/dt allows it. None: the widest sampled shell.
    start_box_deg: tuple[float, ...] | None = None


def _quiet(_: str) -> None:
    pass


def _scale(n: int) -> np.ndarray:
    """Conditioning scale of the LMI: 0.02 rad and 0.2 rad/s."""
    return np.concatenate([np.full(n, 0.02), np.full(n, 0.2)])


def linear_samples(dyn: ErrorDynamics, times: np.ndarray) -> list[LinearSample]:
    """The linearised loop at each time."""
    n = dyn.n
    A, B, K, tff = (np.asarray(v) for v in dyn.lin.map(len(times))(times.reshape(1, -1)))
    out = []
    for k, t in enumerate(times):
        m = dyn.limit_N_m - np.abs(tff[:, k])
        out.append(
            LinearSample(
                float(t),
                A[:, 2 * n * k : 2 * n * (k + 1)],
                B[:, n * k : n * (k + 1)],
                K[:, 2 * n * k : 2 * n * (k + 1)],
                m,
            )
        )
    return out


def choose_samples(fine: list[LinearSample], uniform: int, worst: int) -> list[LinearSample]:
    """``uniform`` evenly spaced samples plus, per joint, the ``worst`` of smallest margin."""
    idx = set(np.linspace(0, len(fine) - 1, uniform).astype(int).tolist())
    margins = np.array([s.margin_N_m for s in fine])
    for i in range(margins.shape[1]):
        if np.all(np.isfinite(margins[:, i])):
            idx |= set(np.argsort(margins[:, i])[:worst].tolist())
    return [fine[k] for k in sorted(idx)]


def _reject(sol: LmiSolution, cells: np.ndarray, opt: CertifyOptions, record: dict) -> LmiSolution:
    """``sol`` as infeasible when its P is below the arm's scale (:mod:`.scale`); the smallest
    extent (partition cells) and the reason go into ``record``."""
    if sol.P is None:
        return sol
    record["smallest_extent_cells"] = smallest_extent(sol.P, sol.c_out, cells)
    why = below_scale(sol.P, sol.c_out, cells, opt.min_extent)
    if why is None:
        return sol
    record["rejected"] = why
    return replace(sol, feasible=False, P=None, rho_rad2=np.inf, status=f"{sol.status}, rejected")


def find_lmi(
    solver: LmiSolver,
    dyn: ErrorDynamics,
    opt: CertifyOptions,
    say: Progress,
    cells: np.ndarray,
) -> tuple[LmiSolution, list[dict]]:
    """The first feasible (c_out, alpha) of the grid, largest c_out first, whose P is not below
    the arm's scale ``cells`` (:func:`.scale.arm_scale`); the attempts (one problem, built on the
    first and re-solved with the next values)."""
    tried = []
    F = dyn.coulomb_max_N_m()
    last: LmiSolution | None = None
    for c_out in opt.c_outs:
        for alpha in opt.alphas:
            t0 = time.perf_counter()
            sol = solver.solve(F, alpha, c_out)
            rec = {
                "c_out": c_out,
                "alpha_per_s": alpha,
                "status": sol.status,
                "seconds": round(time.perf_counter() - t0, 3),
            }
            sol = _reject(sol, cells, opt, rec)
            tried.append(rec)
            say(
                f"LMI c_out = {c_out:g}, alpha = {alpha:g}/s: {rec['status']}"
                + (f" ({rec['rejected']})" if "rejected" in rec else "")
            )
            last = sol
            if sol.feasible:
                return sol, tried
    assert last is not None
    return last, tried


def _fallback(
    solver: LmiSolver,
    dyn: ErrorDynamics,
    opt: CertifyOptions,
    method: dict,
    say: Progress,
    cells: np.ndarray,
) -> np.ndarray | None:
    """P of the LMI with the Coulomb bound scaled down (0.75, 0.5, 0.25, 0), else without
    saturation: the best V of a relaxed loop, for the witness on the real one. ``solver``: the
    one of :func:`find_lmi`, re-solved while the Coulomb-active joints stay the same."""
    F = dyn.coulomb_max_N_m()
    n = dyn.n

    def attempt(sol: LmiSolution, label: str, record_as: str) -> np.ndarray | None:
        """Say and record one relaxed solution (before the scale test); its P if it is kept."""
        rec: dict = {}
        sol = _reject(sol, cells, opt, rec)
        say(
            f"{label} (relaxed, for the witness): {sol.status}"
            + (f" ({rec['rejected']})" if "rejected" in rec else "")
        )
        if "rejected" in rec:
            method["lmi"].setdefault("fallback_rejected", []).append(
                f"{record_as}: {rec['rejected']}"
            )
        return sol.P

    for factor in (0.75, 0.5, 0.25, 0.0) if np.any(F > 0) else ():
        P = attempt(
            solver.solve(F * factor, opt.alphas[0], opt.c_outs[-1]),
            f"LMI with Coulomb friction x {factor:g}",
            f"Coulomb bound x {factor:g}",
        )
        if P is not None:
            method["lmi"]["fallback"] = f"P of the LMI with the Coulomb bound x {factor:g}"
            return P
    free = [LinearSample(s.t_s, s.A, s.B, s.K, np.full(n, np.inf)) for s in solver.samples]
    free_solver = LmiSolver(free, _scale(n))
    for alpha in (opt.alphas[-1], 0.1):
        P = attempt(
            free_solver.solve(F, alpha, opt.c_outs[0]),
            f"LMI without saturation, alpha = {alpha:g}/s",
            f"without saturation, alpha = {alpha:g}/s",
        )
        if P is not None:
            method["lmi"]["fallback"] = f"P of the LMI without saturation (alpha = {alpha:g}/s)"
            return P
    method["lmi"]["fallback"] = (
        "none: the LMI is infeasible (or its P below the arm's scale) even without saturation"
    )
    return None


def _best_run(levels: np.ndarray, vmax: np.ndarray) -> tuple[int, int] | None:
    """(first, last) indices of the contiguous run of levels with max dV/dt < 0 whose ratio
    c_last / c_first is largest (None when no level is negative)."""
    best, start = None, None
    for k in range(len(levels) + 1):
        neg = k < len(levels) and vmax[k] < 0
        if neg and start is None:
            start = k
        if not neg and start is not None:
            cand = (start, k - 1)
            if (
                best is None
                or levels[cand[1]] / levels[cand[0]] > levels[best[1]] / levels[best[0]]
            ):
                best = cand
            start = None
    return best


def _run_through(vmax: np.ndarray, k: int) -> tuple[int, int] | None:
    """(first, k): the contiguous run of levels with max dV/dt < 0 that ends at level ``k``
    (None when level k itself is not negative)."""
    if not vmax[k] < 0:
        return None
    first = k
    while first > 0 and vmax[first - 1] < 0:
        first -= 1
    return first, k


def start_box_rad(start_box_deg: tuple[float, ...], n: int) -> np.ndarray:
    """The start box's half-widths in rad: one value for every joint, or one per joint."""
    b = np.asarray(start_box_deg, float)
    if b.ndim != 1 or len(b) not in (1, n):
        raise InputError(
            "--start-box", ",".join(map(str, start_box_deg)), f"give 1 or {n} values (deg)"
        )
    if not np.all(np.isfinite(b)) or np.any(b <= 0):
        raise InputError(
            "--start-box", ",".join(map(str, start_box_deg)), "each value must be finite and > 0"
        )
    return np.radians(np.broadcast_to(b, (n,)).astype(float))


def _levels_to(levels: np.ndarray, need: float) -> np.ndarray:
    """``levels`` with ``need`` added, and geometric steps of the levels' own ratio up to it when
    it lies above them."""
    ratio = float(levels[1] / levels[0]) if len(levels) > 1 else 2.0
    extra = [need]
    c = float(levels.max()) * ratio
    while c < need * (1 - 1e-9):
        extra.append(c)
        c *= ratio
    return np.unique(np.concatenate([levels, extra]))


def certify(
    scenario: LoadedScenario,
    controller: str = "sfc-ff",
    options: CertifyOptions | None = None,
    progress: Progress | None = None,
) -> CertificateResult:
    """Search a certified invariant shell of the error dynamics of ``controller``."""
    from sfc_verify.certificate.dynamics import build_error_dynamics

    opt = options or CertifyOptions()
    say = progress or _quiet
    if controller not in CERTIFIED_CONTROLLERS:
        raise InputError(
            "--controller",
            controller,
            f"no certificate for this controller (one of {', '.join(CERTIFIED_CONTROLLERS)})",
        )
    t_start = time.perf_counter()
    T = float(scenario.simulation.horizon_s)
    say(f"error dynamics of {controller} (t in [0, {T:g}] s)")
    dyn = build_error_dynamics(scenario, controller)
    box_rad = None if opt.start_box_deg is None else start_box_rad(opt.start_box_deg, dyn.n)
    names = tuple(j.name for j in scenario.robot.joints)
    fine = linear_samples(dyn, np.linspace(0.0, T, opt.grid))
    samples = choose_samples(fine, opt.lmi_uniform, opt.lmi_worst)
    solver = LmiSolver(samples, _scale(dyn.n), box_rad)
    cells = arm_scale(scenario)
    sol, tried = find_lmi(solver, dyn, opt, say, cells)
    box_lmi = None
    if box_rad is not None:
        box_lmi = "(L3): the start box's vertices inside V <= c_out"
        if not sol.feasible:  # the box asks too much of a quadratic V: P without it
            say("LMI with the start box infeasible: solving without it")
            box_lmi = (
                "(L3) infeasible at every (c_out, alpha) tried: no quadratic V of this LMI has "
                "the start box inside V <= c_out; P solved without it"
            )
            solver = LmiSolver(samples, _scale(dyn.n))
            sol, more = find_lmi(solver, dyn, opt, say, cells)
            tried = tried + more
    method: dict = {
        "lyapunov": "V = x^T P x, x = (q~ rad, dq~ rad/s)",
        "time_domain_s": [0.0, T],
        "arm_scale": {
            "q_error_rad": cells[: dyn.n].tolist(),
            "rate_error_rad_s": cells[dyn.n :].tolist(),
            "rule": f"the SFC's first breakpoints; a P with V <= c_out thinner than "
            f"{opt.min_extent:g} of them is rejected, a witness below that scale is no obstruction",
        },
        "lmi": {"samples": len(samples), "attempts": tried, "feasible": sol.feasible},
    }
    P = sol.P
    if P is None:  # the best V of a relaxed loop: the candidate the witness speaks against
        P = _fallback(solver, dyn, opt, method, say, cells)
    if P is None:
        method["description"] = (
            "no quadratic V: the LMI of the linearised loop is infeasible, even without "
            "saturation, at the trajectory samples"
        )
        return CertificateResult(
            controller, "none", method=method, seconds=time.perf_counter() - t_start
        )
    c_ref = sol.c_out if sol.feasible else opt.c_outs[0]
    if not np.any(dyn.coulomb_max_N_m() > 0):  # P free up to a factor: fit V <= c_ref to the arm
        P, k = fit_to_cells(P, c_ref, cells)
        method["lmi"]["normalisation"] = (
            f"no Coulomb friction: P x {k:.6g} so that V <= {c_ref:g} lies in the SFC's first "
            "partition cell"
            if k > 1
            else f"no Coulomb friction: V <= {c_ref:g} already lies in the first partition cell"
        )
    levels = c_ref * np.asarray(opt.level_factors)
    need = None
    if box_rad is not None:
        need = start_level(P, box_rad)
        levels = _levels_to(levels, need)
        method["start_box"] = {
            "q_error_deg": np.degrees(box_rad).tolist(),
            "level": need,
            "lmi": box_lmi,
        }
    times = np.unique(np.concatenate([np.linspace(0, T, opt.scan_times), [s.t_s for s in samples]]))
    say(f"sampling dV/dt on {len(levels)} levels x {len(times)} times x {opt.scan_points} points")
    scan = scan_levels(dyn, P, levels.tolist(), times, opt.scan_points, opt.seed)
    method["P"] = P.tolist()
    method["sampled_levels"] = {"c": scan.levels.tolist(), "max_vdot": scan.max_vdot.tolist()}
    run = _best_run(scan.levels, scan.max_vdot)
    if need is not None:
        k_need = int(np.argmin(np.abs(scan.levels - need)))
        through = _run_through(scan.max_vdot, k_need)
        if through is not None and through[0] < k_need:
            run = through
            method["start_box"]["shell"] = "c_out is the start box's level"
        else:
            method["start_box"]["shell"] = (
                f"not reached: sampled max dV/dt = {scan.max_vdot[k_need]:+.4g} at V = {need:.4g}"
                if through is None
                else f"not reached: no level below V = {need:.4g} has sampled dV/dt < 0 next to it"
            ) + "; the widest sampled shell instead"
    if run is None or run[0] == run[1]:
        # the witness: on the largest level in [1, c_ref] where dV/dt > 0 was sampled (there the
        # sublevel set is not invariant); V <= 1 is the LMI's attracting set, where a
        # disturbance may push V up. No such level: the largest sampled dV/dt.
        inside = (scan.levels >= 1 - 1e-12) & (scan.levels <= c_ref * (1 + 1e-12))
        pos = np.flatnonzero(inside & (scan.max_vdot > 0))
        k = int(pos[-1]) if len(pos) else int(np.argmax(np.where(inside, scan.max_vdot, -np.inf)))
        t_w, x_w, _ = refine_maximum(
            dyn, P, float(scan.levels[k]), float(scan.argmax_t_s[k]), scan.argmax_x[k], (0.0, T)
        )
        wit = explain(dyn, P, t_w, x_w, names, cells)
        say(f"witness: {wit.explanation}")
        method["description"] = "LMI candidate, sampled level sets: a point with dV/dt > 0"
        status = "none"
        if wit.not_obstruction is not None:
            status = "undecided"
            method["undecided_reason"] = wit.not_obstruction
            method["description"] = (
                "LMI candidate, sampled level sets: dV/dt > 0 only at round-off scale (no "
                "obstruction, no certificate)"
            )
        return CertificateResult(
            controller, status, P, witness=wit, method=method, seconds=time.perf_counter() - t_start
        )
    first = run[0] + 1 if run[1] - run[0] >= 2 else run[0]  # one level of margin when possible
    c_in, c_out = float(scan.levels[first]), float(scan.levels[run[1]])
    eta = float(-np.max(scan.max_vdot[first : run[1] + 1]))
    method["description"] = "LMI candidate, sampled level sets only (not a proof)"
    method["shell"] = {"c_in": c_in, "c_out": c_out}
    method["largest_start_box_deg"] = largest_start_box_deg(P, c_out, dyn.n)
    if need is not None:
        method["start_box"]["inside"] = bool(need <= c_out)
    if opt.prove:
        from sfc_verify.certificate.proof import extents_upper, prove_shell

        say(f"interval proof on {c_in:.4g} <= V <= {c_out:.4g}, t in [0, {T:g}] s")
        pr = prove_shell(
            scenario,
            controller,
            P,
            c_in,
            c_out,
            (0.0, T),
            opt.proof_max_boxes,
            t_pieces=opt.proof_t_pieces,
            progress=say,
            eta_required=opt.eta_fraction * eta,
        )
        method["proof"] = {
            "method": "interval branch and bound (product form of 2 (P x)^T f with f's interval "
            "Jacobian and a shell multiplier, the SFC in its exact central-cell form where the "
            "box lies in that cell, one bound per sign of dq_i where it may vanish, outward "
            "rounding) over t x shell",
            "proven": pr.proven,
            "proven_for_t_s": [0.0, pr.proven_until_s],
            "eta_required_per_s": opt.eta_fraction * eta,
            # the proven rate (the smallest -dV/dt bound of the boxes) and per band of V
            "eta_proven_per_s": pr.eta_per_s if pr.proven else None,
            "band_eta": [list(b) for b in pr.band_eta] if pr.proven else None,
            "boxes": pr.boxes,
            "seconds": round(pr.seconds, 3),
            "reason": pr.reason,
            "shell_eps": pr.eps,
        }
        if pr.counterexample is not None:
            t_c, x_c = pr.counterexample
            wit = explain(dyn, P, t_c, x_c, names, cells)
            method["description"] = "interval proof: dV/dt >= 0 proven at a point of the shell"
            status = "none"
            if wit.not_obstruction is not None:
                status = "undecided"
                method["undecided_reason"] = wit.not_obstruction
            return CertificateResult(
                controller,
                status,
                P,
                c_in,
                c_out,
                witness=wit,
                method=method,
                seconds=time.perf_counter() - t_start,
            )
        if pr.proven and pr.eta_per_s is not None:
            entry = sum((hi - lo) / e for lo, hi, e in pr.band_eta)
            # the decrease is proven on [0, T] only: the entry counts only if it fits there
            method["entry"] = {
                "time_s": entry,
                "within_time_domain": bool(entry <= T),
                "level_at_end": level_after(list(pr.band_eta), c_out, T),
                "rule": "from V <= c_out at t = 0, V <= level_at_end at t = T (the proven "
                "decrease band by band); V <= c_in is entered by t = time_s only if that is <= T",
            }
            method["description"] = (
                "proven: dV/dt <= -eta on the shell for every t in the time domain (interval "
                "branch and bound on the exact P, positive definite in rational arithmetic)"
            )
            return CertificateResult(
                controller,
                "proven",
                P,
                c_in,
                c_out,
                pr.eta_per_s,
                extents_upper(P, c_out),
                extents_upper(P, c_in),
                entry,
                None,
                method,
                time.perf_counter() - t_start,
            )
    return CertificateResult(
        controller,
        "undecided",
        P,
        c_in,
        c_out,
        eta,
        ellipsoid_extents(P, c_out),
        ellipsoid_extents(P, c_in),
        (c_out - c_in) / eta,
        None,
        method,
        time.perf_counter() - t_start,
    )
