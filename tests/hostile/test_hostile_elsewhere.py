"""Items of issue 13 fixed by other helpers in their own areas (see /work/coord/OWNERS.md):
regression tests in the spirit of the hostile pass, marked ``xfail(strict=True)`` with the owner
until the fix lands (the lead removes the marks when merging; a fix makes them XPASS, which
strict mode reports as a failure, so a stale mark cannot go unnoticed).

- arms: a URDF element nested 20 000 deep; 5000 massless fixed links (segfault in Pinocchio); a
  disconnected cycle of links; generated chains and cycles.
- bounds: ``--methods sos`` / ``closed_form``; 8-, 12-, 30-joint arms; NaN or inf certified.
- studies: CasADi's JIT files in the working directory (read-only cwd, kill during the JIT);
  Ctrl-C during the JIT.
"""

from __future__ import annotations

import math
import os
import re
import signal
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest
from hostile.hostile_support import (
    Run,
    assert_one_line_error,
    bundled_urdf_text,
    cli_command,
    cli_env,
    fixed_joint,
    inertial,
    revolute_joint,
    run_cli,
    run_subprocess,
    serial_arm,
    with_extra,
)

#: Words of a message that states a limit ("at most 7 joints", "exceed the largest arm accepted
#: (1000 links)", "; limit: ...").
STATED_LIMIT = ("limit", "largest", "at most", "exceed")


def _as_run(proc: subprocess.CompletedProcess) -> Run:
    return Run(proc.returncode, proc.stdout, proc.stderr)


def _clean_outcome(proc: subprocess.CompletedProcess, *fragments: str) -> None:
    """Accepted (exit 0), or refused with one line and exit 2; never a crash or a traceback."""
    assert proc.returncode >= 0, f"killed by signal {-proc.returncode}: {proc.stderr[-500:]}"
    if proc.returncode != 0:
        assert_one_line_error(_as_run(proc), *fragments)


# -- arms: URDF intake
# ---------------------------------------------------------------------------------
@pytest.mark.parametrize("depth", [2000, 20_000])
def test_an_unknown_element_nested_deep(tmp_path, depth):
    urdf = tmp_path / "deep.urdf"
    urdf.write_text(with_extra(bundled_urdf_text(), "<foo>" * depth + "</foo>" * depth))
    proc = run_subprocess("model", "--urdf", urdf, cwd=tmp_path, timeout=120)
    assert_one_line_error(_as_run(proc), str(urdf))


def _fixed_chain(n: int) -> str:
    chain = "".join(
        f'<link name="f{i}"/>' + fixed_joint(f"fj{i}", "link2" if i == 0 else f"f{i - 1}", f"f{i}")
        for i in range(n)
    )
    return with_extra(bundled_urdf_text(), chain)


@pytest.mark.parametrize("n", [5000, 20_000])
def test_a_long_chain_of_massless_fixed_links_is_refused_by_a_stated_limit(tmp_path, n):
    urdf = tmp_path / "chain.urdf"
    urdf.write_text(_fixed_chain(n))
    proc = run_subprocess("model", "--urdf", urdf, cwd=tmp_path, timeout=120)
    assert proc.returncode >= 0, f"crashed with signal {-proc.returncode} (issue 13: exit 139)"
    line = assert_one_line_error(_as_run(proc), str(urdf))
    assert any(w in line for w in STATED_LIMIT), line


@pytest.mark.parametrize("n", [10, 100])
def test_a_short_chain_of_fixed_links_is_a_legal_arm(tmp_path, n):
    urdf = tmp_path / "chain.urdf"
    urdf.write_text(_fixed_chain(n))
    proc = run_subprocess("model", "--urdf", urdf, cwd=tmp_path, timeout=120)
    assert proc.returncode == 0, proc.stderr


