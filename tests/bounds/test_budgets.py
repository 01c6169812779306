"""Issue 10: results bounded by work, not by the clock (same enclosures under load and with another
non-binding wall-clock budget); Dask runs identical to serial ones; nothing non-finite certified."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest

from sfc_verify.bounds import robot_constants
from sfc_verify.bounds.result import make_result
from sfc_verify.resources import resolve_urdf
from sfc_verify.robot.model import RobotModel
from sfc_verify.trajectory import paper_trajectory

BOXES = 800


@pytest.fixture(scope="module")
def ur5_3():
    return RobotModel.from_urdf(resolve_urdf("ur5_3dof"))


def _strip(d):
    """The JSON record without its timing fields."""
    if isinstance(d, dict):
        return {k: _strip(v) for k, v in d.items() if k != "seconds"}
    if isinstance(d, list):
        return [_strip(v) for v in d]
    return d


def _under_load(fn):
    """fn() while two other processes keep both cores of this machine busy (machine load: the
    search gets a share of the CPU, every timing inside fn grows). Processes, not threads: a
    competing thread would also hold the interpreter lock for whole switch intervals each time the
    search releases it, which measures the lock's convoy rather than load."""
    hogs = [
        subprocess.Popen([sys.executable, "-c", "while True: pass"])
        for _ in range(os.cpu_count() or 2)
    ]
    try:
        return fn()
    finally:
        for h in hogs:
            h.kill()
        for h in hogs:
            h.wait()


@pytest.mark.parametrize("name", ["lambda_min_M", "k_M", "k_C1"])
def test_a_search_gives_the_same_enclosure_under_load(ur5_3, name):
    """The work budget binds (the requested gap is out of reach), the clock does not."""
    from sfc_verify.bounds.engine.search import Work
    from sfc_verify.bounds.methods.eigen_method import eigen_constant
    from sfc_verify.bounds.poly.lift import RobotPolys
    from sfc_verify.bounds.poly.trigpoly import pruning

    with pruning(1e-14):
        P = RobotPolys.from_tree(ur5_3.tree)
    idle = eigen_constant(P, name, 1e-6, Work(max_boxes=1500, deadline=None))
    loaded = _under_load(lambda: eigen_constant(P, name, 1e-6, Work(max_boxes=1500)))
    assert "work budget" in idle.note
    assert _strip(idle.to_dict()) == _strip(loaded.to_dict())


@pytest.mark.slow
def test_same_json_under_load_and_with_another_nonbinding_wall_clock_budget(ur5_3):
    traj = paper_trajectory(3)
    a = robot_constants(ur5_3, traj, rel_tol=0.01, max_boxes=BOXES, budget_s=600.0)
    b = _under_load(
        lambda: robot_constants(ur5_3, traj, rel_tol=0.01, max_boxes=BOXES, budget_s=1200.0)
    )
    assert json.dumps(_strip(a.to_dict())) == json.dumps(_strip(b.to_dict()))
    assert any("budget" in r.note for v in a.results.values() for r in v.values())


def test_a_binding_wall_clock_budget_says_so(ur5_3):
    rc = robot_constants(ur5_3, None, rel_tol=1e-6, max_boxes=10_000_000, budget_s=0.01)
    notes = [r.note for v in rc.results.values() for r in v.values()]
    assert any("budget_s" in n or "wall clock" in n for n in notes)


@pytest.mark.slow
def test_dask_workers_give_the_serial_result(ur5_3):
    from distributed import get_task_stream

    from sfc_verify.bounds.robot_constants import CLUSTER_ORDER
    from sfc_verify.parallel import dask_client

    traj = paper_trajectory(3)
    serial = robot_constants(ur5_3, traj, rel_tol=0.01, max_boxes=BOXES)
    lines: list[str] = []
    with dask_client(2, None) as client:
        assert client is not None
        with get_task_stream(client) as stream:
            par = robot_constants(
                ur5_3, traj, rel_tol=0.01, max_boxes=BOXES, client=client, progress=lines.append
            )
    assert json.dumps(_strip(serial.to_dict())) == json.dumps(_strip(par.to_dict()))
    # one task per robot constant, run on both workers, their progress forwarded to the client
    ran = {t["key"].split("-")[2]: t["worker"] for t in stream.data if "sfc-verify-" in t["key"]}
    assert set(ran) == set(CLUSTER_ORDER)
    assert len(set(ran.values())) == 2
    assert any(ln.startswith("k_C2 (interval): round") for ln in lines)
    assert any(ln.startswith("k_C2: bounding") for ln in lines)


def test_progress_names_constant_method_and_gap(ur5_3):
    lines: list[str] = []
    robot_constants(ur5_3, None, rel_tol=0.01, max_boxes=2000, progress=lines.append)
    assert any(ln.startswith("lambda_min_M") and "gap" in ln for ln in lines)
    assert any("(interval): round" in ln for ln in lines)


@pytest.mark.parametrize(
    "lower, upper, sense",
    [
        (1.0, math.inf, "max"),
        (math.nan, 2.0, "max"),
        (2.0, 1.0, "max"),
        (-math.inf, 1.0, "min"),
        (None, math.nan, "max"),
    ],
)
def test_a_nonfinite_or_unordered_enclosure_is_never_certified(lower, upper, sense):
    r = make_result(sense, lower, upper, "N m", "interval", True, 0.0, "x")
    assert not r.certified and "not certified" in r.note


def test_huge_trajectory_amplitude_leaves_everything_derived_uncertified():
    """Issue 13: trajectory.c = [1e300, 125] gave k_h2 "nan" with certified: true."""
    robot = RobotModel.from_urdf(resolve_urdf("cicese_2dof"))
    traj = paper_trajectory(2)
    traj = replace(traj, c=np.array([1e300, float(traj.c[1])]))
    rc = robot_constants(robot, traj, rel_tol=1e-2)
    for name, variants in rc.results.items():
        for v, r in variants.items():
            if r.certified:
                assert math.isfinite(r.value), (name, v, r)
                assert r.lower is not None and r.upper is not None and r.lower <= r.upper
    for name in ("k_h1", "k_h2"):
        for v in ("book", "tight"):
            r = rc.get(name, v)
            assert not r.certified, (name, v, r)
            assert "not certified" in r.note or "uncertified" in r.note


def test_the_constants_are_computed_on_one_blas_thread(ur5_3, monkeypatch):
    """As in every Dask task (see _constant_task): a multi-threaded BLAS would change the SDP
    solvers' iterates, hence a certificate's last bits, with the worker count."""
    import importlib

    from threadpoolctl import threadpool_info

    rcm = importlib.import_module("sfc_verify.bounds.robot_constants")  # (the package's
    # robot_constants attribute is the function)

    seen: list[int] = []
    inner = rcm._robot_constant

    def spy(*args, **kwargs):
        seen.extend(i["num_threads"] for i in threadpool_info())
        return inner(*args, **kwargs)

    monkeypatch.setattr(rcm, "_robot_constant", spy)
    rcm.robot_constants(ur5_3, None, rel_tol=0.05, max_boxes=200)
    assert seen and set(seen) == {1}
