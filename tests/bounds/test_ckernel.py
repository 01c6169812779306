"""The compiled interval kernel (sfc_verify.bounds.poly.ckernel) against the NumPy evaluator of
PolyFamily, box by box, on several arms and both bases; its cache and its fallback.

The compiled enclosure must contain the NumPy one and lie within 1e-12 (relative to the
polynomial's coefficient sum) of it: the kernel performs the same IEEE operations in the same
order, so in fact they agree bit for bit here. Arb evaluations at points of the boxes must lie
inside the compiled enclosures (an independent check of soundness)."""

from __future__ import annotations

import numpy as np
import pytest
from robot_corpus import BY_ID

from sfc_verify.bounds.engine.eig2 import EigenMaxObjective
from sfc_verify.bounds.poly import ckernel
from sfc_verify.bounds.poly.lift import RobotPolys
from sfc_verify.bounds.poly.polyfam import COMPILED_MIN_NODES, PolyFamily
from sfc_verify.bounds.poly.trigpoly import TrigPoly, cs_point, down, up
from sfc_verify.resources import resolve_urdf
from sfc_verify.robot.model import RobotModel

pytestmark = pytest.mark.skipif(ckernel.library() is None, reason="no compiled kernel here")

ARMS = ["cicese_2dof", "ur5_3dof", "ur5_6dof", "panda", "xarm7"]


def load(name: str) -> RobotModel:
    if name in BY_ID:
        a = BY_ID[name]
        try:
            return RobotModel.from_urdf(a.path, a.lock or None, a.tip)
        except Exception:  # noqa: BLE001 - example-robot-data missing
            pytest.skip("example-robot-data is not installed")
    return RobotModel.from_urdf(resolve_urdf(name))


@pytest.fixture(scope="module", params=ARMS)
def family(request):
    """The second-order eigenvalue family of lambda_max{M} (M, dM, d2M: the largest one the
    searches evaluate) and the entries it was built from."""
    robot = load(request.param)
    P = RobotPolys.from_tree_rounded(robot.tree, 1e-14)
    e = EigenMaxObjective(P.M, {v: (-np.pi, np.pi) for v in range(robot.n)})
    return request.param, e.fam, [P.M[i][j] for i, j in e.pairs], e.variables


def _boxes(d: int, N: int, width: float, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    c = rng.uniform(-3.5, 3.5, (N, d))
    w = rng.uniform(0.0, width, (N, d))
    return c - w, c + w


def _agree(fam: PolyFamily, a: tuple[np.ndarray, np.ndarray], b: tuple[np.ndarray, np.ndarray]):
    """b (compiled) contains a (NumPy) and is within 1e-12 of it, per polynomial and box."""
    (al, ah), (bl, bh) = a, b
    assert np.all(bl <= al) and np.all(bh >= ah)
    tol = 1e-12 * (fam.abs_sum[:, None] + 1.0)
    assert np.all(al - bl <= tol) and np.all(bh - ah <= tol)


def test_interval_enclosures_agree_box_by_box(family):
    name, fam, _, var = family
    assert fam.compiled == (fam.nnodes >= COMPILED_MIN_NODES)  # the default path of the searches
    if name in ("ur5_6dof", "panda", "xarm7"):
        assert fam.compiled
    for width, N in ((1e-3, 37), (0.1, 64), (1.0, 29), (4.0, 8)):  # N not a multiple of 8 too
        lo, hi = _boxes(len(var), N, width)
        _agree(fam, fam.eval(lo, hi, compiled=False), fam.eval(lo, hi, compiled=True))


def test_point_enclosures_agree(family):
    name, fam, _, var = family
    x = _boxes(len(var), 45, 0.0, seed=3)[0]
    _agree(fam, fam.eval_points(x, compiled=False), fam.eval_points(x, compiled=True))


def test_compiled_enclosures_contain_arb_values(family):
    """Ball-arithmetic values of the entries at points of each box (corners and the centre) lie
    in the compiled enclosure."""
    name, fam, entries, var = family
    lo, hi = _boxes(len(var), 6, 0.2, seed=5)
    bl, bh = fam.eval(lo, hi, compiled=True)
    rng = np.random.default_rng(7)
    for b in range(lo.shape[0]):
        for t in (0.0, 0.5, 1.0, rng.uniform(), rng.uniform()):
            x = lo[b] + t * (hi[b] - lo[b])
            cs = cs_point({v: float(x[k]) for k, v in enumerate(var)})
            for e, p in enumerate(entries):
                # the stored polynomial's value (a ball of radius ~1e-16) meets the enclosure
                val = TrigPoly(p.terms).eval_arb({v: cs[v] for v in p.variables()})
                assert bl[e, b] <= up(val) and down(val) <= bh[e, b], (name, e, b)


def test_fourier_basis_agrees():
    robot = load("ur5_3dof")
    P = RobotPolys.from_tree_rounded(robot.tree, 1e-14)
    polys = [P.c[i][j][k] for i in range(3) for j in range(3) for k in range(3)]
    fam = PolyFamily(polys, [0, 1, 2], basis="fourier")
    lo, hi = _boxes(3, 50, 0.3, seed=2)
    _agree(fam, fam.eval(lo, hi, compiled=False), fam.eval(lo, hi, compiled=True))


def test_kernel_cache_reuses_and_rebuilds(tmp_path, capsys):
    compiler = ckernel.c_compiler()
    assert compiler is not None
    ckernel._build(tmp_path, compiler)
    (so,) = (tmp_path / "bounds-kernels").glob("*.so")
    stamp = so.stat().st_mtime_ns
    ckernel._build(tmp_path, compiler)  # cached: not rebuilt
    assert so.stat().st_mtime_ns == stamp
    so.unlink()  # (a new file: the loaded one stays mapped)
    so.write_bytes(b"not a shared object")
    lib = ckernel._build(tmp_path, compiler)  # corrupt: rebuilt, with a warning
    assert lib is not None and "corrupt" in capsys.readouterr().err
    assert so.name == f"{ckernel.code_key(compiler)}.so"


def test_fallback_is_announced(monkeypatch, capsys):
    monkeypatch.setenv(ckernel.ENV, "numpy")
    assert ckernel.library() is None
    assert "NumPy interval evaluator" in ckernel.evaluator_note()
    monkeypatch.delenv(ckernel.ENV)
    monkeypatch.setattr(ckernel, "c_compiler", lambda: None)
    monkeypatch.setattr(ckernel, "_WARNED", [])
    ckernel._library_cached.cache_clear()
    try:
        assert ckernel.library() is None
        assert "no C compiler found" in capsys.readouterr().err
        assert "no C compiler" in ckernel.evaluator_note()
    finally:
        ckernel._library_cached.cache_clear()
    monkeypatch.undo()
    assert ckernel.library() is not None and ckernel.evaluator_note() == ""
