"""Cold and warm wall time of ``sfc-verify simulate`` against ``sfc-verify model`` (issue 11).

Run: PYTHONPATH=. python benchmarks/bench_warm.py [--repeats K]

Every command is a fresh process (what a user waits for). The cache goes to a temporary folder:
  * cold: ``simulate --controller all`` and ``simulate --controller sfc-ff`` with an empty cache
    (compilation and NN pre-training included);
  * warm: ``simulate --controller all`` again, alternating K times with ``model`` (the baseline,
    measured in the same loop so that both see the same machine load).
Prints the times, the best and the median of each, and the ratios warm / model (target <= 3).
Asserts nothing (speed is not a unit test).
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


CPU: dict[str, list[float]] = {"model": [], "simulate": []}


def timed(args: list[str], env: dict[str, str], cwd: str) -> float:
    """Wall time of one command (its CPU time, user + system, goes to CPU[args[0]])."""
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(
        [sys.executable, "-m", "sfc_verify", *args],
        env=env,
        cwd=cwd,
        check=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    wall = time.perf_counter() - t0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    CPU.setdefault(args[0], []).append(r1.ru_utime - r0.ru_utime + r1.ru_stime - r0.ru_stime)
    return wall


def main(repeats: int) -> None:
    print(f"machine: {os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f} before")
    with tempfile.TemporaryDirectory() as tmp:
        env = {**os.environ, "PYTHONPATH": str(ROOT), "SFC_VERIFY_CACHE_DIR": f"{tmp}/cache"}
        cold_ff = timed(
            ["simulate", "--controller", "sfc-ff"],
            {**env, "SFC_VERIFY_CACHE_DIR": f"{tmp}/c2"},
            tmp,
        )
        cold_all = timed(["simulate"], env, tmp)
        print(f"cold simulate --controller sfc-ff: {cold_ff:.2f} s")
        print(
            f"cold simulate --controller all:    {cold_all:.2f} s (compiles 3 kernels, pre-trains)"
        )
        warm, model = [], []
        for _ in range(repeats):
            model.append(timed(["model"], env, tmp))
            warm.append(timed(["simulate"], env, tmp))
        left = sorted(os.listdir(tmp))
    print("model:        " + ", ".join(f"{x:.2f}" for x in model) + " s")
    print("warm simulate:" + ", ".join(f"{x:.2f}" for x in warm) + " s")
    bm, bw = min(model), min(warm)
    mm, mw = statistics.median(model), statistics.median(warm)
    print(f"best:   model {bm:.2f} s, warm simulate {bw:.2f} s, ratio {bw / bm:.2f} (target <= 3)")
    print(f"median: model {mm:.2f} s, warm simulate {mw:.2f} s, ratio {mw / mm:.2f}")
    cm, cs = CPU["model"], CPU["simulate"][2:]  # the warm simulate runs
    print(
        f"CPU time (user + system, less sensitive to the load): model best {min(cm):.2f} s, warm "
        f"simulate best {min(cs):.2f} s, ratio {min(cs) / min(cm):.2f} (the runs use up to "
        f"{os.cpu_count()} threads, so CPU time can exceed wall time)"
    )
    print(f"cold / warm (all): {cold_all / bw:.1f}x")
    print(f"working directory after the runs holds: {left} (cache dirs only)")
    print(f"load average after: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    main(ap.parse_args().repeats)
