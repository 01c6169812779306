"""Starts at rest inside V <= c (certificate/start_box.py) and certify's --start-box."""

from __future__ import annotations

import itertools
import json
import math

import numpy as np
import pytest
from certificate_reference import paper_text

from sfc_verify.certificate.stage import CertifyOptions, certify
from sfc_verify.certificate.start_box import largest_start_box_deg, start_level
from sfc_verify.cli import main


def _random_P(n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(2 * n, 2 * n))
    return A @ A.T + 0.1 * np.eye(2 * n)


@pytest.mark.parametrize("n", [1, 2, 3, 6])
def test_start_level_is_the_box_maximum(n):
    """It bounds V at every point of a dense sample of the box (dq~ = 0) and a vertex reaches it."""
    P = _random_P(n, n)
    b = np.linspace(0.01, 0.03, n)
    c = start_level(P, b)
    rng = np.random.default_rng(1)
    x = rng.uniform(-1, 1, size=(20_000, n)) * b
    Q = P[:n, :n]
    assert np.max(np.einsum("ki,ij,kj->k", x, Q, x)) <= c
    vert = max(
        float(np.array(s) * b @ Q @ (np.array(s) * b)) for s in itertools.product((1, -1), repeat=n)
    )
    assert vert * (1 - 1e-14) <= c <= vert * (1 + 1e-14)  # float vertex sums round


def test_largest_start_box_is_inside_and_tight():
    P = _random_P(3, 7)
    c = 2.5
    b = largest_start_box_deg(P, c, 3)
    assert start_level(P, np.full(3, math.radians(b))) <= c
    assert start_level(P, np.full(3, math.radians(b) * (1 + 1e-9))) > c


def test_certify_puts_c_out_at_the_start_box_level(half_friction):
    """x 0.5 friction, sampled only: the LMI's (L3) puts |q~_i| <= 1.2 deg at rest inside
    V <= c_out (the default P has it only at V = 4.92, above its shell's 4), the shell's c_out is
    the box's level, and V <= c_out at its vertices."""
    res = certify(half_friction, "sfc-ff", CertifyOptions(prove=False, start_box_deg=(1.2,)))
    box = res.method["start_box"]
    assert res.status == "undecided"  # sampling is never a proof
    assert box["lmi"].startswith("(L3): the start box's vertices inside")
    lmi_c_out = [a["c_out"] for a in res.method["lmi"]["attempts"] if a["status"].startswith("opt")]
    assert box["inside"] and res.c_out == box["level"] <= lmi_c_out[0] * (1 + 1e-6)
    assert box["q_error_deg"] == [1.2, 1.2]
    P = res.P
    assert P is not None
    for s in itertools.product((1, -1), repeat=2):
        x = np.radians(1.2) * np.array([*s, 0.0, 0.0])
        assert x @ P @ x <= res.c_out
    assert res.method["largest_start_box_deg"] >= 1.2 * (1 - 1e-12)  # rounded down


def test_a_start_box_beyond_the_negative_levels_is_not_inside(half_friction):
    """A 5 deg box needs a level where the sampled dV/dt is positive (torque saturation): the
    record says it is not inside and why, and the shell is the widest sampled one."""
    res = certify(half_friction, "sfc-ff", CertifyOptions(prove=False, start_box_deg=(5.0,)))
    box = res.method["start_box"]
    assert not box["inside"]
    assert box["lmi"].startswith("(L3) infeasible at every (c_out, alpha) tried")
    assert box["shell"].startswith("not reached")
    assert res.c_out is not None and res.c_out < box["level"]
    assert res.method["largest_start_box_deg"] < 5.0


def test_cli_start_box_text_and_json(tmp_path, capsys):
    f = tmp_path / "half.toml"
    f.write_text(paper_text(0.5))
    code = main(["certify", "--scenario", str(f), "--no-proof", "--start-box", "1.2,1.0"])
    out = capsys.readouterr().out
    assert code == 1 and "start box |q~| <= 1.2, 1 deg at rest" in out and "inside" in out
    main(["certify", "--scenario", str(f), "--no-proof", "--start-box", "1.2", "--json"])
    d = json.loads(capsys.readouterr().out)
    assert d["method"]["start_box"]["q_error_deg"] == [1.2, 1.2]


@pytest.mark.parametrize("bad", ["1,2,3", "-1", "0", "nan", "one"])
def test_bad_start_box_exits_2(tmp_path, capsys, bad):
    f = tmp_path / "half.toml"
    f.write_text(paper_text(0.5))
    assert main(["certify", "--scenario", str(f), "--no-proof", "--start-box", bad]) == 2
    assert "--start-box" in capsys.readouterr().err
