"""The whole verification of one scenario, stage by stage, into one typed :class:`Record`.

scenario (parsed once) -> SFC (guidelines, constants) -> robot constants (book, tight) -> conditions
(63), (78a), (78b), (80) per variant -> feasible gamma set -> the baseline PD+FF's conditions
(P63)-(P80) on the same constants -> robust failures -> what-if ->
simulation (optional) -> Delta vs empirical k_omega -> the certificate of the real loop (the
report only, :func:`certificate`) -> record. Each stage is a function of typed
inputs; the renderers (Markdown, LaTeX, JSON) read the record and compute nothing themselves.
"""

from __future__ import annotations

import hashlib
import platform
import shlex
import sys
from collections.abc import Callable, Mapping
from dataclasses import replace
from datetime import datetime, timezone
from importlib import metadata
from pathlib import Path

import numpy as np

from sfc_verify import __version__
from sfc_verify.bounds.robot_constants import RobotConstants, robot_constants
from sfc_verify.fuzzy.constants import SpecConstants, spec_constants
from sfc_verify.fuzzy.guidelines import require_sectorial
from sfc_verify.record import (
    RESOLVED_TRAJECTORIES,
    SCHEMA,
    VARIANTS,
    ArmInfo,
    CertificatePlant,
    CertificateRecord,
    DeltaCondition,
    DeltaRow,
    FrictionRecord,
    GainsRecord,
    Landscape,
    PDFFGainsRecord,
    Record,
    Reproducibility,
    Resolved,
    ResolvedSFCJoint,
    ScenarioInfo,
    SFCNNRecord,
    SFCRecord,
    Verification,
    WarningInfo,
    WhatIfRecord,
)
from sfc_verify.resources import display_path, displayed_source
from sfc_verify.robot.model import RobotModel
from sfc_verify.scenario.load import LoadedScenario, load_scenario
from sfc_verify.simulation.metrics import KOmega
from sfc_verify.stability import pdff, whatif
from sfc_verify.stability.conditions import (
    LooseBound,
    Quantity,
    Verdict,
    evaluate,
    feasible_gamma,
)
from sfc_verify.stability.conditions import overall_verdict as _overall
from sfc_verify.stability.inputs import attained_inputs, condition_inputs, robust_failures
from sfc_verify.warn import InputWarning, unique

#: Distributions whose versions the record lists (volatile: ignored when records are compared).
VERSIONED = (
    "numpy",
    "scipy",
    "pin",
    "casadi",
    "sympy",
    "cvxpy",
    "clarabel",
    "python-flint",
    "matplotlib",
    "pillow",
)


def scenario_constants(
    sc: LoadedScenario,
    *,
    workers: int | None,
    scheduler: str | None,
    max_boxes: int,
    progress: Callable[[str], None] | None = None,
    label: str | None = None,
) -> RobotConstants:
    """The robot constants of a scenario; the searches of an arm with 3 or more joints run on a
    Dask client (:func:`sfc_verify.parallel.dask_client`), the 2-joint arm's in-process."""
    kw = dict(
        rel_tol=sc.analysis.rel_tol,
        budget_s=sc.analysis.budget_s,
        trajectory_label=label or f"scenario {sc.name}",
        max_boxes=max_boxes,
        progress=progress,
    )
    if sc.robot.n < 3 and scheduler is None:
        return robot_constants(sc.robot, sc.trajectory, **kw)  # type: ignore[arg-type]
    from sfc_verify.parallel import dask_client

    with dask_client(workers, scheduler) as client:
        return robot_constants(sc.robot, sc.trajectory, client=client, **kw)  # type: ignore[arg-type]