def _cycle(kind: str) -> str:
    if kind == "pair":  # c1 <-> c2, not connected to the arm (issue 13)
        links = ["c1", "c2"]
        joints = [("c1", "c2"), ("c2", "c1")]
    elif kind == "triangle":
        links = ["c1", "c2", "c3"]
        joints = [("c1", "c2"), ("c2", "c3"), ("c3", "c1")]
    elif kind == "self":
        links = ["c1"]
        joints = [("c1", "c1")]
    else:
        raise AssertionError(kind)
    xml = "".join(f'<link name="{name}">{inertial(5.0, 0.1)}</link>' for name in links)
    xml += "".join(revolute_joint(f"cj{i}", p, c) for i, (p, c) in enumerate(joints))
    return with_extra(bundled_urdf_text(), xml)


@pytest.mark.parametrize("kind", ["pair", "triangle", "self"])
def test_a_disconnected_cycle_of_links_is_refused(tmp_path, kind):
    urdf = tmp_path / "cycle.urdf"
    urdf.write_text(_cycle(kind))
    proc = run_subprocess("model", "--urdf", urdf, cwd=tmp_path, timeout=120)
    assert proc.returncode >= 0
    assert_one_line_error(_as_run(proc), str(urdf), "c1")


def test_a_disconnected_link_is_refused(tmp_path):
    """A second root (a 5 kg link attached to nothing) is refused (QA pass)."""
    urdf = tmp_path / "island.urdf"
    urdf.write_text(with_extra(bundled_urdf_text(), f'<link name="island">{inertial(5.0)}</link>'))
    proc = run_subprocess("model", "--urdf", urdf, cwd=tmp_path, timeout=120)
    assert_one_line_error(_as_run(proc), "island", "root")


# -- bounds
# ---------------------------------------------------------------------------------
@pytest.mark.parametrize("methods", ["sos", "closed_form", "sos,closed_form"])
def test_bounds_with_a_restricted_method_list(methods):
    run = run_cli(["bounds", "--methods", methods])
    assert run.rc in (0, 2) and "Traceback" not in run.err
    if run.rc == 2:
        assert_one_line_error(run, "--methods")


@pytest.mark.slow
@pytest.mark.parametrize("n", [8, 30])
def test_bounds_on_a_large_arm_stops_cleanly(tmp_path, n):
    """Issue 13: 8 and 12 joints gave nothing in 200 s, 30 joints a MemoryError after 120 s. A
    stated largest arm (exit 2 naming the limit) or results within the budget (2 s per constant
    and method); at most a minute either way."""
    urdf = tmp_path / f"arm{n}.urdf"
    urdf.write_text(serial_arm(n))
    start = time.monotonic()
    proc = run_subprocess("bounds", "--urdf", urdf, "--budget", "2", cwd=tmp_path, timeout=60)
    assert time.monotonic() - start < 55
    _clean_outcome(proc)
    if proc.returncode == 2:
        assert any(w in proc.stderr for w in STATED_LIMIT), proc.stderr


def _robot_and_trajectory(**changes):
    from sfc_verify.resources import urdf_dir
    from sfc_verify.robot.model import RobotModel
    from sfc_verify.trajectory import PaperTrajectory

    robot = RobotModel.from_urdf(urdf_dir() / "cicese_2dof.urdf")
    base = {
        "a": np.radians([90.0, 90.0]),
        "b": np.radians([45.0, 60.0]),
        "c": np.radians([10.0, 125.0]),
        "d": np.array([2.0, 1.8]),
        "w": np.array([15.0, 3.5]),
    }
    for k, v in changes.items():
        base[k] = np.array(v, dtype=float)
    return robot, PaperTrajectory(**base)


@pytest.mark.slow
@pytest.mark.parametrize(
    "change",
    [
        {"c": [1e300, 2.18]},
        {"w": [1e200, 3.5]},  # was an OverflowError (w**2 in float arithmetic)
    ],
)
def test_nothing_non_finite_is_certified(change):
    """Issue 13: trajectory.c = [1e300, 125] gave k_h2 "nan" certified (the scenario loader now
    refuses such magnitudes; the bounds themselves must stay sound through the Python API)."""
    from sfc_verify.bounds.robot_constants import robot_constants

    robot, traj = _robot_and_trajectory(**change)
    rc = robot_constants(robot, traj, budget_s=2.0)
    bad = []
    for name, variants in rc.results.items():
        for variant, r in variants.items():
            if not r.certified:
                continue
            ends = [r.lower, r.value, r.upper]
            finite = all(x is not None and math.isfinite(x) for x in ends)
            if not (finite and r.lower <= r.value <= r.upper):
                bad.append(f"{name} ({variant}): {ends}")
    assert bad == [], "certified but not finite and ordered: " + "; ".join(bad)


