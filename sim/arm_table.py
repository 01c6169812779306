"""The validation table of issue 20: for each arm, `init` -> `check` -> `simulate --controller all`.

Run from the repository root with the test extra installed (example-robot-data's URDFs):

    python sim/arm_table.py --out /tmp/arms --max-boxes 2000 ur5 kinova panda
    python sim/arm_table.py --out /tmp/arms --list            # the arm ids (tests/robot_corpus.py)

Each arm gets its scenario (``ID.toml``), the check record (``ID.check.json``), the simulation
record (``ID.simulate.json``), their stderr, and one JSON line on stdout (and in ``table.jsonl``):
the SFC+ANN and PD+FF verdicts, the check's seconds and per controller the simulation status and
the largest steady-window RMS over the joints (deg). ``--markdown`` prints the table of every line
in ``table.jsonl`` at the end. ``--constants-from DIR`` designs with `init --constants
DIR/ID.check.json` (the certified constants of an earlier check of the same arm). The checks run
serially (``--workers 1``) so that their enclosures depend on the box budget only. Nothing here
is part of the package: it calls the installed ``sfc-verify`` as a user would.
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from tests.robot_corpus import ARMS  # noqa: E402


def _run(cmd: list[str], out: Path, err: Path) -> int:
    r = subprocess.run(cmd, capture_output=True, text=True)
    out.write_text(r.stdout)
    err.write_text(r.stderr)
    return r.returncode


def one_arm(exe: str, arm, out: Path, boxes: int, simulate: bool, cfrom: Path | None) -> dict:
    """init, check and (optionally) simulate one arm; the summary line."""
    args = [x for k, v in arm.lock.items() for x in ("--lock", f"{k}={v}")]
    args += ["--tip", arm.tip] if arm.tip else []
    if cfrom is not None:
        args += ["--constants", str(cfrom / f"{arm.id}.check.json")]
    toml = out / f"{arm.id}.toml"
    line: dict = {"arm": arm.id, "dof": arm.dof, "constants_from": str(cfrom) if cfrom else None}
    init = [exe, "init", "--urdf", str(arm.path), *args, "--out", str(toml), "--force"]
    if _run(init, out / f"{arm.id}.init.out", out / f"{arm.id}.init.err"):
        return dict(line, error="init failed (see ID.init.err)")
    if boxes > 0:
        t0 = time.perf_counter()
        check = [exe, "check", "--scenario", str(toml), "--json", "--workers", "1"]
        rc = _run(
            check + ["--max-boxes", str(boxes)],
            out / f"{arm.id}.check.json",
            out / f"{arm.id}.check.err",
        )
        line["check_s"] = round(time.perf_counter() - t0, 1)
        try:
            rec = json.loads((out / f"{arm.id}.check.json").read_text())
        except json.JSONDecodeError:
            return dict(line, error=f"check exited {rc} without a record (see ID.check.err)")
        line["max_boxes"] = boxes
        line["sfc_ann"] = {k: rec["verdict"][k] for k in ("status", "reason")}
        line["pd_ff"] = {k: rec["baseline"]["verdict"][k] for k in ("status", "reason")}
        tight = rec["conditions"]["tight"]
        line["sfc_ann"]["tight_failing"] = [c["id"] for c in tight if c["status"] != "holds"]
        gs = rec["baseline"]["gamma_set"]["intervals"]
        line["pd_ff"]["gamma_set"] = gs
    if simulate:
        sim = [exe, "simulate", "--scenario", str(toml), "--controller", "all", "--json"]
        rc = _run(sim, out / f"{arm.id}.simulate.json", out / f"{arm.id}.simulate.err")
        try:
            rec = json.loads((out / f"{arm.id}.simulate.json").read_text())
        except json.JSONDecodeError:
            return dict(line, error=f"simulate exited {rc} without a record")
        line["simulate"] = {
            name: {"status": m["status"], "steady_rms_max_deg": max(m["rms_deg"]["steady"])}
            for name, m in rec["controllers"].items()
        }
    return line


def markdown(lines: list[dict]) -> str:
    """The table: arm, PD+FF and SFC+ANN verdicts, the steady RMS of each controller."""
    names = ["pd-ff", "sfc-ff", "sfc-nn"]
    rows = [
        "| arm (joints) | design | PD+FF verdict | SFC+ANN verdict | "
        + " | ".join(f"{n} steady RMS, deg" for n in names)
        + " |",
        "|---|---|---|---|" + "---|" * len(names),
    ]
    for x in lines:
        if "error" in x:
            rows.append(f"| {x['arm']} ({x['dof']}) | | {x['error']} | | " + "| " * len(names))
            continue
        design = "certified constants" if x.get("constants_from") else "init default"
        pd = x.get("pd_ff")
        pdv = "not run"
        if pd:
            pdv = pd["status"]
            if pd["gamma_set"]:
                lo, hi = pd["gamma_set"][0]
                pdv += f", γ ∈ ({lo:.3g}, {hi:.3g}) 1/s"
        sf = x.get("sfc_ann")
        sfv = "not run" if not sf else f"{sf['status']} (tight: {', '.join(sf['tight_failing'])})"
        sims = x.get("simulate", {})
        cells = []
        for n in names:
            m = sims.get(n)
            if m is None:
                cells.append("not run")
            else:
                s = f"{m['steady_rms_max_deg']:.2g}"
                cells.append(s if m["status"] == "converged" else f"{s} ({m['status']})")
        rows.append(
            f"| {x['arm']} ({x['dof']}) | {design} | {pdv} | {sfv} | " + " | ".join(cells) + " |"
        )
    return "\n".join(rows)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("arms", nargs="*", help="arm ids of tests/robot_corpus.py (default: --list)")
    p.add_argument("--out", type=Path, required=True, help="folder for the records")
    p.add_argument("--max-boxes", type=int, default=2000, help="check's budget (0: no check)")
    p.add_argument("--no-simulate", action="store_true", help="skip the simulations")
    p.add_argument("--constants-from", type=Path, help="design on DIR/ID.check.json")
    p.add_argument("--markdown", action="store_true", help="print the table at the end")
    p.add_argument("--list", action="store_true", help="print the arm ids and exit")
    a = p.parse_args(argv)
    by_id = {x.id: x for x in ARMS}
    if a.list or not a.arms:
        print("\n".join(f"{x.id} ({x.dof} joints)" for x in ARMS))
        return 0
    unknown = [i for i in a.arms if i not in by_id]
    if unknown:
        print(f"arm_table: unknown arm id(s) {unknown}; see --list", file=sys.stderr)
        return 2
    exe = shutil.which("sfc-verify")
    if exe is None:
        print("arm_table: sfc-verify is not on PATH (pip install -e '.[test]')", file=sys.stderr)
        return 2
    a.out.mkdir(parents=True, exist_ok=True)
    table = a.out / "table.jsonl"
    for i in a.arms:
        print(f"arm_table: {i} ...", file=sys.stderr, flush=True)
        line = one_arm(exe, by_id[i], a.out, a.max_boxes, not a.no_simulate, a.constants_from)
        print(json.dumps(line), flush=True)
        with table.open("a") as f:
            f.write(json.dumps(line) + "\n")
    if a.markdown:
        print(markdown([json.loads(x) for x in table.read_text().splitlines() if x.strip()]))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
