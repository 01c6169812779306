"""Golden outputs: every ``--json`` output of the bundled inputs, as recorded in tests/data/golden/.

The files were written by the code before the layout change (issue 12, commit 5ae85d6) and pin
the behaviour: a change of any value is either a regression or an intended change that the branch
making it states (by updating the file, with `python tests/golden.py --update NAME`, and saying why
in its commit and closing note).

Comparison (:func:`differences`): same structure, equal strings, numbers within 1e-9 relative
(the certificate's SDP-derived record: 1e-6 and solver statuses by class, see :data:`SDP_PATH`);
volatile fields (timings, timestamps, versions, platform) are ignored; paths of bundled files and of
tests/data are written as ``bundled:NAME`` / ``tests/data/NAME``. A closed loop that is sensitive to
1e-9 rad changes of its initial state (its recorded RMS spread is wider than round-off: SFC+ANN with
the printed learning rates) is chaotic on the simulated horizon, so its run-derived numbers differ
between machines and are left out; its structure is still compared.
"""

from __future__ import annotations

import argparse
import io
import json
import math
import sys
from contextlib import redirect_stdout
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[1]
GOLDEN = REPO / "tests" / "data" / "golden"
VOLATILE = {
    "generated_at",
    "seconds",
    "wall_s",
    "wall_time_s",
    "compile_time_s",
    "build_time_s",
    "platform",
    "versions",
    "kernel_cache",  # "hit" / "built": depends on the state of the kernel cache, not on the results
}
#: name -> the command line that produces it
CASES: dict[str, list[str]] = {
    "check": ["check", "--json"],
    "sfc": ["sfc", "--json"],
    "sfc_nonsect": [
        "sfc",
        "--scenario",
        str(REPO / "tests" / "data" / "sfc_repeated_rule.toml"),
        "--allow-non-sectorial",
        "--json",
    ],
    "model_cicese_2dof": ["model", "--urdf", "cicese_2dof", "--json"],
    "model_ur5_3dof": ["model", "--urdf", "ur5_3dof", "--json"],
    "model_ur5_6dof": ["model", "--urdf", "ur5_6dof", "--json"],
    "model_ur5_6dof_q": [
        "model",
        "--urdf",
        "ur5_6dof",
        "--q",
        *"0.1 0.2 0.3 0.4 0.5 0.6".split(),
        "--json",
    ],
    "bounds": ["bounds", "--json"],
    "simulate": ["simulate", "--json"],
    "simulate_r0": [
        "simulate",
        "--scenario",
        "paper_cicese_r0",
        "--controller",
        "sfc-nn",
        "--json",
    ],
}
#: Intended differences since the files were recorded: (case, path) -> why.
INTENDED = {
    ("sfc", "$.constants.schema"): (
        "issue 12: `sfc --json` no longer rebuilds the constants record by hand; it prints "
        "SpecConstants.to_dict(), the same record as the report's sfc.constants, with its schema"
    ),
    ("sfc_nonsect", "$.constants.schema"): "as for sfc",
    ("check", "$.scenario.sha256"): (
        "issue 12: the comments of sim/paper_cicese.toml name the new module paths (comments only: "
        "scenario.resolved, the parsed content, is compared and unchanged)"
    ),
    ("check", "$.reproducibility.scenario_sha256"): "as for $.scenario.sha256",
}


#: The certificate's record (the report's ``certificate.result``): its numbers come from an SDP
#: (Clarabel) and everything downstream of its P (levels' max dV/dt, the witness). One ulp of
#: solver input moved P by about 1e-8 relative (measured), and flipped a solver status between
#: "infeasible" and "infeasible_inaccurate" (the same class). So under this path numbers are
#: compared at :data:`SDP_REL_TOL` (100 x that move; a different LMI or level set moves them far
#: more) and solver statuses by class (without the "_inaccurate" suffix). Strings other than the
#: LMI attempts' statuses (descriptions, explanations) stay exact.
SDP_PATH = "$.certificate.result"
SDP_REL_TOL = 1e-6


def status_class(status: str) -> str:
    """A solver status without the "_inaccurate" suffix ("optimal_inaccurate" -> "optimal")."""
    return status.removesuffix("_inaccurate")


def _in_sdp(path: str) -> bool:
    return path == SDP_PATH or path.startswith(SDP_PATH + ".")


