"""Hostile scenario files: every problem is one line and exit 2 before any computation.

Issue 13: a 400-digit integer anywhere a number is read (OverflowError); an inline array nested
5000 deep or a table 3000 deep (RecursionError in tomllib); ``trajectory.w = [1e300, ...]`` or
``d = [1e300, ...]`` (OverflowError after 6-16 s of computation). Generated over every number of
the bundled scenario and over several ways and depths of nesting.
"""

from __future__ import annotations

import copy
import os
import re

import pytest
from hostile.hostile_support import (
    assert_one_line_error,
    bundled_scenario,
    bundled_scenario_text,
    forbid_computation,
    numeric_leaves,
    path_id,
    run_cli,
    set_at,
    write_scenario,
)
from toml_support import dumps

LEAVES = list(numeric_leaves(bundled_scenario()))
INT_LEAVES = [(p, v) for p, v in LEAVES if isinstance(v, int)]


def _check(tmp_path, doc_or_text, *fragments, command="check"):
    text = doc_or_text if isinstance(doc_or_text, str) else dumps(doc_or_text)
    path = write_scenario(tmp_path, text)
    return assert_one_line_error(run_cli([command, "--scenario", path]), str(path), *fragments)


def _last_key(path: tuple) -> str:
    return next(str(p) for p in reversed(path) if isinstance(p, str))


def test_the_bundled_scenario_reaches_the_analysis(tmp_path, monkeypatch):
    """The stand-in of the analysis is reached by a good file (so a refusal below is real)."""
    forbid_computation(monkeypatch)
    path = write_scenario(tmp_path, dumps(bundled_scenario()))
    assert run_cli(["check", "--scenario", path]).rc == "computation"


# -- huge numbers
# ---------------------------------------------------------------------------------
HUGE = {
    "int400": 10**400,
    "neg_int400": -(10**400),
    "int_2_1024": 2**1024,
    "int_2_63": 2**63,
    "float1e300": 1e300,
    "neg_float1e300": -1e300,
    "float1e13": 1e13,
    "float1e-300": 1e-300,
    "subnormal": 5e-324,
}


@pytest.mark.parametrize("value", sorted(HUGE))
@pytest.mark.parametrize("leaf", LEAVES, ids=[path_id(p) for p, _ in LEAVES])
def test_a_huge_number_anywhere(tmp_path, monkeypatch, leaf, value):
    forbid_computation(monkeypatch)
    doc = bundled_scenario()
    set_at(doc, leaf[0], HUGE[value])
    _check(tmp_path, doc, _last_key(leaf[0]))


#: Where a giant integer literal is put: (pattern of the value to replace, what replaces it).
GIANT_PLACES = {
    "trajectory.a[0]": (r"(?m)^a = \[[^,]+", "a = [{v}"),
    "pretrain.seed": (r"(?m)^seed = \S+", "seed = {v}"),
    "sfc.joints.output[1]": (r"(?m)^(output = \[[^,]+, )[^,]+", r"\g<1>{v}"),
}


@pytest.mark.parametrize(
    "literal", ["1" + "0" * 5000, "0x" + "f" * 5000, "0o" + "7" * 3000, "0b" + "1" * 70]
)
@pytest.mark.parametrize("place", sorted(GIANT_PLACES))
def test_integers_too_long_to_print(tmp_path, monkeypatch, literal, place):
    """Python cannot even print an integer of more than 4300 digits (tomllib cannot read one in
    decimal): refused in one short line all the same."""
    forbid_computation(monkeypatch)
    pattern, replacement = GIANT_PLACES[place]
    text = bundled_scenario_text()
    new = re.sub(pattern, replacement.replace("{v}", literal), text, count=1)
    assert new != text
    line = _check(tmp_path, new, "; limit: ")
    assert len(line) < 400


@pytest.mark.parametrize("value", ["1e12", "-1e12", "1e-12", "0.0", "0"])
def test_numbers_at_the_magnitude_limits_are_accepted(tmp_path, monkeypatch, value):
    forbid_computation(monkeypatch)
    doc = bundled_scenario()
    doc["trajectory"]["c"][0] = float(value) if "." in value or "e" in value else int(value)
    path = write_scenario(tmp_path, dumps(doc))
    assert run_cli(["check", "--scenario", path]).rc == "computation"


