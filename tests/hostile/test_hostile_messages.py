"""Error messages stay on one line whatever the input holds (issue 13: a key or joint name with a
newline spread the error over several lines)."""

from __future__ import annotations

import re
import shutil
import unicodedata

import pytest
from hostile.hostile_support import (
    assert_one_line_error,
    bundled_scenario_text,
    bundled_urdf_text,
    forbid_computation,
    run_cli,
    write_scenario,
)
from hypothesis import given
from hypothesis import strategies as st

from sfc_verify.errors import InputError, LimitError, one_line

#: Characters that end or garble a terminal line, and how they are written in a TOML basic string.
HOSTILE = {
    "newline": ("\n", "\\n"),
    "cr": ("\r", "\\r"),
    "tab": ("\t", "\\t"),
    "escape": ("\x1b[31m", "\\u001b[31m"),
    "nul": ("\x00", "\\u0000"),
    "del": ("\x7f", "\\u007f"),
    "c1": ("\x85", "\\u0085"),
    "line_separator": ("\u2028", "\\u2028"),
    "bidi_override": ("\u202e", "\\u202e"),
}


@given(st.text())
def test_one_line_never_breaks_a_line(text):
    out = one_line(text)
    assert len(out.splitlines()) <= 1
    assert not any(unicodedata.category(c) in {"Cc", "Cf", "Zl", "Zp", "Cs"} for c in out)
    if text.isprintable():
        assert out == text


@given(st.text(), st.text(), st.text())
def test_input_error_is_one_line_and_keeps_its_parts(source, element, problem):
    err = InputError(source, element, problem)
    assert len(str(err).splitlines()) <= 1
    assert (err.source, err.element, err.problem) == (source, element, problem)


def test_limit_error_names_the_limit_and_the_hint():
    err = LimitError("f.toml", "x", "nested 5000 deep", "at most 64 levels", "cannot be raised")
    assert isinstance(err, InputError)
    assert str(err) == "f.toml: x: nested 5000 deep; limit: at most 64 levels (cannot be raised)"


@pytest.mark.parametrize("name", sorted(HOSTILE))
@pytest.mark.parametrize("where", ["top_key", "trajectory_key", "string_value", "urdf_value"])
def test_hostile_characters_in_a_scenario(tmp_path, monkeypatch, name, where):
    forbid_computation(monkeypatch)
    raw, escaped = HOSTILE[name]
    text = bundled_scenario_text()
    if where == "top_key":
        text = text.replace("[robot]", f'"bad{escaped}key" = 1\n[robot]', 1)
    elif where == "trajectory_key":
        text = text.replace('kind = "paper"', f'kind = "paper"\n"bad{escaped}key" = 1', 1)
    elif where == "string_value":
        text = text.replace('kind = "paper"', f'kind = "pa{escaped}per"', 1)
    else:
        text = re.sub(r'(?m)^urdf = ".*?"', lambda _m: f'urdf = "arm{escaped}.urdf"', text, count=1)
        assert f"arm{escaped}.urdf" in text
    line = assert_one_line_error(run_cli(["check", "--scenario", write_scenario(tmp_path, text)]))
    assert raw not in line


@pytest.mark.parametrize("name", ["newline", "cr", "tab"])
def test_hostile_characters_in_a_joint_name(tmp_path, monkeypatch, name):
    """XML carries these three as character references; the joint is refused (prismatic)."""
    forbid_computation(monkeypatch)
    ref = {"newline": "&#10;", "cr": "&#13;", "tab": "&#9;"}[name]
    urdf = bundled_urdf_text().replace(
        'name="joint1" type="continuous"', f'name="j{ref}one" type="prismatic"', 1
    )
    path = tmp_path / "arm.urdf"
    path.write_text(urdf)
    line = assert_one_line_error(run_cli(["model", "--urdf", path]), "prismatic")
    assert HOSTILE[name][0] not in line


@pytest.mark.parametrize("name", ["newline", "cr", "tab", "escape", "line_separator"])
def test_hostile_characters_in_file_names(tmp_path, monkeypatch, name):
    forbid_computation(monkeypatch)
    raw = HOSTILE[name][0]
    scenario = write_scenario(
        tmp_path, bundled_scenario_text() + '\n"x" = 1\n', name=f"bad{raw}name.toml"
    )
    assert_one_line_error(run_cli(["check", "--scenario", scenario]), "unknown key")
    assert_one_line_error(
        run_cli(["check", "--scenario", tmp_path / f"missing{raw}.toml"]), "not found"
    )
    link = tmp_path / f"out{raw}link"
    link.symlink_to(tmp_path / "nowhere")
    assert_one_line_error(run_cli(["report", "--out", link]), "dangling symlink")


@pytest.mark.skipif(shutil.which("pdflatex") is None, reason="pdflatex not installed")
def test_control_characters_in_the_scenario_name_reach_no_report_raw(tmp_path):
    """A name with line breaks, an ANSI escape and LaTeX commands: the PDF is made (it failed
    with a 30-line pdflatex log), the Markdown title stays one line, nothing raw is left."""
    text = bundled_scenario_text()
    text = re.sub(
        r"(?m)^name = .*$",
        lambda _m: r'name = "evil\n\nname\u001b[31m \\input{/etc/passwd} %x"',
        text,
        count=1,
    )
    scenario = write_scenario(tmp_path, text)
    out = tmp_path / "rep"
    run = run_cli(["report", "--no-simulate", "--pdf", "--scenario", scenario, "--out", out])
    assert run.rc == 0, run.err
    md = (out / "sfc-verify-report.md").read_text()
    assert md.splitlines()[0].startswith("# ") and "evil" in md.splitlines()[0]
    assert "\x1b" not in md
    tex = (out / "sfc-verify-report.tex").read_text()
    assert "\x1b" not in tex and "\\input{/etc" not in tex
    assert (out / "sfc-verify-report.pdf").stat().st_size > 1000


@pytest.mark.parametrize("name", ["newline", "cr", "tab"])
def test_warnings_about_a_hostile_joint_name_stay_on_their_lines(tmp_path, monkeypatch, name):
    """A legal arm whose joint 2 is named with a line break, under the bundled scenario without
    its joint-2 override (the URDF's placeholder velocity limit is warned about: a warning names
    the joint). Every line on stderr
    is an ``sfc-verify:`` message, warnings included."""
    from hostile.hostile_support import unwarned

    forbid_computation(monkeypatch)
    ref = {"newline": "&#10;", "cr": "&#13;", "tab": "&#9;"}[name]
    urdf = tmp_path / "arm.urdf"
    urdf.write_text(bundled_urdf_text().replace('name="joint2"', f'name="joint{ref}2"', 1))
    text = re.sub(
        r'(?m)^urdf = ".*?"', lambda _m: f'urdf = "{urdf.as_posix()}"', bundled_scenario_text()
    )
    # without the bundled scenario's override of joint 2 (velocity = "none"), the URDF's
    # placeholder velocity="0" of the renamed joint is warned about: a warning naming it
    text, dropped = re.subn(r"(?m)^\[robot\.joints\.joint2\]\n[^\[]*?\n(?=\[)", "", text)
    assert dropped == 1
    for argv in (
        ["model", "--urdf", urdf],
        ["check", "--scenario", write_scenario(tmp_path, text)],
    ):
        run = run_cli(argv)
        assert run.rc in (0, "computation"), run.err
        unwarned(run.err)  # raises on a line that is not an sfc-verify message (a raw newline)
        if name != "newline":
            assert HOSTILE[name][0] not in run.err
