"""SOS certificates: verified bounds are valid and tight on small cases; exact PSD check."""

from __future__ import annotations

import numpy as np

from sfc_verify.bounds.certificates.sos import _psd_exact, sos_lambda_max_bound
from sfc_verify.bounds.poly.trigpoly import TrigPoly


def test_exact_psd_check():
    assert _psd_exact(np.array([[2.0, 1.0], [1.0, 2.0]]))
    assert not _psd_exact(np.array([[1.0, 1.0], [1.0, 1.0 - 1e-15]]))  # singular-ish, indefinite
    assert not _psd_exact(np.array([[1.0, 2.0], [2.0, 1.0]]))


def test_sos_bound_is_valid_and_tight():
    c0, s0, c1 = TrigPoly.cos(0), TrigPoly.sin(0), TrigPoly.cos(1)
    S = [[2.0 + c0 * c1, s0 * 0.5], [s0 * 0.5, 1.0 - 0.3 * c1]]
    bound, info = sos_lambda_max_bound(S)
    th = np.random.default_rng(0).uniform(-np.pi, np.pi, size=(20000, 2))
    lam = []
    for a, b in th:
        A = np.array(
            [[2 + np.cos(a) * np.cos(b), 0.5 * np.sin(a)], [0.5 * np.sin(a), 1 - 0.3 * np.cos(b)]]
        )
        lam.append(np.linalg.eigvalsh(A)[-1])
    assert bound >= max(lam)
    assert bound <= max(lam) + 1e-3
    assert info["rho"] < 1e-6