@pytest.mark.parametrize("key", ["w", "d", "c", "b", "a"])
@pytest.mark.parametrize("value", [1e300, 1e200, 1e100, 1e30, 1e16])
def test_trajectory_magnitudes_that_overflow_are_refused_before_computation(
    tmp_path, monkeypatch, key, value
):
    """Issue 13: w = [1e300, ...] and d = [1e300, ...] overflowed after seconds of computation;
    c = [1e300, 125] gave a certified NaN (the magnitude limit now refuses them at load)."""
    forbid_computation(monkeypatch)
    doc = bundled_scenario()
    doc["trajectory"][key][0] = value
    _check(tmp_path, doc, f"trajectory.{key}[0]", "; limit: ")


@pytest.mark.parametrize("value", sorted(HUGE))
@pytest.mark.parametrize(
    "argv",
    [["model", "--q", "0", "{v}"], ["bounds", "--rel-tol={v}"], ["bounds", "--budget={v}"]],
    ids=["model-q", "bounds-rel-tol", "bounds-budget"],
)
def test_a_huge_number_on_the_command_line(monkeypatch, argv, value):
    """Refused in one line, or (a finite angle of 1e300 rad, a budget of 1e300 s) accepted;
    never a traceback. Integers beyond the float range are always refused."""
    forbid_computation(monkeypatch)
    v = HUGE[value]
    if argv[0] == "model" and value == "neg_float1e300":
        pytest.skip("argparse reads -1e+300 after --q as an option (its documented rule)")
    run = run_cli([a.format(v=str(v) if isinstance(v, int) else repr(v)) for a in argv])
    if (isinstance(v, int) and abs(v) > 1.8e308) or run.rc not in (0, "computation"):
        assert_one_line_error(run, argv[1].split("=")[0].split()[0])


# -- nesting
# ---------------------------------------------------------------------------------
def _nested(form: str, depth: int) -> str:
    if form == "inline_array":
        return "x = " + "[" * depth + "1" + "]" * depth + "\n"
    if form == "inline_table":
        return "x = " + "{a = " * depth + "1" + "}" * depth + "\n"
    if form == "mixed":
        return "x = " + "[{a = " * depth + "1" + "}]" * depth + "\n"
    if form == "header":
        return "[" + ".".join(["x"] * depth) + "]\nv = 1\n"
    if form == "array_of_tables":
        return "[[" + ".".join(["x"] * depth) + "]]\nv = 1\n"
    if form == "dotted_key":
        return ".".join(["x"] * depth) + " = 1\n"
    raise AssertionError(form)


FORMS = ["inline_array", "inline_table", "mixed", "header", "array_of_tables", "dotted_key"]


@pytest.mark.parametrize("form", FORMS)
@pytest.mark.parametrize("depth", [65, 300, 3000, 5000])
def test_deep_nesting_is_refused_with_the_limit(tmp_path, monkeypatch, form, depth):
    forbid_computation(monkeypatch)
    text = bundled_scenario_text() + "\n" + _nested(form, depth)
    if form in ("inline_array", "inline_table", "mixed", "dotted_key"):  # a top-level key
        text = _nested(form, depth) + text
    _check(tmp_path, text, "nested", "; limit: ")


def test_a_deep_table_message_stays_short(tmp_path, monkeypatch):
    forbid_computation(monkeypatch)
    text = bundled_scenario_text() + "\n" + _nested("header", 3000)
    line = _check(tmp_path, text, "nested 3000 levels deep", "limit: tables and arrays nest")
    assert len(line) < 400


def test_nesting_up_to_the_limit_is_read(tmp_path, monkeypatch):
    """The document is level 0, ``x = [...]`` level 1: 32 brackets are read, 33 refused."""
    from sfc_verify.scenario.load import MAX_NESTING

    forbid_computation(monkeypatch)

    def text(depth: int) -> str:
        return "x = " + "[" * depth + "1" + "]" * depth + "\n" + bundled_scenario_text()

    assert "; limit: " not in _check(tmp_path, text(MAX_NESTING), "unknown key")
    _check(tmp_path, text(MAX_NESTING + 1), f"nested {MAX_NESTING + 1} levels deep", "; limit: ")


