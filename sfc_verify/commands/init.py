"""``sfc-verify init``: a complete, commented starting scenario for an arm."""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

import numpy as np

from sfc_verify import warn
from sfc_verify.commands.common import add_arm_selection, arm_selection
from sfc_verify.errors import InputError
from sfc_verify.outdir import atomic_file, check_output_dir
from sfc_verify.resources import resolve_urdf
from sfc_verify.robot.model import RobotModel
from sfc_verify.scenario.starter import KINDS, GainChoice, design
from sfc_verify.warn import InputWarning

HELP = "write a complete, commented starting scenario for a URDF arm"
DESCRIPTION = """Write a scenario for the arm of --urdf (reduced with --lock / --tip as for the
other commands) on which `check`, `simulate` and `report` run: a trajectory of --trajectory KIND
(paper, fourier, quintic, samples) inside the position and velocity limits; one sectorial fuzzy
controller per joint with the paper's table shape, its outputs sized to condition (78a) on the
PD+FF design's k_h2 where the joint's torque limit allows (else to its gravity and inertia);
PD+FF gains from PD+FF's sufficient conditions; SFC+ANN with the paper's settings and Delta =
0.005 Y2; [plant] = the URDF's friction; a step size from the arm's fastest closed-loop rate; the
[analysis] settings. Every key is commented with the rule that set it. Without --out the
scenario goes to standard output (kind samples needs --out: its CSV is written beside it). An
existing file is not replaced unless --force."""


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("init", help=HELP, description=DESCRIPTION)
    p.add_argument("--urdf", required=True, help="URDF file or bundled name")
    add_arm_selection(p)
    p.add_argument(
        "--trajectory",
        default="paper",
        choices=KINDS,
        help="trajectory kind (default: %(default)s)",
    )
    p.add_argument(
        "--constants",
        default=None,
        metavar="FILE",
        help="design the PD+FF gains on the certified constants of FILE (the JSON of `sfc-verify "
        "bounds --json` or `check --json` on a scenario init wrote for the same arm and options) "
        "instead of sampled estimates",
    )
    p.add_argument(
        "--certify",
        action="store_true",
        help="compute the certified constants of the designed scenario (as `check` does: minutes "
        "for 6 joints) and design the PD+FF gains on them, so that `check` proves PD+FF where "
        "the sampled estimates fall short of loose certified bounds",
    )
    p.add_argument("--out", default=None, metavar="FILE", help="scenario file to write (TOML)")
    p.add_argument("--force", action="store_true", help="replace an existing --out file")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from sfc_verify.scenario.write import scenario_toml

    lock, tip = arm_selection(args)
    out = Path(args.out) if args.out is not None else None
    if args.trajectory == "samples" and out is None:
        raise InputError("--trajectory", "samples", "needs --out FILE (its CSV goes beside it)")
    csv_path = None
    if out is not None:
        if out.exists() and not args.force:
            raise InputError("--out", str(out), "exists (use --force to replace it)")
        if out.exists() and not out.is_file():
            raise InputError("--out", str(out), "is not a file")
        check_output_dir(out.parent if str(out.parent) else Path("."), "--out")
        if args.trajectory == "samples":
            csv_path = out.with_name(out.stem + ".samples.csv")
            if csv_path.exists() and not args.force:
                raise InputError("--out", str(csv_path), "exists (use --force to replace it)")
    urdf = resolve_urdf(args.urdf)
    robot = RobotModel.from_urdf(urdf, lock, tip)
    warn.emit(robot.warnings)
    print(f"sfc-verify: designing a starting scenario for {robot.name} ...", file=sys.stderr)
    if args.constants is not None and args.certify:
        raise InputError("--certify", "", "give either --certify or --constants FILE")
    given = None
    if args.constants is not None:
        given = _constants(_read_record(Path(args.constants)), Path(args.constants).name, robot)
    designed: list = []
    st = design(
        robot, args.trajectory, pd_gains=lambda r, t, m: _pd_gains(r, t, m, designed, given)
    )
    if given is not None:
        _same_trajectory(args.constants, given[0], st.trajectory)
    if args.certify:
        record = _certified_record(robot, st, urdf, lock, tip, args.trajectory, out)
        given = _constants(record, "the designed scenario (--certify)", robot)
        designed.clear()
        st = design(
            robot, args.trajectory, pd_gains=lambda r, t, m: _pd_gains(r, t, m, designed, given)
        )
    found = [InputWarning.of("init", "controllers.pd_ff", f, "init.pd-limit") for f in st.findings]
    found += structural(robot, st, designed[0].estimates.k_h1 if designed else None)
    if designed:
        found += torque_findings(robot, st)
    warn.emit(tuple(found))
    ref = str(urdf.resolve())
    if out is not None:
        rel = os.path.relpath(urdf.resolve(), out.resolve().parent)
        if not rel.startswith(os.path.join("..", "..")):  # nearby: keep the pair movable
            ref = rel
    text = scenario_toml(
        robot,
        st,
        ref,
        lock,
        tip,
        args.trajectory,
        None if csv_path is None else csv_path.name,
        tuple(f"{w.element}: {w.problem}" for w in found if w.code != "init.pd-limit"),
    )
    if out is None:
        sys.stdout.write(text)
        return 0
    written = []
    if csv_path is not None and st.samples_csv is not None:
        # the CSV first: a kill in between leaves no scenario that names a missing file
        rows = "\n".join(",".join(f"{x:.9g}" for x in row) for row in st.samples_csv)
        header = "t," + ",".join(j.name for j in robot.joints)
        _write_atomic(csv_path, header + "\n" + rows + "\n")
        written.append(csv_path)
    _write_atomic(out, text)
    written.insert(0, out)
    print(f"wrote {', '.join(str(p) for p in written)}")
    lim = np.array([j.effort for j in robot.joints])
    if not np.all(np.isfinite(lim)):
        print(
            "note: joints without an effort limit get SFC outputs bounded by no torque limit "
            "(from their gravity and inertia, raised to (78a)'s target); give "
            "[robot.joints.NAME] effort_N_m to bound them",
            file=sys.stderr,
        )
    return 0


