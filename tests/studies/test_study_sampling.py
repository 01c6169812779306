"""Samples of grids and Monte Carlo studies: reproducible, independent of the sample count."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from study_toy import NOMINAL

from sfc_verify.errors import InputError
from sfc_verify.scenario.study import parse_study
from sfc_verify.studies.sampling import draw
from sfc_verify.studies.spec import SCHEMA

CTRL = ("pd-ff", "sfc-ff", "sfc-nn")


def study(kind="monte_carlo", samples=16, **params):
    t = {"schema": SCHEMA, "kind": kind, "seed": 7, "parameters": params}
    if kind == "monte_carlo":
        t["samples"] = samples
    return parse_study(t, Path("s.toml"), CTRL)


def test_same_seed_same_samples_and_prefix_stable():
    a = draw(study(samples=16, **{"plant.mass_scale": {"uniform": [0.8, 1.2]}}), NOMINAL)
    b = draw(study(samples=16, **{"plant.mass_scale": {"uniform": [0.8, 1.2]}}), NOMINAL)
    c = draw(study(samples=40, **{"plant.mass_scale": {"uniform": [0.8, 1.2]}}), NOMINAL)
    assert [s.values for s in a] == [s.values for s in b]
    assert [s.values for s in a] == [s.values for s in c[:16]]


def test_each_element_drawn_independently_within_bounds():
    ss = draw(study(samples=200, **{"plant.mass_scale": {"uniform": [0.8, 1.2]}}), NOMINAL)
    m = np.array([s.values["plant.mass_scale"] for s in ss])
    assert m.shape == (200, 2)
    assert m.min() >= 0.8 and m.max() <= 1.2
    assert abs(np.corrcoef(m.T)[0, 1]) < 0.2  # independent elements
    assert np.all(m[:, 0] != m[:, 1])


def test_one_draw_for_all_elements_and_relative():
    ss = draw(
        study(
            samples=50,
            **{
                "plant.mass_scale": {"uniform": [0.8, 1.2], "per_element": False},
                "plant.coulomb_positive_N_m": {"uniform": [0.5, 1.5], "relative": True},
            },
        ),
        NOMINAL,
    )
    m = np.array([s.values["plant.mass_scale"] for s in ss])
    assert np.all(m[:, 0] == m[:, 1])
    c = np.array([s.values["plant.coulomb_positive_N_m"] for s in ss])
    ratio = c / np.array([7.17, 1.734])
    assert ratio.min() >= 0.5 and ratio.max() <= 1.5
    assert np.all(ratio[:, 0] != ratio[:, 1])


def test_normal_loguniform_and_discrete_values():
    ss = draw(
        study(
            samples=2000,
            **{
                "controllers.sfc_nn.gamma_per_s": {"normal": [0.4, 0.05]},
                "controllers.sfc_nn.r_gain": {"loguniform": [0.01, 100.0]},
                "controllers.sfc_nn.f_gain": {"values": [1.0, 2.0, 4.0]},
            },
        ),
        NOMINAL,
    )
    g = np.array([s.values["controllers.sfc_nn.gamma_per_s"] for s in ss])
    r = np.array([s.values["controllers.sfc_nn.r_gain"] for s in ss])
    f = np.array([s.values["controllers.sfc_nn.f_gain"] for s in ss])
    assert abs(g.mean() - 0.4) < 0.005 and abs(g.std() - 0.05) < 0.005
    assert r.min() >= 0.01 and r.max() <= 100
    assert abs(np.median(np.log10(r))) < 0.2  # log-uniform: median at the geometric centre
    assert set(f) == {1.0, 2.0, 4.0}
    assert all(abs(np.mean(f == v) - 1 / 3) < 0.05 for v in (1.0, 2.0, 4.0))


def test_latin_hypercube_has_one_sample_per_stratum():
    s = study(samples=20, **{"plant.mass_scale": {"uniform": [0.0 + 1e-9, 1.0]}})
    s = type(s)(**{**s.__dict__, "sampling": "latin_hypercube"})
    m = np.array([x.values["plant.mass_scale"] for x in draw(s, NOMINAL)])
    for j in range(2):
        assert sorted(np.floor(m[:, j] * 20).astype(int)) == list(range(20))


def test_grid_is_the_product_in_file_order_and_zipped_axes():
    ss = draw(
        study(
            "grid",
            **{
                "controllers.sfc_nn.gamma_per_s": {"values": [0.2, 0.4]},
                "controllers.sfc_nn.r_gain": {"values": [1.0, 2.0, 3.0], "axis": "rate"},
                "controllers.sfc_nn.f_gain": {"values": [10.0, 20.0, 30.0], "axis": "rate"},
            },
        ),
        NOMINAL,
    )
    assert len(ss) == 6
    got = [
        (
            s.values["controllers.sfc_nn.gamma_per_s"],
            s.values["controllers.sfc_nn.r_gain"],
            s.values["controllers.sfc_nn.f_gain"],
        )
        for s in ss
    ]
    assert got[:4] == [(0.2, 1.0, 10.0), (0.2, 2.0, 20.0), (0.2, 3.0, 30.0), (0.4, 1.0, 10.0)]
    assert [s.coords for s in ss][:4] == [(0, 0), (0, 1), (0, 2), (1, 0)]


def test_grid_vector_values_broadcast_and_lists():
    ss = draw(
        study("grid", **{"plant.mass_scale": {"values": [1.1, [0.9, 1.2]]}}),
        NOMINAL,
    )
    assert [s.values["plant.mass_scale"] for s in ss] == [(1.1, 1.1), (0.9, 1.2)]


@pytest.mark.parametrize(
    "params, words",
    [
        ({"plant.mass_scale": {"values": [[1.0, 2.0, 3.0]]}}, "has 2 elements"),
        ({"controllers.sfc_nn.gamma_per_s": {"values": [[1.0, 2.0]]}}, "is a number"),
        ({"plant.unknown_key": {"values": [1.0]}}, "not a key of the scenario"),
    ],
)
def test_shape_mismatch_is_an_input_error(params, words):
    with pytest.raises(InputError, match=words):
        draw(study("grid", **params), NOMINAL)


def test_per_element_bounds():
    ss = draw(
        study(samples=300, **{"plant.disturbance_amplitude_N_m": {"uniform": [[0, 0], [10, 1]]}}),
        {"plant.disturbance_amplitude_N_m": (0.0, 0.0)},
    )
    a = np.array([s.values["plant.disturbance_amplitude_N_m"] for s in ss])
    assert 0 <= a[:, 0].min() and a[:, 0].max() <= 10 and a[:, 0].max() > 5
    assert 0 <= a[:, 1].min() and a[:, 1].max() <= 1
    with pytest.raises(InputError, match="per-element bounds"):
        draw(
            study(
                samples=3, **{"plant.mass_scale": {"uniform": [[0.8, 0.9, 1.0], [1.2, 1.2, 1.2]]}}
            ),
            NOMINAL,
        )
