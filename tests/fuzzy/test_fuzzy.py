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
from sfc_verify.fuzzy.evaluate import phi, phi_casadi, phi_vector
from sfc_verify.scenario import load_scenario
from sfc_verify.scenario.sfc import parse_sfc

DEG = math.pi / 180.0
REPO = Path(__file__).resolve().parents[2]
DATA = REPO / "tests" / "data"


@pytest.fixture(scope="module")
def spec():
    return load_scenario(None).sfc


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
        return np.unique(
            np.concatenate(
                [bp, mids, far, -far, dense, np.nextafter(bp, np.inf), np.nextafter(bp, -np.inf)]
            )
        )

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


def test_casadi_mx_and_hashable_spec(spec):
    j = spec.joints[1]
    e, de = ca.MX.sym("e"), ca.MX.sym("de")
    f = ca.Function("phi", [e, de], [phi_casadi(j, e, de)])
    assert float(f(0.07, -1.3)) == float(phi(j, 0.07, -1.3))
    assert hash(spec) == hash(load_scenario(None).sfc)


@pytest.mark.parametrize("k", [0, 1])
def test_paper_table_reduces_to_bilinear(spec, k):
    """With Table 2 the NB/NS and PS/PB rows and columns coincide: phi depends on P11, P21, Y1, Y2
    only.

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


@pytest.mark.parametrize(
    "edits, key",
    [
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
        (
            {"joints__0__rules": [["NB"] * 5] * 4 + [["NB", "NB", "XX", "Z", "Z"]]},
            "sfc.joints[0].rules[4][2]",
        ),
        ({"joints__0__error_sets": {"Z": [[0, 1]]}}, "sfc.joints[0].error_partition"),
        # QA regressions: non-string values are InputErrors (not TypeError: unhashable), overflowing
        # magnitudes are rejected instead of giving infinite constants
        ({"rate_unit": ["deg/s"]}, "sfc.rate_unit"),
        ({"output_unit": {"a": 1}}, "sfc.output_unit"),
        ({"inference": ["product"]}, "sfc.inference"),
        ({"rules": [[["NB"], "NB", "NS", "Z", "Z"]] + [["NB"] * 5] * 4}, "sfc.rules[0][0]"),
        (
            {"joints__0__error_partition": [0, 1e-320, 2e-320, 3e-320]},
            "sfc.joints[0].error_partition",
        ),
        ({"joints__0__output": [0.0, 1e308, 1.7e308]}, "sfc.joints[0].output"),
    ],
)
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
    t["joints"][0]["error_sets"] = {
        "N": [[-2, 1], [-1, 0]],
        "Z": [[-1, 0], [0, 1], [0.5, 0]],
        "P": [[1, 0], [2, 1]],
    }
    with pytest.raises(InputError, match="divide by zero") as exc:
        parse_sfc(t, 2, "x.toml")
    assert exc.value.element == "sfc.joints[0].error"


def test_explicit_sets_match_partition_form(raw_sfc, spec):
    """The explicit form with the same breakpoints gives the same controller."""
    t = _bad(raw_sfc, joints__0__error_partition=None, joints__0__output=None)
    p = [0.0, 6.518, 53.770, 125.5]
    t["joints"][0]["error_sets"] = {
        "NB": [[-p[3], 1], [-p[2], 0]],
        "NS": [[-p[3], 0], [-p[2], 1], [-p[1], 1], [0, 0]],
        "Z": [[-p[1], 0], [0, 1], [p[1], 0]],
        "PS": [[0, 0], [p[1], 1], [p[2], 1], [p[3], 0]],
        "PB": [[p[2], 0], [p[3], 1]],
    }
    t["joints"][0]["outputs"] = {"NB": -204.5, "NS": -82.29, "Z": 0.0, "PS": 82.29, "PB": 204.5}
    other = parse_sfc(t, 2, "x.toml")
    e, de = _grid(spec.joints[0])
    assert np.array_equal(phi(other.joints[0], e, de), phi(spec.joints[0], e, de))


# --------------------------------------------------------------------------------------------------
# Guidelines

from sfc_verify.fuzzy.guidelines import (  # noqa: E402
    GUIDELINES,
    NotSectorialError,
    check_guidelines,
    require_sectorial,
)

# With five output levels the guidelines force Table 2 entry by entry (zero row/column must be [NS
# NS Z PS PS] to leave room for strictly smaller/larger neighbours, and so on). A second table
# meeting every guideline therefore needs more output sets: seven levels NB < NM < NS < Z < PS < PM
# < PB.
TABLE_B = [
    ["NB", "NB", "NM", "NS", "Z"],
    ["NB", "NM", "NS", "Z", "PS"],
    ["NM", "NS", "Z", "PS", "PM"],
    ["NS", "Z", "PS", "PM", "PB"],
    ["Z", "PS", "PM", "PB", "PB"],
]


def table_b(raw, levels=((40.0, 100.0, 204.5), (15.0, 60.0, 180.0))):
    t = _bad(raw, rules=TABLE_B)
    for k, (a, b, c) in enumerate(levels):
        del t["joints"][k]["output"]
        t["joints"][k]["outputs"] = {
            "NB": -c,
            "NM": -b,
            "NS": -a,
            "Z": 0.0,
            "PS": a,
            "PM": b,
            "PB": c,
        }
    return t


def test_paper_controller_passes_every_guideline(spec):
    report = check_guidelines(spec)
    assert report.sectorial
    for jg in report.joints:
        assert [c.name for c in jg.checks] == list(GUIDELINES)
        assert all(c.passed and c.reason for c in jg.checks)
    assert require_sectorial(spec) == report
    d = report.to_dict()
    assert d["sectorial"] is True and len(d["joints"][0]["checks"]) == 7


def test_table_b_passes(raw_sfc):
    s = parse_sfc(table_b(raw_sfc), 2, "x.toml")
    assert check_guidelines(s).sectorial


def _failed(raw, n=2) -> set[str]:
    s = parse_sfc(raw, n, "x.toml")
    return {c.name for c in check_guidelines(s).joints[0].failures}


def _explicit_error_sets(raw, sets):
    t = _bad(raw, joints__0__error_partition=None)
    t["joints"][0]["error_sets"] = sets
    return t


P = [0.0, 6.518, 53.770, 125.5]
STD_SETS = {
    "NB": [[-P[3], 1], [-P[2], 0]],
    "NS": [[-P[3], 0], [-P[2], 1], [-P[1], 1], [0, 0]],
    "Z": [[-P[1], 0], [0, 1], [P[1], 0]],
    "PS": [[0, 0], [P[1], 1], [P[2], 1], [P[3], 0]],
    "PB": [[P[2], 0], [P[3], 1]],
}


@pytest.mark.parametrize(
    "case, expected",
    [
        ("four_error_sets", "odd_number_of_sets"),
        ("asymmetric_singletons", "symmetric_about_zero"),
        ("asymmetric_partition", "symmetric_about_zero"),
        ("wide_zero_set", "complementary_adjacent"),
        ("trapezoid_zero", "single_peak_zero_set"),
        ("decreasing_row", "consequents_monotone"),
        ("nonzero_origin", "consequents_monotone"),
        ("repeated_column", "adjacent_to_zero_differs"),
        ("minimum_inference", "product_centre_average"),
    ],
)
def test_each_guideline_can_fail(raw_sfc, case, expected):
    if case == "four_error_sets":
        sets = {
            "NB": [[-P[2], 1], [-P[1], 0]],
            "NS": [[-P[2], 0], [-P[1], 1], [0, 0]],
            "PS": [[-0.0, 0], [P[1], 1], [P[2], 0]],
            "PB": [[P[1], 0], [P[2], 1]],
        }
        sets["NS"] = [[-P[2], 0], [-P[1], 1], [0, 0.5], [P[1], 0]]
        sets["PS"] = [[-P[1], 0], [0, 0.5], [P[1], 1], [P[2], 0]]
        t = _explicit_error_sets(raw_sfc, sets)
        t["joints"][0]["rules"] = [r[:2] + r[3:] for r in raw_sfc["rules"]]
    elif case == "asymmetric_singletons":
        t = _bad(raw_sfc, joints__0__output=None)
        t["joints"][0]["outputs"] = {"NB": -204.5, "NS": -82.29, "Z": 0.0, "PS": 82.29, "PB": 200.0}
    elif case == "asymmetric_partition":
        sets = copy.deepcopy(STD_SETS)
        sets["PS"] = [[0, 0], [P[1], 1], [P[2], 1], [130.0, 0]]
        sets["PB"] = [[P[2], 0], [130.0, 1]]
        t = _explicit_error_sets(raw_sfc, sets)
    elif case == "wide_zero_set":
        sets = copy.deepcopy(STD_SETS)
        sets["Z"] = [[-2 * P[1], 0], [0, 1], [2 * P[1], 0]]
        t = _explicit_error_sets(raw_sfc, sets)
    elif case == "trapezoid_zero":
        t = _bad(raw_sfc, joints__0__error_partition=[1.0, 6.518, 53.770, 125.5])
    elif case == "decreasing_row":
        rules = copy.deepcopy(raw_sfc["rules"])
        rules[2] = ["NS", "Z", "NS", "PS", "PS"]
        t = _bad(raw_sfc, rules=rules)
    elif case == "nonzero_origin":
        t = _bad(raw_sfc, joints__0__output=[1.0, 82.29, 204.5])
    elif case == "repeated_column":
        rules = copy.deepcopy(raw_sfc["rules"])
        rules[0][1] = "NS"  # column NS now repeats the zero column's NS in row NB
        t = _bad(raw_sfc, rules=rules)
    else:
        t = _bad(raw_sfc, inference="minimum")
    failed = _failed(t)
    assert expected in failed, failed


@pytest.mark.parametrize(
    "name, guideline",
    [
        ("sfc_trapezoid_zero.toml", "single_peak_zero_set"),
        ("sfc_repeated_rule.toml", "adjacent_to_zero_differs"),
    ],
)
def test_bad_scenarios_are_rejected_naming_the_guideline(name, guideline):
    s = load_scenario(DATA / name).sfc
    with pytest.raises(NotSectorialError) as exc:
        require_sectorial(s)
    assert f"'{guideline}'" in str(exc.value)
    assert exc.value.element == "sfc.joints[0]"
    assert not check_guidelines(s).sectorial


# --------------------------------------------------------------------------------------------------
# Constants

from fuzzy_support import assert_tight  # noqa: E402

from sfc_verify.fuzzy.constants import ClosedFormUnavailable, joint_constants  # noqa: E402


@pytest.mark.parametrize("k", [0, 1])
def test_paper_constants_match_the_bilinear_closed_form(spec, k):
    """Independent derivation from the bilinear reduction (see test above):
    D = phi(q,dq) - phi(0,dq) = s1 (Y1 + (Y2 - 2Y1) max(s2, 0)) for q > 0, so
    rho = max(Y1, Y2 - Y1)/P11, zeta(P3) = max(Y1, Y2 - Y1)/P21, zeta(P8) = Y1/P21,
    alpha = min(Y1, Y2 - Y1) * min(1/P11, 1) (inf of s1/tanh q: 1/P11 at 0+, 1 at infinity),
    eq. (23) = min(Y1, Y2 - Y1)/P11, varphi = 1/P11, delta = Y2."""
    j = spec.joints[k]
    p1, p2, y = j.partition
    c = joint_constants(j)
    hi, lo = max(y[1], y[2] - y[1]), min(y[1], y[2] - y[1])
    assert c.rho.value == pytest.approx(hi / p1[1], rel=1e-13)
    assert c.zeta_sector.value == pytest.approx(hi / p2[1], rel=1e-13)
    assert c.zeta_origin.value == pytest.approx(y[1] / p2[1], rel=1e-13)
    assert c.zeta.value == max(c.zeta_sector.value, c.zeta_origin.value)
    assert c.alpha.value == pytest.approx(lo * min(1 / p1[1], 1.0), rel=1e-13)
    assert c.varphi.value == pytest.approx(1 / p1[1], rel=1e-13)
    assert c.alpha_eq23.value == pytest.approx(lo / p1[1], rel=1e-13)
    assert c.delta.value == y[2]
    assert c.beta.value == 0.5
    assert c.alpha_disagrees and c.alpha_eq23_unsafe
    qc, dqc, ratio = c.alpha_eq23_counterexample
    d = float(phi(j, qc, dqc) - phi(j, 0.0, dqc))
    assert d / math.tanh(qc) == pytest.approx(ratio) and ratio < c.alpha_eq23.value
    assert all(ok for ok, _ in c.properties.values()), c.properties
    assert all(
        x.method == "closed_form (cell-wise)" for x in c.constants() if x.name != "alpha_eq23"
    )
    d = c.to_dict()
    assert d["constants"]["rho"]["unit"] == "N m/rad" and d["constants"]["alpha"]["unit"] == "N m"


@pytest.mark.parametrize("k", [0, 1])
def test_paper_constants_are_tight(spec, k):
    assert_tight(spec.joints[k], joint_constants(spec.joints[k]))


def test_alpha_with_interior_minimum_matches_brute_force(raw_sfc):
    """A controller (rad units, Table B) where inf D/tanh q sits inside the cell [P12, P13] = [0.3,
    3] rad: in row NS, D = u + v q there with u, v > 0 (D rises from Y1 to 2 Y1). Cross-check
    against a dense evaluation (independent of the cell-wise argument)."""
    t = _bad(
        table_b(raw_sfc, levels=((1.0, 5.0, 8.0), (15.0, 60.0, 180.0))),
        error_unit="rad",
        rate_unit="rad/s",
        joints__0__error_partition=[0.0, 0.1, 0.3, 3.0],
    )
    j = parse_sfc(t, 2, "x.toml").joints[0]
    assert check_guidelines(parse_sfc(t, 2, "x.toml")).joints[0].passed
    c = joint_constants(j)
    assert 0.3 < c.alpha.witness[0] < 3.0 and c.alpha.attained
    q = np.concatenate([np.linspace(1e-4, 12, 200001), -np.linspace(1e-4, 12, 2001)])
    best = np.inf
    for dq in j.rate.breakpoints():
        r = (phi(j, q, dq) - phi(j, 0.0, dq)) / np.tanh(q)
        best = min(best, float(np.min(r)))
    assert best >= c.alpha.value * (1 - 1e-12)
    assert best <= c.alpha.value * (1 + 1e-6)
    assert_tight(j, c)
    ends = [
        (phi(j, q0, dq) - phi(j, 0.0, dq)) / math.tanh(q0)
        for q0 in (0.3, 3.0)
        for dq in j.rate.breakpoints()
    ]
    assert c.alpha.value < min(
        min(ends), 2.0
    )  # below every cell-end value and the limit 2 Y1 at infinity


def test_table_b_constants_tight_and_properties(raw_sfc):
    s = parse_sfc(table_b(raw_sfc), 2, "x.toml")
    for j in s.joints:
        c = joint_constants(j)
        assert_tight(j, c)
        assert all(ok for ok, _ in c.properties.values())


def test_closed_form_refused_for_minimum_inference(raw_sfc):
    s = parse_sfc(_bad(raw_sfc, inference="minimum"), 2, "x.toml")
    with pytest.raises(ClosedFormUnavailable, match="product inference"):
        joint_constants(s.joints[0])


def test_repeated_rule_breaks_property3_strictness():
    """The guideline exists for a reason: with it broken, dq~ [phi(q~,dq~) - phi(q~,0)] > 0
    fails."""
    s = load_scenario(DATA / "sfc_repeated_rule.toml").sfc
    c = joint_constants(s.joints[0], sectorial=False)
    assert not c.properties["P3"][0] and not c.sectorial and c.to_dict()["sectorial"] is False
    j = s.joints[0]
    q, dq = 3.0, -2.2  # column PB, row NS (dq~ between -P22 and -P21, i.e. -138.5..-122.2 deg/s)
    assert dq * float(phi(j, q, dq) - phi(j, q, 0.0)) <= 0.0


# --------------------------------------------------------------------------------------------------
# CLI and plot

import json  # noqa: E402

from sfc_verify.cli import main  # noqa: E402


def test_cli_help(capsys):
    with pytest.raises(SystemExit) as info:
        main(["sfc", "--help"])
    assert info.value.code == 0 and "--allow-non-sectorial" in capsys.readouterr().out


def test_cli_missing_section_is_input_error(tmp_path, capsys):
    text = (REPO / "sim" / "paper_cicese.toml").read_text().split("\n[sfc]")[0]
    path = tmp_path / "no_sfc.toml"
    path.write_text(
        text.replace('urdf = "cicese_2dof.urdf"', f'urdf = "{REPO / "urdf" / "cicese_2dof.urdf"}"')
    )
    assert main(["sfc", "--scenario", str(path)]) == 2
    assert "[sfc] section is missing" in capsys.readouterr().err


def test_cli_text(capsys):
    assert main(["sfc"]) == 0
    out = capsys.readouterr().out
    assert "[pass] adjacent_to_zero_differs" in out and "closed_form (cell-wise)" in out
    assert "OVERESTIMATES" in out and "N m/rad" in out


def test_cli_json(spec, capsys):
    assert main(["sfc", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["sectorial"] is True
    j1 = doc["constants"]["joints"][0]["constants"]
    assert j1["rho"]["value"] == joint_constants(spec.joints[0]).rho.value
    assert (
        j1["alpha"]["method"] == "closed_form (cell-wise)"
        and j1["alpha_eq23"]["method"] == "paper formula (23)"
    )


def test_cli_rejects_non_sectorial(capsys):
    assert main(["sfc", "--scenario", str(DATA / "sfc_trapezoid_zero.toml")]) == 2
    err = capsys.readouterr().err
    assert "single_peak_zero_set" in err and "Traceback" not in err


def test_cli_allow_non_sectorial_marks_every_output(capsys):
    path = str(DATA / "sfc_repeated_rule.toml")
    assert main(["sfc", "--scenario", path, "--allow-non-sectorial"]) == 1
    assert "NOT SECTORIAL" in capsys.readouterr().out
    assert main(["sfc", "--scenario", path, "--allow-non-sectorial", "--json"]) == 1
    doc = json.loads(capsys.readouterr().out)
    assert doc["sectorial"] is False and doc["constants"]["sectorial"] is False
    assert all(j["sectorial"] is False for j in doc["constants"]["joints"][:1])


def test_cli_plot(tmp_path, capsys):
    assert main(["sfc", "--plot", str(tmp_path / "plots")]) == 0
    pngs = sorted((tmp_path / "plots").glob("*.png"))
    assert [p.name for p in pngs] == ["sfc_surface_joint1.png", "sfc_surface_joint2.png"]
    assert all(
        p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and p.stat().st_size > 10_000 for p in pngs
    )
    assert not list((tmp_path / "plots").glob("*.tmp"))


def _monotone_odd_tables():
    """Every 5x5 table over five levels -2..2 that is non-decreasing along rows and columns, odd
    (T[4-r][4-c] = -T[r][c]) and zero at the centre (backtracking; 2500 tables)."""
    T = [[None] * 5 for _ in range(5)]
    cells = [(r, c) for r in range(5) for c in range(5)]
    out = []

    def ok(r, c, v):
        return (
            (c == 0 or T[r][c - 1] is None or T[r][c - 1] <= v)
            and (r == 0 or T[r - 1][c] is None or T[r - 1][c] <= v)
            and (T[4 - r][4 - c] is None or T[4 - r][4 - c] == -v)
            and ((r, c) != (2, 2) or v == 0)
        )

    def rec(i):
        if i == 25:
            out.append(tuple(tuple(row) for row in T))
            return
        r, c = cells[i]
        if T[r][c] is not None:
            if ok(r, c, T[r][c]):
                rec(i + 1)
            return
        for v in range(-2, 3):
            if ok(r, c, v):
                T[r][c] = v
                mirror = T[4 - r][4 - c] is None
                if mirror:
                    T[4 - r][4 - c] = -v
                rec(i + 1)
                if mirror:
                    T[4 - r][4 - c] = None
                T[r][c] = None

    rec(0)
    return out


def test_guidelines_force_table_2_with_five_levels(spec):
    """With five sets and five output levels, exactly one rule table meets every guideline: Table
    2."""
    import dataclasses

    from sfc_verify.fuzzy.guidelines import _adjacent, _monotone, check_joint
    from sfc_verify.fuzzy.spec import PAPER_RULES

    names = {-2: "NB", -1: "NS", 0: "Z", 1: "PS", 2: "PB"}
    tables = _monotone_odd_tables()
    assert len(tables) == 2500 and len(set(tables)) == 2500
    j = spec.joints[0]
    survivors = []
    for t in tables:
        jj = dataclasses.replace(j, rules=tuple(tuple(names[v] for v in row) for row in t))
        if _monotone(jj).passed and _adjacent(jj).passed:
            survivors.append(jj)
    assert [s.rules for s in survivors] == [PAPER_RULES]
    assert check_joint(survivors[0]).passed


def test_p12_p13_p22_p23_do_not_change_the_paper_controller(raw_sfc, spec):
    """Table 2 merges NB/NS and PS/PB, so only P11 and P21 (and Y1, Y2) shape phi."""
    t = _bad(
        raw_sfc,
        joints__0__error_partition=[0.0, 6.518, 20.0, 300.0],
        joints__0__rate_partition=[0.0, 122.2, 500.0, 501.0],
    )
    other = parse_sfc(t, 2, "x.toml").joints[0]
    e, de = _grid(spec.joints[0])
    assert np.allclose(phi(other, e, de), phi(spec.joints[0], e, de), rtol=0, atol=1e-12 * 204.5)
