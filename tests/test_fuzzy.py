"""The SFC definition: parsing, units, NumPy == CasADi, the paper's bilinear reduction."""

from __future__ import annotations

import copy
import math
import tomllib
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from sfc_verify.errors import InputError
from sfc_verify.fuzzy import load_sfc, parse_sfc, phi, phi_casadi, phi_vector
from sfc_verify.scenario import load_scenario

DEG = math.pi / 180.0
REPO = Path(__file__).resolve().parent.parent
DATA = Path(__file__).resolve().parent / "data"


@pytest.fixture(scope="module")
def spec():
    return load_sfc(load_scenario(None))


@pytest.fixture(scope="module")
def raw_sfc():
    return tomllib.loads((REPO / "sim" / "paper_cicese.toml").read_text())["sfc"]


def _grid(joint) -> tuple[np.ndarray, np.ndarray]:
    """Dense grid: every breakpoint exactly, points between them, and far outside the partitions."""
    def axis(inp):
        bp = inp.breakpoints()
        mids = (bp[:-1] + bp[1:]) / 2
        far = np.array([1e6, 1e3, 50.0, 3 * bp[-1], bp[-1] * (1 + 1e-12)])
        dense = np.linspace(-1.5 * bp[-1], 1.5 * bp[-1], 301)
        return np.unique(np.concatenate([bp, mids, far, -far, dense, np.nextafter(bp, np.inf),
                                         np.nextafter(bp, -np.inf)]))
    e, de = np.meshgrid(axis(joint.error), axis(joint.rate), indexing="ij")
    return e.ravel(), de.ravel()


def test_units_converted_once_at_load(spec):
    j1, j2 = spec.joints
    assert spec.units == {"error": "deg", "rate": "deg/s", "output": "N m"}
    assert j1.partition[0][1] == pytest.approx(6.518 * DEG, rel=1e-15)
    assert j1.partition[1][3] == pytest.approx(871.8 * DEG, rel=1e-15)
    assert j2.partition[2] == (0.0, 15.0, 180.0)
    # the zero set of joint 1 reaches 0 at P_{1,1} (rad) and is 1 at 0
    z = j1.error.sets[2]
    assert z(0.0) == 1.0 and z(6.518 * DEG) == 0.0 and z(-6.518 * DEG) == 0.0


@pytest.mark.parametrize("k", [0, 1])
def test_numpy_equals_casadi_exactly(spec, k):
    joint = spec.joints[k]
    e, de = _grid(joint)
    x = ca.SX.sym("x", 2)
    f = ca.Function("phi", [x], [phi_casadi(joint, x[0], x[1])])
    fm = f.map(e.size)
    got = np.asarray(fm(np.vstack([e, de]))).ravel()
    want = phi(joint, e, de)
    assert np.all(np.isfinite(want))
    assert np.array_equal(got, want), np.max(np.abs(got - want))


@pytest.mark.parametrize("k", [0, 1])
def test_paper_table_reduces_to_bilinear(spec, k):
    """With Table 2 the NB/NS and PS/PB rows and columns coincide: phi depends on P11, P21, Y1, Y2 only.

    s_j = sat(x_j / P_j1); phi = Y1 (s1 + s2) + (Y2 - 2 Y1) s1 s2 when s1 s2 > 0, else Y1 (s1 + s2).
    """
    joint = spec.joints[k]
    (p1, p2, y) = joint.partition
    e, de = _grid(joint)
    s1 = np.clip(e / p1[1], -1, 1)
    s2 = np.clip(de / p2[1], -1, 1)
    want = y[1] * (s1 + s2) + (y[2] - 2 * y[1]) * np.where(s1 * s2 > 0, s1 * s2 * np.sign(s1), 0.0)
    got = phi(joint, e, de)
    assert np.allclose(got, want, rtol=1e-12, atol=1e-12 * y[2])


def test_phi_broadcasts_and_vector(spec):
    j = spec.joints[0]
    out = phi(j, np.zeros((3, 1)), np.linspace(-1, 1, 4))
    assert out.shape == (3, 4)
    assert phi(j, 0.0, 0.0) == 0.0
    v = phi_vector(spec, [0.1, -0.2], [0.5, 0.3])
    assert v[1] == phi(spec.joints[1], -0.2, 0.3)