# -- studies: the JIT
# ---------------------------------------------------------------------------------
SIMULATE = ["simulate", "--controller", "pd-ff"]


@pytest.mark.parametrize("key", ["iterations"])
def test_pretraining_work_is_bounded(tmp_path, monkeypatch, key):
    """A resource bomb the QA pass did not cover: ``[controllers.sfc_nn.pretrain].iterations`` has
    no upper bound (samples, hidden neurons and steps have one): 10^12 Levenberg-Marquardt
    iterations are accepted, and the pre-training then ends in an OverflowError inside SciPy's
    MINPACK (a C int); 10^9 would run for days."""
    from hostile.hostile_support import bundled_scenario_text, forbid_computation, write_scenario

    forbid_computation(monkeypatch)
    text = re.sub(rf"(?m)^{key} = \S+", f"{key} = {10**12}", bundled_scenario_text(), count=1)
    run = run_cli(["simulate", "--scenario", write_scenario(tmp_path, text)])
    assert_one_line_error(run, key)


def test_simulate_in_a_read_only_working_directory():
    """/proc cannot be written even by root: CasADi's jit_tmp*.c went there."""
    proc = run_subprocess(*SIMULATE, cwd=Path("/proc"), timeout=300)
    assert proc.returncode == 0, proc.stderr[-800:]


def _wait_for(predicate, timeout: float) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if predicate():
            return True
        time.sleep(0.01)
    return False


def _compiler_running(pid: int) -> bool:
    """A C compiler among the descendants of ``pid``."""
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
        except OSError:
            continue
        comm = stat[stat.index("(") + 1 : stat.rindex(")")]
        ppid = int(stat[stat.rindex(")") + 2 :].split()[1])
        if comm in ("gcc", "cc", "cc1", "clang", "as", "ld", "collect2", "sh") and _descends(
            ppid, pid
        ):
            return True
    return False


def _descends(child: int, ancestor: int) -> bool:
    for _ in range(20):
        if child == ancestor:
            return True
        if child <= 1:
            return False
        try:
            stat = Path(f"/proc/{child}/stat").read_text()
        except OSError:
            return False
        child = int(stat[stat.rindex(")") + 2 :].split()[1])
    return False


@pytest.mark.slow
@pytest.mark.parametrize("sig", ["SIGKILL", "SIGINT"])
def test_a_signal_during_the_jit_leaves_nothing_behind(tmp_path, sig):
    """Issue 13: a kill during the compilation left jit_tmp*.c in the working directory; Ctrl-C
    printed CasADi's "Compilation failed" and exited 1 (must be 130, "interrupted")."""
    cwd, cache = tmp_path / "cwd", tmp_path / "cache"
    cwd.mkdir()
    proc = subprocess.Popen(  # a fresh kernel cache: the kernel is compiled
        cli_command(*SIMULATE),
        cwd=cwd,
        env=cli_env(SFC_VERIFY_CACHE_DIR=str(cache)),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    try:
        if not _wait_for(lambda: _compiler_running(proc.pid), 120):
            proc.kill()
            pytest.skip("no compiler ran (no C compiler, or the kernel came from a cache)")
        os.killpg(proc.pid, getattr(signal, sig))
        _out, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    assert sorted(p.name for p in cwd.iterdir()) == []  # no jit_tmp*.c, no .so
    left = sorted(str(p.relative_to(cache)) for p in cache.rglob("*") if p.is_file())
    half_built = [p for p in left if p.endswith((".c", ".o"))]
    if sig == "SIGINT":  # cleaned up before exiting
        assert half_built == [], left
    else:  # a hard kill leaves its build folder in the cache's tmp/ (removed there after a day)
        assert all(p.startswith("tmp/build-") for p in half_built), left
    if sig == "SIGINT":
        assert proc.returncode == 130, err[-800:]
        assert err.strip().splitlines()[-1] == "sfc-verify: interrupted"
        assert "Compilation failed" not in err