def _read_record(path: Path):
    import json

    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError) as e:
        raise InputError("--constants", str(path), f"not a readable JSON file ({e})") from None


def _certified_record(robot, st, urdf: Path, lock, tip, kind: str, out: Path | None) -> dict:
    """The certified constants (``sfc-verify bounds --json`` record) of the scenario designed so
    far, computed as ``check`` computes them (the scenario's [analysis] settings)."""
    from sfc_verify.commands.common import progress_printer
    from sfc_verify.pipeline import scenario_constants
    from sfc_verify.scenario.load import scenario_from_text
    from sfc_verify.scenario.write import scenario_toml

    text = scenario_toml(robot, st, str(urdf.resolve()), lock, tip, kind, None)
    if kind == "samples":  # the CSV is not written yet: certify the trajectory it samples
        raise InputError("--certify", "samples", "not available with --trajectory samples")
    source = (out if out is not None else Path.cwd() / "init.toml").resolve()
    sc = scenario_from_text(text, source)
    print("sfc-verify: --certify: computing the certified constants ...", file=sys.stderr)
    constants = scenario_constants(
        sc,
        workers=sc.analysis.workers,
        scheduler=sc.analysis.scheduler,
        max_boxes=sc.analysis.max_boxes,
        progress=progress_printer(),
    )
    return constants.to_dict()