def verify(
    scenario: str | Path | LoadedScenario | None = None,
    *,
    allow_non_sectorial: bool = False,
    simulate: bool | None = None,
    progress: Callable[[str], None] | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
    max_boxes: int | None = None,
    lock: Mapping[str, float] | None = None,
    tip: str | None = None,
    certify: bool = False,
) -> Verification:
    """Run the pipeline on a scenario (a path, a bundled name, a loaded scenario; ``None``: the
    bundled default).

    Args:
        allow_non_sectorial: analyse an SFC that breaks a design guideline (marked in every output)
            instead of raising :class:`~sfc_verify.fuzzy.guidelines.NotSectorialError`.
        simulate: override ``[analysis].simulate``.
        progress: optional callable(str) told about each stage (and about the bounds' searches).
        workers, scheduler, max_boxes: override ``[analysis].workers / scheduler / max_boxes``.
        lock, tip: select the arm over the scenario's ``[robot]`` (as ``--lock``/``--tip``).
        certify: add the certificate of the real loop (the report's "What can be proven
            instead", :func:`certificate`); False leaves it out of the record.
    """
    say = progress or (lambda _msg: None)
    sc = load_scenario(scenario, lock, tip)
    guidelines = require_sectorial(sc.sfc, allow=allow_non_sectorial)
    gamma = sc.experiment.controllers.sfc_nn.gamma
    say("SFC constants")
    sfc_consts = spec_constants(sc.sfc, sectorial=guidelines.sectorial)
    say("robot constants")
    constants = scenario_constants(
        sc,
        workers=sc.analysis.workers if workers is None else workers,
        scheduler=sc.analysis.scheduler if scheduler is None else scheduler,
        max_boxes=sc.analysis.max_boxes if max_boxes is None else max_boxes,
        progress=progress,
    )
    say("conditions")
    viscous = sc.robot.viscous
    inputs = {v: condition_inputs(constants, sfc_consts, viscous, gamma, v) for v in VARIANTS}
    conds = {v: evaluate(inputs[v]) for v in VARIANTS}
    say("what-if")
    what = what_if(inputs["tight"], constants, sfc_consts, sc.robot)
    sim = None
    if sc.analysis.simulate if simulate is None else simulate:
        say("simulation")
        from sfc_verify.simulation.run import run_scenario

        sim = run_scenario(sc)
    arm = ArmInfo.from_summary(_displayed(sc.robot.summary()), display_path(sc.urdf))
    cert = None
    if certify:
        say("certificate of the real loop")
        cert = certificate(sc, arm, progress=lambda m: say(f"certify: {m}"))
    loose = loose_bounds(constants, sc.analysis.max_boxes if max_boxes is None else max_boxes)
    record = Record(
        schema=SCHEMA,
        generated_at=datetime.now(timezone.utc).isoformat(timespec="seconds"),
        scenario=scenario_info(sc),
        arm=arm,
        sfc=SFCRecord(guidelines.sectorial, guidelines, sfc_consts),
        constants=constants,
        condition_inputs=inputs,
        conditions=conds,
        gamma_set={v: feasible_gamma(inputs[v]) for v in VARIANTS},
        verdict=overall_verdict(
            conds,
            guidelines.sectorial,
            attained=evaluate(attained_inputs(constants, sfc_consts, viscous, gamma)),
            loose=loose,
        ),
        baseline=pdff.baseline(
            constants, sc.controllers.pd_ff.kp, sc.controllers.pd_ff.kv, viscous, loose=loose
        ),
        warnings=[
            _warning_info(w)
            for w in unique(
                structural_warnings(sc, inputs["tight"], what)
                + budget_warnings(constants, sc)
                + sc.warnings
                + whatif_warnings(sc, what)
            )
        ],
        robust_failures=robust_failures(constants, sfc_consts, viscous, gamma),
        whatif=what,
        delta_condition=None if sim is None else delta_condition(sc, sim.k_omega),
        simulation=sim,
        reproducibility=reproducibility(sc),
        landscape=landscape(sc.robot, constants),
        certificate=cert,
    )
    return Verification(record, sc, sc.robot, sc.sfc, constants, sim)


#: The controller the report certifies: SFC+FF, the paper's SFC without the NN (SFC+ANN's adaptive
#: weights are a state of their own; :data:`sfc_verify.certificate.dynamics.CERTIFIED_CONTROLLERS`).
REPORT_CERTIFY_CONTROLLER = "sfc-ff"
#: The report runs ``certify`` on arms of at most this many joints: its LMI has 5n blocks per
#: trajectory sample and its proof ~(1/r)^(2n) boxes per time piece. Measured on a loaded 2-core
#: machine (December 2026): the 2-joint default 15 s (no proof needed); ur5_3dof's init scenario
#: 199 s (20 s before the proof, 178 s for the proof's 200 000 boxes); a 6-joint arm's LMI alone
#: over 10 min.
REPORT_CERTIFY_MAX_DOF = 2
#: The interval proof's work budget in the report (boxes; ``certify``'s default is 200 000, about
#: 100 s for 2 joints): the report stays quick, the full run is one command away.
REPORT_PROOF_BOXES = 20_000


