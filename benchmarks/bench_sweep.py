"""Throughput of ``sfc-verify sweep`` (issue 11): a 64-sample SFC+FF Monte Carlo (every body's mass
+-20 %) on 1 and 2 local workers, and optionally on an existing cluster, against one cold
``simulate --controller sfc-ff`` (compilation included), all measured in this run.

Run: PYTHONPATH=. python benchmarks/bench_sweep.py [--samples 64] [--scheduler tcp://HOST:8786]
(for a cluster started by hand: ``dask scheduler`` and ``dask worker tcp://HOST:8786 --nworkers 2
--nthreads 1`` in two other terminals).

Every command is a fresh process; the cache is a temporary folder. "cold" sweeps start with an empty
cache (the first worker compiles the kernel, the other waits for it); "warm" ones find it. Prints
wall times, runs/s (distinct runs over the study's own wall time, from sweep.json, and over the
process's wall time), and the ratio of the 2-worker sweep to the cold simulate (target <= 4).
Asserts nothing.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
STUDY = """schema = "sfc-verify/study/1"
kind = "monte_carlo"
samples = {samples}
seed = 1
controllers = ["sfc-ff"]
[parameters]
"plant.mass_scale" = {{uniform = [0.8, 1.2]}}
"""


def timed(args: list[str], env: dict[str, str], cwd: str) -> float:
    t0 = time.perf_counter()
    subprocess.run(
        [sys.executable, "-m", "sfc_verify", *args],
        env=env,
        cwd=cwd,
        check=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    return time.perf_counter() - t0


def sweep(tmp: str, env: dict[str, str], where: list[str], tag: str) -> tuple[float, dict]:
    t0 = time.perf_counter()
    res = subprocess.run(
        [
            sys.executable,
            "-m",
            "sfc_verify",
            "sweep",
            "--study",
            f"{tmp}/study.toml",
            *where,
            "--json",
            "--no-progress",
        ],
        env=env,
        cwd=tmp,
        check=True,
        capture_output=True,
        text=True,
    )
    return time.perf_counter() - t0, json.loads(res.stdout)


def main(samples: int, scheduler: str | None) -> None:
    print(f"machine: {os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f} before")
    with tempfile.TemporaryDirectory() as tmp:
        Path(tmp, "study.toml").write_text(STUDY.format(samples=samples))
        base = {**os.environ, "PYTHONPATH": str(ROOT)}
        cold_env = {**base, "SFC_VERIFY_CACHE_DIR": f"{tmp}/cache-simulate"}
        cold = timed(["simulate", "--controller", "sfc-ff"], cold_env, tmp)
        print(f"cold simulate --controller sfc-ff: {cold:.2f} s (baseline)")
        rows = []
        env_cold2 = {**base, "SFC_VERIFY_CACHE_DIR": f"{tmp}/cache-cold2"}
        rows.append(("2 workers, cold cache", *sweep(tmp, env_cold2, ["--workers", "2"], "c2")))
        env = {**base, "SFC_VERIFY_CACHE_DIR": f"{tmp}/cache"}
        sweep(tmp, env, ["--workers", "1"], "warmup")  # fills the cache
        rows.append(("1 worker (in-process), warm", *sweep(tmp, env, ["--workers", "1"], "w1")))
        rows.append(("2 workers, warm", *sweep(tmp, env, ["--workers", "2"], "w2")))
        if scheduler:
            rows.append(
                (f"cluster {scheduler}", *sweep(tmp, env, ["--scheduler", scheduler], "sch"))
            )
    print(f"{samples}-sample SFC+FF Monte Carlo:")
    for name, wall, rec in rows:
        ex = rec["execution"]
        runs = sum(rec["distinct_runs"].values())
        print(
            f"  {name:<34} process {wall:6.2f} s ({runs / wall:5.2f} runs/s), study "
            f"{ex['wall_time_s']:6.2f} s ({ex['distinct_runs_per_s']:5.2f} runs/s), "
            f"{ex['where']}; ratio to cold simulate {wall / cold:.2f}"
        )
    two = [r for r in rows if r[0].startswith("2 workers")]
    print(
        "target: 2-worker sweep <= 4x one cold simulate --controller sfc-ff: "
        + ", ".join(f"{n}: {w / cold:.2f}x" for n, w, _ in two)
    )
    print(f"load average after: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=64)
    ap.add_argument("--scheduler", default=None)
    a = ap.parse_args()
    main(a.samples, a.scheduler)