@pytest.mark.parametrize("form", FORMS)
def test_moderate_nesting_is_judged_by_its_content(tmp_path, monkeypatch, form):
    """Depth 10 is within the limit: the file is refused for its unknown key, not its depth."""
    forbid_computation(monkeypatch)
    text = bundled_scenario_text() + "\n" + _nested(form, 10)
    if form in ("inline_array", "inline_table", "mixed", "dotted_key"):
        text = _nested(form, 10) + text
    line = _check(tmp_path, text, "unknown key")
    assert "; limit: " not in line


# -- size and kind of file
# ---------------------------------------------------------------------------------
def test_a_huge_file_is_refused_without_being_parsed(tmp_path, monkeypatch):
    forbid_computation(monkeypatch)
    text = bundled_scenario_text() + ("# padding " + "x" * 90 + "\n") * 200_000  # 20 MB
    _check(tmp_path, text, "; limit: ", "MiB")


@pytest.mark.parametrize(
    "content",
    ["binary", "utf16", "nul", "bom", "empty", "comments_only", "truncated", "lone_surrogate"],
)
def test_odd_file_contents(tmp_path, monkeypatch, content):
    forbid_computation(monkeypatch)
    base = bundled_scenario_text()
    path = tmp_path / "scenario.toml"
    data = {
        "binary": bytes(range(256)) * 10,
        "utf16": base.encode("utf-16"),
        "nul": base.encode() + b"\x00\n",
        "bom": b"\xef\xbb\xbf" + base.encode(),
        "empty": b"",
        "comments_only": b"# nothing\n# here\n",
        "truncated": base.encode()[: len(base) // 2],
        "lone_surrogate": base.encode() + b'\nx = "\xed\xa0\x80"\n',
    }[content]
    path.write_bytes(data)
    assert_one_line_error(run_cli(["check", "--scenario", path]), str(path))


@pytest.mark.parametrize("kind", ["directory", "fifo", "dev_zero", "symlink_loop", "dangling"])
def test_odd_scenario_paths(tmp_path, monkeypatch, kind):
    forbid_computation(monkeypatch)
    path = tmp_path / "scenario.toml"
    if kind == "directory":
        path.mkdir()
    elif kind == "fifo":
        os.mkfifo(path)
    elif kind == "dev_zero":
        path = "/dev/zero"
    elif kind == "symlink_loop":
        path.symlink_to(path)
    else:
        path.symlink_to(tmp_path / "nowhere.toml")
    assert_one_line_error(run_cli(["check", "--scenario", path]))


def test_crlf_line_endings_are_accepted(tmp_path, monkeypatch):
    forbid_computation(monkeypatch)
    path = tmp_path / "crlf.toml"
    path.write_bytes(bundled_scenario_text().replace("\n", "\r\n").encode())
    assert run_cli(["check", "--scenario", path]).rc == "computation"


@pytest.mark.parametrize("leaf", INT_LEAVES, ids=[path_id(p) for p, _ in INT_LEAVES])
def test_integer_fields_refuse_floats_and_negative_huge_values(tmp_path, monkeypatch, leaf):
    forbid_computation(monkeypatch)
    doc = copy.deepcopy(bundled_scenario())
    set_at(doc, leaf[0], -(2**70))
    _check(tmp_path, doc, _last_key(leaf[0]))


@pytest.mark.parametrize("kind", ["self_containing", "huge_int", "deep"])
def test_tables_given_as_dicts_get_the_same_limits(tmp_path, kind):
    """The Python API may hand over a dict instead of a file: the structure limits apply too (a
    dict that contains itself ends at the depth limit instead of looping)."""
    from sfc_verify.errors import LimitError
    from sfc_verify.scenario.load import scenario_from_table

    doc = bundled_scenario()
    if kind == "self_containing":
        doc["x"] = {}
        doc["x"]["y"] = doc["x"]
    elif kind == "huge_int":
        doc["trajectory"]["a"][0] = 10**400
    else:
        deep: list = []
        doc["x"] = deep
        for _ in range(100):
            deep.append([])
            deep = deep[0]
    with pytest.raises(LimitError):
        scenario_from_table(doc, tmp_path / "api.toml")