def certify_command(arm: ArmInfo, scenario_path: str, controller: str) -> str:
    """The ``sfc-verify certify`` command line of the full run on this scenario and arm."""
    if scenario_path.startswith("bundled:"):
        scen = scenario_path.removeprefix("bundled:").removesuffix(".toml")
    else:
        scen = scenario_path if Path(scenario_path).is_file() else "FILE"
    words = ["sfc-verify", "certify", "--scenario", scen]
    for j in arm.locked:
        if j.reason == "lock":
            words += ["--lock", f"{j.name}={j.value!r}"]
    if arm.tip is not None:
        words += ["--tip", arm.tip]
    return shlex.join(words + ["--controller", controller])


def certificate_plant(sc: LoadedScenario) -> CertificatePlant:
    """The [plant] the certificate is about (limits as ``inf`` without saturation)."""
    p = sc.experiment.plant
    limit = np.asarray(p.effort_limit, float) if p.saturation else np.full(sc.robot.n, np.inf)
    return CertificatePlant(
        saturation=bool(p.saturation),
        effort_limit_N_m=limit.tolist(),
        coulomb_positive_N_m=np.asarray(p.coulomb_positive, float).tolist(),
        coulomb_negative_N_m=np.asarray(p.coulomb_negative, float).tolist(),
        viscous_N_m_s_per_rad=np.asarray(p.viscous, float).tolist(),
    )


def certificate(
    sc: LoadedScenario, arm: ArmInfo, progress: Callable[[str], None] | None = None
) -> CertificateRecord:
    """``sfc-verify certify`` of SFC+FF for the report, with the proof budget bounded to
    :data:`REPORT_PROOF_BOXES`; on arms of more than :data:`REPORT_CERTIFY_MAX_DOF` joints not run
    (the record says why and how to run it)."""
    from sfc_verify.certificate.stage import CertifyOptions
    from sfc_verify.certificate.stage import certify as run_certify

    controller = REPORT_CERTIFY_CONTROLLER
    command = certify_command(arm, display_path(sc.path), controller)
    plant = certificate_plant(sc)
    full_boxes = CertifyOptions().proof_max_boxes
    if sc.robot.n > REPORT_CERTIFY_MAX_DOF:
        note = (
            f"not run: the report runs certify only on arms of up to {REPORT_CERTIFY_MAX_DOF} "
            f"joints, and this arm has {sc.robot.n}. Its cost grows steeply with the number of "
            "joints n (the LMI has 5n blocks per trajectory sample, the interval proof about "
            "(1/r)^(2n) boxes per time piece): about 3 min for 3 joints, over 10 min for the LMI "
            "alone on 6 joints (2-core machine, December 2026). Run it apart: "
            f"{command}"
        )
        return CertificateRecord(controller, False, note, command, None, plant, None)
    opts = CertifyOptions(proof_max_boxes=min(REPORT_PROOF_BOXES, full_boxes))
    result = run_certify(sc, controller, opts, progress)
    proof_ran = "proof" in result.method
    note = (
        f"run by the report (on arms of up to {REPORT_CERTIFY_MAX_DOF} joints) with certify's own "
        "settings except the interval proof's work budget, "
        f"{opts.proof_max_boxes} boxes instead of {full_boxes}"
        + (
            ""
            if proof_ran
            else " (no shell was left to prove, so the budget did not matter: the full run gives "
            "the same result)"
        )
        + f". The full run: {command}"
    )
    return CertificateRecord(controller, True, note, command, opts.proof_max_boxes, plant, result)


def loose_bounds(constants: RobotConstants, max_boxes: int) -> dict[str, LooseBound]:
    """For each condition input that is a robot constant: its tight gap and what would tighten
    it (a larger work budget for searched constants, a slower trajectory for the trajectory
    norms)."""
    out = {}
    for name in ("lambda_min_M", "lambda_max_M", "k_C1", "qd_dot_max", "k_h1", "k_h2"):
        r = constants.get(name, "tight")
        if name == "qd_dot_max":
            setting = "tighten [analysis].rel_tol"
        elif name in ("k_h1", "k_h2"):
            setting = (
                "derived from k_C1, k_M, k_C2, k_g, g_max, lambda{M}: tighten those (larger "
                f"[analysis].max_boxes, now {max_boxes}, or --max-boxes)"
            )
        else:
            setting = f"raise [analysis].max_boxes (now {max_boxes}) or pass --max-boxes"
        out[name] = LooseBound(name, r.rel_gap, setting)
    return out


