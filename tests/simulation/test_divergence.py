"""Honest divergence: a run whose state becomes non-finite or whose error leaves the stated bound is
"diverged" (with the time), never "converged"; bounded runs out of band are "not converged"."""

from __future__ import annotations

import json
import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from sfc_verify.cli import main
from sfc_verify.simulation.metrics import Run, convergence, divergence
from sfc_verify.simulation.setup import load_setup

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def sim():
    return load_setup(None).experiment.simulation


def _run(e: np.ndarray, t: np.ndarray, x_final=None) -> Run:
    z = np.zeros(4) if x_final is None else x_final
    return Run("pd-ff", t, e, e, e, e, t[::10], e[:, ::10], e[:, ::10], t[::10], t[::10], z, 0.0)


def test_nan_is_divergence_never_convergence(sim):
    t = np.arange(4000) * 2.5e-3
    e = np.zeros((2, t.size))
    e[1, 2:] = np.nan  # blew up in the first 5 ms
    run = _run(e, t)
    d = divergence(run, sim)
    assert d is not None and d.at_s == pytest.approx(0.005) and d.joint is None
    assert "non-finite" in d.reason
    c = convergence(run, sim, d)
    assert not c.converged and all(not j.converged for j in c.joints)
    assert all("diverged at 0.005 s" in j.verdict for j in c.joints)
    # even without the divergence record, NaN is never "in band"
    assert not convergence(run, sim).joints[1].converged


def test_bound_left_is_divergence_with_the_joint(sim):
    t = np.arange(1000) * 1e-2
    e = np.zeros((2, t.size))
    e[0, 300:] = math.radians(400.0)
    d = divergence(_run(e, t), sim)
    assert d is not None and d.joint == 1 and d.at_s == pytest.approx(3.0)
    assert "400 deg exceeded the bound 360 deg" in d.reason
    bound = replace(sim, divergence_bound=np.radians([500.0, 500.0]))
    assert divergence(_run(e, t), bound) is None  # bounded by the stated bound: not diverged


def test_non_finite_final_state(sim):
    t = np.arange(100) * 1e-2
    d = divergence(_run(np.zeros((2, 100)), t, np.array([0.0, np.inf, 0.0, 0.0])), sim)
    assert d is not None and "final state" in d.reason


def _scenario(tmp_path: Path, **sim_edits) -> Path:
    text = (ROOT / "sim" / "paper_cicese.toml").read_text()
    text = text.replace(
        'urdf = "cicese_2dof.urdf"', f'urdf = "{ROOT / "urdf" / "cicese_2dof.urdf"}"'
    )
    for old, new in sim_edits.items():
        text = text.replace(old, new)
    p = tmp_path / "s.toml"
    p.write_text(text)
    return p


def test_simulate_reports_divergence_in_words_and_warns(tmp_path, capsys):
    """PD+FF without saturation and with a 0.1 s RK4 step: the explicit integration blows up."""
    p = _scenario(
        tmp_path,
        **{
            "horizon_s = 10.0                      # s\nstep_s = 0.00025": (
                "horizon_s = 2.0\nstep_s = 0.1"
            ),
            "steady_from_s = 5.0": "steady_from_s = 1.0",
            'integrator = "dopri5"': 'integrator = "rk4"',
            "saturation = true": "saturation = false",
        },
    )
    assert main(["simulate", "--scenario", str(p), "--controller", "pd-ff", "--json"]) == 0
    cap = capsys.readouterr()
    m = json.loads(cap.out)["controllers"]["pd-ff"]
    assert m["status"] == "diverged" and m["convergence"]["converged"] is False
    assert m["divergence"]["at_s"] == pytest.approx(0.2)
    assert "diverged at 0.2 s" in m["rms_flag"]
    assert "DIVERGED at t = 0.2 s" in cap.err
    assert main(["simulate", "--scenario", str(p), "--controller", "pd-ff"]) == 0
    out = capsys.readouterr().out
    assert "DIVERGED: |q~_2|" in out and "not meaningful (diverged)" in out


def test_bounded_but_out_of_band_is_not_converged_with_the_final_error(tmp_path, capsys):
    assert main(["simulate", "--controller", "pd-ff", "--json"]) == 0
    m = json.loads(capsys.readouterr().out)["controllers"]["pd-ff"]
    assert m["status"] == "not converged" and "divergence" not in m
    assert m["final_error_deg"][1] == pytest.approx(6.204, abs=1e-3)
    assert main(["simulate", "--controller", "sfc-ff", "--json"]) == 0
    m = json.loads(capsys.readouterr().out)["controllers"]["sfc-ff"]
    assert m["status"] == "converged"