def normalise(obj: Any) -> Any:
    """Paths of bundled files and of tests/data as location-independent names."""
    from sfc_verify.resources import sim_dir, urdf_dir

    prefixes = {
        str(urdf_dir().resolve()) + "/": "bundled:",
        str(sim_dir().resolve()) + "/": "bundled:",
        str(REPO / "tests" / "data") + "/": "tests/data/",
    }
    if isinstance(obj, dict):
        return {k: normalise(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [normalise(v) for v in obj]
    if isinstance(obj, str):
        for prefix, tag in prefixes.items():
            if obj.startswith(prefix):
                return tag + obj[len(prefix) :]
    return obj


def run(name: str) -> Any:
    """The JSON the command of ``name`` prints now (normalised)."""
    from sfc_verify.cli import main

    buf = io.StringIO()
    with redirect_stdout(buf):
        main(CASES[name])
    return normalise(json.loads(buf.getvalue()))


def sensitive_controllers(doc: Any) -> set[str]:
    """Controllers whose recorded RMS spread under 1e-9 rad initial shifts exceeds round-off."""
    out = set()
    for sim in (doc, doc.get("simulation") if isinstance(doc, dict) else None):
        if not isinstance(sim, dict) or not isinstance(sim.get("controllers"), dict):
            continue
        for name, m in sim["controllers"].items():
            sp = m.get("rms_deg_spread")
            if sp and any(
                hi - lo > 1e-6 * max(1.0, abs(hi))
                for key in ("total", "steady")
                for lo, hi in zip(sp[f"{key}_min"], sp[f"{key}_max"], strict=True)
            ):
                out.add(name)
    return out


def _skip(path: str, chaotic: set[str]) -> bool:
    """Run-derived values of a chaotic closed loop (and what is computed from its run)."""
    for name in chaotic:
        if f".controllers.{name}." in path + ".":
            return True
        if name == "sfc-nn" and (
            ".k_omega_empirical." in path + "."
            or (".delta_condition.rows[" in path and path.endswith(".k_omega_empirical"))
        ):
            return True
    return False


def differences(old: Any, new: Any, path: str = "$", chaotic: set[str] | None = None) -> list[str]:
    """Where ``new`` differs from ``old`` (see the module docstring)."""
    if chaotic is None:
        chaotic = sensitive_controllers(old) | sensitive_controllers(new)
    out: list[str] = []
    if isinstance(old, dict) and isinstance(new, dict):
        for k in list(old) + [k for k in new if k not in old]:
            if k in VOLATILE:
                continue
            if k not in old or k not in new:
                out.append(f"{path}.{k}: only in {'new' if k in new else 'old'}")
            else:
                out += differences(old[k], new[k], f"{path}.{k}", chaotic)
        return out
    if isinstance(old, list) and isinstance(new, list):
        if len(old) != len(new):
            return [f"{path}: {len(old)} items, now {len(new)}"]
        for i, (a, b) in enumerate(zip(old, new, strict=True)):
            out += differences(a, b, f"{path}[{i}]", chaotic)
        return out
    if _skip(path, chaotic):
        return []
    sdp = _in_sdp(path)
    if (
        sdp
        and ".lmi.attempts[" in path
        and path.endswith(".status")
        and isinstance(old, str)
        and isinstance(new, str)
    ):
        return [] if status_class(old) == status_class(new) else [f"{path}: {old!r}, now {new!r}"]
    if isinstance(old, bool) or isinstance(new, bool) or not isinstance(old, (int, float)):
        return [] if old == new else [f"{path}: {old!r}, now {new!r}"]
    if not isinstance(new, (int, float)):
        return [f"{path}: {old!r}, now {new!r}"]
    rel = SDP_REL_TOL if sdp else 1e-9
    if old == new or math.isclose(old, new, rel_tol=rel, abs_tol=1e-300):
        return []
    return [f"{path}: {old!r}, now {new!r}"]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("names", nargs="*", help=f"cases (default: all): {', '.join(CASES)}")
    ap.add_argument("--update", action="store_true", help="rewrite the golden files of NAMES")
    args = ap.parse_args(argv)
    rc = 0
    for name in args.names or list(CASES):
        new = run(name)
        if args.update:
            (GOLDEN / f"{name}.json").write_text(json.dumps(new, indent=1) + "\n")
            print(f"updated {name}")
            continue
        old = json.loads((GOLDEN / f"{name}.json").read_text())
        diffs = [d for d in differences(old, new) if (name, d.split(":")[0]) not in INTENDED]
        print(f"{name}: {len(diffs)} differences", *diffs[:20], sep="\n  ")
        rc |= bool(diffs)
    return rc


if __name__ == "__main__":
    sys.exit(main())