def overall_verdict(
    conds: dict,
    sectorial: bool,
    attained: list | None = None,
    loose: dict[str, LooseBound] | None = None,
) -> Verdict:
    """The verdict over both variants; a non-sectorial controller is never "proven"."""
    verdict = _overall(conds, attained, loose)
    if sectorial:
        return verdict
    return replace(
        verdict,
        status="unproven" if verdict.status == "proven" else verdict.status,
        reason=verdict.reason
        + "; the controller is NOT sectorial (it breaks a design guideline), so Properties "
        "1-8 behind the conditions are not guaranteed",
    )


def what_if(
    q: dict[str, Quantity], constants: RobotConstants, sfc_consts: SpecConstants, robot: RobotModel
) -> WhatIfRecord:
    """What would have to change, on the tight constants: one factor at a time, then two."""

    def residual(kappa: float) -> tuple[float, float]:
        r = constants.residual_at(kappa, "tight")
        return r["k_h1"], r["k_h2"]

    delta_max = max(j.delta.value for j in sfc_consts.joints)
    items = [
        whatif.slow_down(q, residual),
        whatif.friction(q),
        whatif.fuzzy_gain(q, delta_max, [float(x) for x in robot.effort_limit]),
        whatif.lambda_min_A_needed(q),
        whatif.necessary_ad_bc(q),
        whatif.fuzzy_gain_tradeoff(q, residual),
    ]
    return WhatIfRecord("tight", items)


def _warning_info(w: InputWarning) -> WarningInfo:
    d = w.to_dict()
    return WarningInfo(**dict(d, source=displayed_source(d["source"])))


def _displayed(summary: dict) -> dict:
    """The model summary with its warnings' sources displayed as in the record."""
    warnings = [dict(w, source=displayed_source(w["source"])) for w in summary["warnings"]]
    return dict(summary, warnings=warnings)


#: Words of a constant's note when the wall clock, not the box budget, stopped one of its searches.
CLOCK_STOPPED = ("stopped by the wall-clock budget_s", "wall-clock budget spent")


def budget_warnings(constants: RobotConstants, sc: LoadedScenario) -> tuple[InputWarning, ...]:
    """A warning when the wall-clock stop [analysis].budget_s, not the box budget, ended a search:
    that enclosure is looser than max_boxes allows and depends on the machine's load."""
    stopped = [
        name
        for name, variants in constants.results.items()
        if any(any(w in r.note for w in CLOCK_STOPPED) for r in variants.values())
    ]
    if not stopped:
        return ()
    return (
        InputWarning.of(
            display_path(sc.path),
            "analysis.budget_s",
            f"the search(es) of {', '.join(stopped)} were stopped by the wall-clock budget of "
            f"{sc.analysis.budget_s:g} s per constant and method before their box budget: those "
            "enclosures are looser than [analysis].max_boxes allows and depend on this "
            "machine's load (not reproducible); raise [analysis].budget_s (init writes 600 s)",
            "analysis.budget-stopped",
        ),
    )


def structural_warnings(
    sc: LoadedScenario, q: dict[str, Quantity], what: WhatIfRecord
) -> tuple[InputWarning, ...]:
    """Findings of the arm's structure, said first: joints without viscous friction (no URDF
    ``<dynamics damping>`` and none in [robot.joints]) make (78b), lambda_min{F_v} > gamma (n k_C1
    + lambda_max{M}) + k_h1, fail for every gamma > 0; with the what-if friction that would be
    needed (tight constants); (78a) out of reach of SFC outputs within the torque limits."""
    out = _no_damping(sc, q, what) + _78a_torque_limit(sc, q)
    return out