def _constants(record, label: str, robot: RobotModel):
    """(constants, where from) of a bounds / check JSON record for ``robot``: the variant (tight
    or book) whose constants need the smaller K_p; InputError when it is not such a record, is for
    another arm, or its constants are not all certified."""
    from sfc_verify.stability.pdff_design import from_bounds_record, required_kp

    path = label
    if isinstance(record, dict) and record.get("schema") == "sfc-verify/report/1":
        record = record.get("constants")
    try:
        if record["robot"] != robot.name or int(record["dof"]) != robot.n:
            raise InputError(
                "--constants",
                str(path),
                f"constants of {record['robot']} ({record['dof']} joints), not of {robot.name} "
                f"({robot.n} joints)",
            )
        options = [(from_bounds_record(record, v), v) for v in ("tight", "book")]
    except (KeyError, TypeError, ValueError):
        raise InputError(
            "--constants", str(path), "not the JSON of `sfc-verify bounds --json` / `check --json`"
        ) from None
    usable = [(est, v) for (est, cert), v in options if cert]
    if not usable:
        raise InputError("--constants", str(path), "its constants are not all certified")
    if not any(est.lambda_min_M > 0.0 for est, _ in usable):
        raise _no_lambda_min(usable, str(path))
    usable = [(est, v) for est, v in usable if est.lambda_min_M > 0.0]
    fv_max = float(np.max(robot.viscous)) if robot.n else 0.0
    est, variant = min(usable, key=lambda o: required_kp(o[0], fv_max)[0])
    return est, f"the certified {variant} constants of {label}"


def _no_lambda_min(usable: list, path: str) -> InputError:
    """The error when every certified variant has lambda_min{M} <= 0 (the lower end of its
    enclosure, e.g. of a 7-joint arm): (P63) holds for no gamma > 0, so no gains can be
    designed on these constants."""
    values = ", ".join(f"{v} {est.lambda_min_M:.3g}" for est, v in usable)
    return InputError(
        "--constants",
        path,
        f"its certified lambda_min{{M}} is not positive ({values} kg m^2, the lower ends of the "
        "enclosures): PD+FF's (P63) holds for no gamma > 0 on these constants, so no K_p meets "
        "the conditions; design on the sampled constants (init without --constants / "
        "--certify) and let `check` judge them",
    )


def _same_trajectory(path: str, est, traj) -> None:
    """InputError when the certified sup ||dq_d|| of the file is below the one of the trajectory
    init designed (the file is for another trajectory)."""
    t = np.linspace(0.0, float(traj.sample_window_s()), 4000)
    speed = float(np.max(np.linalg.norm(traj(t)[1], axis=0)))
    if est.qd_dot_max < speed * (1 - 1e-9) or est.qd_dot_max > 1.5 * speed:
        raise InputError(
            "--constants",
            str(path),
            f"its ||dq_d||_M = {est.qd_dot_max:.6g} rad/s is not that of the trajectory init "
            f"designs ({speed:.6g} rad/s sampled): constants of another trajectory (run init with "
            "the same options as for the scenario they were computed on)",
        )


def _pd_gains(robot: RobotModel, traj, inertia: np.ndarray, keep: list, given=None) -> GainChoice:
    """K_p, K_v from the PD+FF sufficient conditions (:mod:`sfc_verify.stability.pdff_design`),
    with the k_h2 they were designed on (the SFC's outputs are sized to it); the design is
    appended to ``keep``."""
    from sfc_verify.stability.pdff_design import MARGIN, design_gains

    g = design_gains(robot, traj, inertia, given=given)
    keep.append(g)
    return GainChoice(g.kp, g.kv, g.rule, g.used.k_h2, MARGIN)