def test_memberships_complementary_everywhere(spec):
    for j in spec.joints:
        for inp in (j.error, j.rate):
            x = np.concatenate([inp.breakpoints(), np.linspace(-30, 30, 2001)])
            total = sum(m(x) for m in inp.sets)
            assert np.allclose(total, 1.0, atol=1e-15)


def _bad(raw, **edits):
    t = copy.deepcopy(raw)
    for path, value in edits.items():
        node = t
        keys = path.split("__")
        for key in keys[:-1]:
            node = node[int(key)] if key.isdigit() else node[key]
        if value is None:
            del node[keys[-1]]
        else:
            node[int(keys[-1]) if keys[-1].isdigit() else keys[-1]] = value
    return t


@pytest.mark.parametrize("edits, key", [
    ({"error_unit": "grad"}, "sfc.error_unit"),
    ({"rate_unit": None}, "sfc.rate_unit"),
    ({"bogus": 1}, "sfc.bogus"),
    ({"inference": "max"}, "sfc.inference"),
    ({"defuzzification": "centroid"}, "sfc.defuzzification"),
    ({"joints__0__error_partition": [0, 10, 5, 20]}, "sfc.joints[0].error_partition"),
    ({"joints__0__error_partition": [0, 10, 20]}, "sfc.joints[0].error_partition"),
    ({"joints__1__output": [0, "x", 2]}, "sfc.joints[1].output[1]"),
    ({"joints__1__output": [0, float("inf"), 2]}, "sfc.joints[1].output[1]"),
    ({"rules": [["NB"] * 5] * 4}, "sfc.rules"),
    ({"joints__0__rules": [["NB"] * 5] * 4 + [["NB", "NB", "XX", "Z", "Z"]]}, "sfc.joints[0].rules[4][2]"),
    ({"joints__0__error_sets": {"Z": [[0, 1]]}}, "sfc.joints[0].error_partition"),
])
def test_bad_input_names_the_key(raw_sfc, edits, key):
    with pytest.raises(InputError) as exc:
        parse_sfc(_bad(raw_sfc, **edits), 2, "x.toml")
    assert exc.value.element == key
    assert exc.value.source == "x.toml"


def test_wrong_joint_count(raw_sfc):
    with pytest.raises(InputError, match="expected 3 joints"):
        parse_sfc(raw_sfc, 3, "x.toml")


def test_uncovered_input_is_rejected(raw_sfc):
    t = _bad(raw_sfc, joints__0__error_partition=None)
    t["joints"][0]["error_sets"] = {"N": [[-2, 1], [-1, 0]], "Z": [[-1, 0], [0, 1], [0.5, 0]],
                                    "P": [[1, 0], [2, 1]]}
    with pytest.raises(InputError, match="divide by zero") as exc:
        parse_sfc(t, 2, "x.toml")
    assert exc.value.element == "sfc.joints[0].error"


def test_explicit_sets_match_partition_form(raw_sfc, spec):
    """The explicit form with the same breakpoints gives the same controller."""
    t = _bad(raw_sfc, joints__0__error_partition=None, joints__0__output=None)
    p = [0.0, 6.518, 53.770, 125.5]
    t["joints"][0]["error_sets"] = {
        "NB": [[-p[3], 1], [-p[2], 0]], "NS": [[-p[3], 0], [-p[2], 1], [-p[1], 1], [0, 0]],
        "Z": [[-p[1], 0], [0, 1], [p[1], 0]], "PS": [[0, 0], [p[1], 1], [p[2], 1], [p[3], 0]],
        "PB": [[p[2], 0], [p[3], 1]]}
    t["joints"][0]["outputs"] = {"NB": -204.5, "NS": -82.29, "Z": 0.0, "PS": 82.29, "PB": 204.5}
    other = parse_sfc(t, 2, "x.toml")
    e, de = _grid(spec.joints[0])
    assert np.array_equal(phi(other.joints[0], e, de), phi(spec.joints[0], e, de))