def _78a_torque_limit(sc: LoadedScenario, q: dict[str, Quantity]) -> tuple[InputWarning, ...]:
    """(78a) lambda_min{A} > k_h2 is out of reach of SFC outputs within the torque limits when
    k_h2 >= min_i effort_i: Property 7 (alpha_i = inf [phi(q~, r) - phi(0, r)] / tanh(q~) over
    both signs of q~) as q~ -> +infinity and -infinity gives phi(+inf, r) - phi(0, r) >= alpha_i
    and phi(0, r) - phi(-inf, r) >= alpha_i, so 2 alpha_i <= phi(+inf, r) - phi(-inf, r) <=
    2 max|phi_i| = 2 delta_i, and delta_i <= effort_i for an output the actuator can give: alpha_i
    <= effort_i, whatever the rule table."""
    eff = np.array([j.effort for j in sc.robot.joints])
    if not np.any(np.isfinite(eff)):
        return ()
    i = int(np.argmin(eff))
    k_h2 = q["k_h2"].value
    if not (q["k_h2"].certified and k_h2 >= eff[i]):
        return ()
    return (
        InputWarning.of(
            "structure",
            "condition (78a)",
            f"lambda_min{{A}} > k_h2 = {k_h2:.4g} N m (tight, certified) cannot hold with SFC "
            "outputs within the torque limits: alpha_i <= delta_i <= effort_i (Property 7 as "
            "q~ -> +infinity and -infinity, any rule table; delta_i the largest output), and "
            f"joint '{sc.robot.joints[i].name}' has {eff[i]:.4g} N m, so lambda_min{{A}} <= "
            f"{eff[i]:.4g} N m; only a smaller k_h2 (a slower trajectory does not remove its "
            "gravity part) or tighter bounds could change this",
            "structure.78a-torque-limit",
        ),
    )


def _no_damping(
    sc: LoadedScenario, q: dict[str, Quantity], what: WhatIfRecord
) -> tuple[InputWarning, ...]:
    bare = [j.name for j in sc.robot.joints if j.damping == 0.0]
    if not bare:
        return ()
    need_78b = q["gamma"].value * (q["n"].value * q["k_C1"].value + q["lambda_max_M"].value)
    need_78b += q["k_h1"].value
    fr = next((w for w in what.items if w.id == "friction"), None)
    whatif_text = (
        f"what-if (all conditions, other factors unchanged): {fr.explanation}"
        if fr is not None
        else "no what-if answer"
    )
    return (
        InputWarning.of(
            "structure",
            "robot.joints",
            f"joint(s) {', '.join(repr(n) for n in bare)} have no viscous friction (no URDF "
            "<dynamics damping>, none in [robot.joints]): lambda_min{F_v} = 0, so SFC+ANN's "
            "condition (78b) fails for every gamma (it needs lambda_min{F_v} > gamma (n k_C1 + "
            f"lambda_max{{M}}) + k_h1 = {need_78b:.4g} N m s/rad at gamma = "
            f"{q['gamma'].value:g} 1/s, tight constants); {whatif_text}. PD+FF's damping comes "
            "from K_v: its (P78b) is not affected",
            "structure.no-damping",
        ),
    )


def whatif_warnings(sc: LoadedScenario, what: WhatIfRecord) -> tuple[InputWarning, ...]:
    """What-if answers that would need more torque than the joints have: the SFC output scale s
    (one factor at a time, and the smallest of the two-factor table) times each joint's largest
    output."""
    peaks = [max(abs(v) for _, v in j.outputs) for j in sc.sfc.joints]
    effort = [j.effort for j in sc.robot.joints]
    scales: list[tuple[float, str, str]] = []
    for w in what.items:
        if w.id == "fuzzy_gain" and w.finite_value is not None:
            scales.append((w.finite_value, "fuzzy_gain", "the SFC output scale it asks for"))
    rows = what.tradeoff_rows() or []
    table = [r.s for r in rows if r.s is not None and np.isfinite(r.s)]
    if table:
        scales.append((min(table), "tradeoff", "the smallest SFC output scale of the table"))
    out = []
    for s, element, label in scales:
        over = [
            f"'{sc.robot.joints[i].name}' ({s * p:.4g} > {e:.4g} N m)"
            for i, (p, e) in enumerate(zip(peaks, effort, strict=True))
            if np.isfinite(e) and s * p > e
        ]
        if over:
            out.append(
                InputWarning.of(
                    "what-if",
                    element,
                    f"{label}, s = {s:.4g}, needs torques above the limits of joint(s) "
                    + ", ".join(over),
                    "whatif.above-effort",
                )
            )
    return tuple(out)