def torque_findings(robot: RobotModel, st) -> list[InputWarning]:
    """What the effort limits rule out: SFC+ANN's (78a) on every joint init could not size to
    it (``st.alpha_short``: effort_i < 2 alpha*, since init's table gives alpha_i = min(Y1, Y2 -
    Y1) min(1, 1 / P1) <= Y2_i / 2 <= effort_i / 2, :mod:`sfc_verify.scenario.sfc_outputs`); and
    where PD+FF's K_p saturates the weakest joint (the analysis, like the paper's, assumes it
    does not)."""
    eff = np.array([j.effort for j in robot.joints])
    out = []
    if st.alpha_short and st.alpha_target is not None and st.alpha_margin is not None:
        target, margin = st.alpha_target, st.alpha_margin
        joints = ", ".join(f"'{robot.joints[i].name}' ({eff[i]:.4g} N m)" for i in st.alpha_short)
        met = [i for i in range(robot.n) if i not in st.alpha_short]
        rest = (
            f"; the other joints meet alpha* (alpha_i >= {float(np.min(st.alpha[met])):.4g} N m)"
            if met
            else ""
        )
        out.append(
            InputWarning.of(
                "init",
                "condition (78a)",
                f"SFC+ANN's (78a) lambda_min{{A}} > k_h2 (k_h2 = {target / margin:.4g} N m "
                f"on the design's constants, target alpha* = {margin:g} k_h2 = "
                f"{target:.4g} N m) is out of reach of SFC outputs within the torque limits on "
                f"joint(s) {joints}: with init's table alpha_i <= Y2_i / 2 <= effort_i / 2, and "
                f"each would need an effort limit of 2 alpha* = {2 * target:.4g} N m; their "
                f"outputs follow the acceleration rule{rest}",
                "structure.78a-torque-limit",
            )
        )
    if not np.any(np.isfinite(eff)):
        return out
    i = int(np.argmin(eff))
    name = robot.joints[i].name
    kp = float(st.kp[i])
    out.append(
        InputWarning.of(
            "init",
            "controllers.pd_ff",
            f"PD+FF's K_p = {kp:.4g} N m/rad (the scenario's) saturates joint '{name}' "
            f"({eff[i]:.4g} N m) beyond an error of about {eff[i] / kp:.3g} rad: the PD+FF "
            "analysis, like the paper's, ignores saturation",
            "init.pd-saturation",
        )
    )
    return out


def structural(robot: RobotModel, st, k_h1: float | None) -> list[InputWarning]:
    """What the arm's structure decides before any gain is chosen: joints without viscous
    friction ((78b) of SFC+ANN fails for every gamma) and joints that look like a gripper's
    (a suggested --lock)."""
    out = []
    bare = [j.name for j in robot.joints if j.damping == 0.0]
    if bare:
        need = (
            f" (it needs lambda_min{{F_v}} > k_h1, about {k_h1:.3g} N m s/rad on the design's "
            "constants, and more for gamma > 0; `sfc-verify check` gives the what-if value)"
            if k_h1 is not None
            else ""
        )
        out.append(
            InputWarning.of(
                "init",
                "robot.joints",
                f"joint(s) {', '.join(repr(n) for n in bare)} have no <dynamics damping> "
                f"(F_v = 0): SFC+ANN's condition (78b) fails for every gamma{need}; give "
                "[robot.joints.NAME] viscous_N_m_s_per_rad if the arm has viscous friction. PD+FF "
                "takes its damping from K_v",
                "structure.no-damping",
            )
        )
    from sfc_verify.scenario.starter import gripper_like

    for name, value, why in gripper_like(robot, st.scales):
        by_name = "its name contains" in why
        out.append(
            InputWarning.of(
                "init",
                f"joint '{name}'",
                (
                    f"looks like a gripper joint ({why}): to leave it out of the arm, run init "
                    f"again with --lock {name}={value:g}"
                    if by_name
                    else f"moves almost no inertia ({why}): if it is a gripper's, run init again "
                    f"with --lock {name}={value:g}; a wrist joint this light is legal, but "
                    "lambda_min{M} <= M_ii, so it holds (63) and (P63) to a small gamma"
                ),
                "init.gripper-like",
            )
        )
    return out


def _write_atomic(path: Path, text: str) -> None:
    """``path`` holds its previous content or the whole text, never a part (a symlink: the file
    it points to is replaced); a killed run's leftovers are removed by the next one."""
    with atomic_file(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