def delta_condition(sc: LoadedScenario, k_om: KOmega | None) -> DeltaCondition | None:
    """lambda_min{Delta} against the empirical k_omega of the simulation (an estimate, never a
    bound)."""
    if k_om is None:
        return None
    lam = float(np.min(sc.controllers.sfc_nn.delta))
    rows = [
        DeltaRow(label, val, "holds (empirical)" if lam >= val else "fails (empirical)")
        for label, val in (
            ("NN residual only", float(k_om.nn_only_N_m)),
            ("NN residual + Coulomb friction", float(k_om.with_friction_N_m)),
        )
    ]
    return DeltaCondition(
        lambda_min_Delta=lam,
        unit="N m",
        rows=rows,
        method="sampled (simulation): an estimate, never a bound",
        definition=k_om.definition,
    )


def scenario_info(sc: LoadedScenario) -> ScenarioInfo:
    """The scenario as given (name, file, hash) and as resolved (SI units, rad)."""
    tr, c, plant = sc.trajectory, sc.controllers, sc.plant
    resolved = Resolved(
        urdf=display_path(sc.urdf),
        trajectory=RESOLVED_TRAJECTORIES[tr.kind](**tr.to_dict()),
        sfc=[
            ResolvedSFCJoint(None, None, None)
            if j.partition is None
            else ResolvedSFCJoint(*(list(p) for p in j.partition))
            for j in sc.sfc.joints
        ],
        gains=GainsRecord(
            pd_ff=PDFFGainsRecord(c.pd_ff.kp.tolist(), c.pd_ff.kv.tolist()),
            sfc_nn=SFCNNRecord(
                gamma_per_s=c.sfc_nn.gamma,
                delta_N_m=c.sfc_nn.delta.tolist(),
                r_gain=_rate(c.sfc_nn.r_gain),
                f_gain=_rate(c.sfc_nn.f_gain),
                hidden=c.sfc_nn.hidden,
                activation=c.sfc_nn.activation,
            ),
        ),
        friction=FrictionRecord(
            viscous_N_m_s_per_rad=sc.robot.viscous.tolist(),
            coulomb_positive_N_m=plant.coulomb_positive.tolist(),
            coulomb_negative_N_m=plant.coulomb_negative.tolist(),
        ),
    )
    return ScenarioInfo(
        name=sc.name,
        description=sc.description,
        path=display_path(sc.path),
        sha256=sc.sha256(),
        resolved=resolved,
    )


def versions() -> dict[str, str]:
    out = {"python": sys.version.split()[0], "sfc-verify": __version__}
    for dist in VERSIONED:
        try:
            out[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            out[dist] = "not installed"
    return out


def reproducibility(sc: LoadedScenario) -> Reproducibility:
    return Reproducibility(
        versions=versions(),
        urdf=display_path(sc.urdf),
        urdf_sha256=hashlib.sha256(Path(sc.urdf).read_bytes()).hexdigest(),
        scenario_sha256=sc.sha256(),
        seed=sc.controllers.sfc_nn.pretrain.seed,
        platform=platform.platform(),
        rel_tol=sc.analysis.rel_tol,
    )


def landscape(robot: RobotModel, constants: RobotConstants) -> Landscape:
    """Eigenvalues of M(q) for the figure: M of a serial arm does not depend on q1; for n = 2 it
    depends on q2 only, so a 1-D sweep is the whole landscape. For n > 2: seeded random
    configurations, sorted (an illustration, not a bound). The certified bounds are drawn over it.
    """
    axis: list
    if robot.n == 2:
        q2 = np.linspace(-np.pi, np.pi, 181)
        lam = np.array([np.linalg.eigvalsh(robot.M(np.array([0.0, x]))) for x in q2])
        kind, axis = "sweep over q2 (M depends on q2 only)", q2.tolist()
    else:
        rng = np.random.default_rng(0)
        qs = rng.uniform(-np.pi, np.pi, (2000, robot.n))
        lam = np.array([np.linalg.eigvalsh(robot.M(q))[[0, -1]] for q in qs])
        lam = lam[np.argsort(lam[:, 0])]
        kind, axis = "2000 seeded random configurations, sorted by lambda_min", list(range(len(qs)))
    return Landscape(
        kind=kind,
        axis=axis,
        lambda_min=lam[:, 0].tolist(),
        lambda_max=lam[:, -1].tolist(),
        bound_lambda_min=constants.get("lambda_min_M", "tight").value,
        bound_lambda_max=constants.get("lambda_max_M", "tight").value,
        unit="kg m^2",
    )


def _rate(r: np.ndarray) -> float | list[float]:
    """A learning-rate diagonal: one number when all its entries are equal."""
    return float(r[0]) if np.all(r == r[0]) else [float(x) for x in r]
