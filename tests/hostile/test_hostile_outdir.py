"""Hostile output folders (``report --out``, ``sfc --plot``, ``simulate --plots``): refused up front
with one line and exit 2, before any computation, creating nothing.

Issue 13: a dangling symlink or a symlink loop as ``--out`` passed the check and failed after the
analysis (also ``sfc --plot``); a file named ``figures`` inside ``--out`` likewise; a folder named
``sfc-verify-report.md`` inside ``--out`` got the report written inside it.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from hostile.hostile_support import assert_one_line_error, forbid_computation, run_cli, unwarned

from sfc_verify.report.render import REPORT_FILES

COMMANDS = {
    "report": ["report", "--no-simulate", "--out"],
    "sfc": ["sfc", "--plot"],
    "simulate": ["simulate", "--controller", "pd-ff", "--plots"],
}


def _snapshot(root: Path) -> list[str]:
    return sorted(
        str(p.relative_to(root)) + ("@" if p.is_symlink() else "") for p in root.rglob("*")
    )


def _make(kind: str, root: Path) -> tuple[Path, str]:
    """A hostile output path of ``kind`` under ``root`` and a fragment its message must hold."""
    if kind == "dangling":
        (root / "out").symlink_to(root / "nowhere")
        return root / "out", "dangling symlink"
    if kind == "loop_self":
        (root / "out").symlink_to("out")
        return root / "out", "symlink loop"
    if kind == "loop_pair":
        (root / "a").symlink_to("b")
        (root / "b").symlink_to("a")
        return root / "a", "symlink loop"
    if kind == "dangling_ancestor":
        (root / "link").symlink_to(root / "nowhere")
        return root / "link" / "sub", "dangling symlink"
    if kind == "loop_ancestor":
        (root / "link").symlink_to("link")
        return root / "link" / "sub" / "deeper", "symlink loop"
    if kind == "dotdot_after_symlink":  # link/.. is the link's parent, not root
        (root / "a" / "b").mkdir(parents=True)
        (root / "link").symlink_to(root / "a" / "b")
        (root / "a" / "dang").symlink_to(root / "nowhere")
        return root / "link" / ".." / "dang" / "x", "dangling symlink"
    if kind == "symlink_to_file":
        (root / "f").write_text("x")
        (root / "out").symlink_to(root / "f")
        return root / "out", "is a file"
    if kind == "file":
        (root / "out").write_text("x")
        return root / "out", "is a file"
    if kind == "file_ancestor":
        (root / "f").write_text("x")
        return root / "f" / "sub", "is a file"
    raise AssertionError(kind)


KINDS = [
    "dangling",
    "loop_self",
    "loop_pair",
    "dangling_ancestor",
    "loop_ancestor",
    "dotdot_after_symlink",
    "symlink_to_file",
    "file",
    "file_ancestor",
]


@pytest.mark.parametrize("command", sorted(COMMANDS))
@pytest.mark.parametrize("kind", KINDS)
def test_bad_output_path_is_refused_up_front(tmp_path, monkeypatch, command, kind):
    forbid_computation(monkeypatch)
    out, fragment = _make(kind, tmp_path)
    before = _snapshot(tmp_path)
    run = run_cli([*COMMANDS[command], out])
    option = COMMANDS[command][-1]
    assert_one_line_error(run, option, fragment)
    assert _snapshot(tmp_path) == before  # nothing created, nothing removed


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_unwritable_place_is_refused(monkeypatch, command):
    forbid_computation(monkeypatch)
    assert_one_line_error(run_cli([*COMMANDS[command], "/proc/sfc-verify-x"]), "cannot be written")


def _report_folder(root: Path) -> Path:
    out = root / "rep"
    (out / "figures").mkdir(parents=True)
    for name in REPORT_FILES:
        (out / name).write_text("old")
    (out / "figures" / "sim_error_joint1.png").write_bytes(b"\x89PNG old")
    return out


def _report_kind(kind: str, root: Path) -> tuple[Path, str]:
    out = _report_folder(root)
    if kind == "figures_file":
        for p in (out / "figures").iterdir():
            p.unlink()
        (out / "figures").rmdir()
        (out / "figures").write_text("x")
        return out, "'figures' in it is not a folder"
    if kind.startswith("dir_named_"):
        name = REPORT_FILES[int(kind[-1])]
        (out / name).unlink()
        (out / name).mkdir()
        return out, f"'{name}' in it is a folder"
    if kind == "foreign_file":
        (out / "notes.txt").write_text("mine")
        return out, "'notes.txt'"
    if kind == "foreign_dir":
        (out / ".git").mkdir()
        return out, "'.git'"
    if kind == "figures_non_png":
        (out / "figures" / "data.csv").write_text("1,2")
        return out, "'figures/data.csv'"
    if kind == "figures_subdir":
        (out / "figures" / "sub").mkdir()
        return out, "'figures/sub'"
    if kind == "figures_symlink":
        (root / "elsewhere").mkdir()
        for p in (out / "figures").iterdir():
            p.unlink()
        (out / "figures").rmdir()
        (out / "figures").symlink_to(root / "elsewhere")
        return out, "'figures' in it is not a folder"
    if kind == "report_file_symlink":
        (root / "target.md").write_text("x")
        (out / REPORT_FILES[0]).unlink()
        (out / REPORT_FILES[0]).symlink_to(root / "target.md")
        return out, "not a regular file"
    if kind == "long_name":
        long = root / ("r" * 220)
        long.mkdir()
        return long, "longer than 200 bytes"
    raise AssertionError(kind)


REPORT_KINDS = [
    "figures_file",
    *(f"dir_named_{i}" for i in range(len(REPORT_FILES))),
    "foreign_file",
    "foreign_dir",
    "figures_non_png",
    "figures_subdir",
    "figures_symlink",
    "report_file_symlink",
    "long_name",
]


@pytest.mark.parametrize("kind", REPORT_KINDS)
def test_report_folder_holding_something_else_is_refused(tmp_path, monkeypatch, kind):
    forbid_computation(monkeypatch)
    out, fragment = _report_kind(kind, tmp_path)
    before = _snapshot(tmp_path)
    line = assert_one_line_error(run_cli(["report", "--no-simulate", "--out", out]), fragment)
    assert "--out" in line
    assert _snapshot(tmp_path) == before


def test_current_folder_as_out_is_refused(tmp_path, monkeypatch):
    forbid_computation(monkeypatch)
    (tmp_path / "rep" / "figures").mkdir(parents=True)
    monkeypatch.chdir(tmp_path / "rep" / "figures")
    for out in (".", "..", str(tmp_path / "rep")):
        assert_one_line_error(
            run_cli(["report", "--no-simulate", "--out", out]),
            "is the current folder or contains it",
        )


def test_mount_point_as_out_is_refused(monkeypatch):
    mount = Path("/dev/shm")
    if not (os.path.ismount(mount) and os.access(mount, os.W_OK)):
        pytest.skip("no writable mount point to try")
    forbid_computation(monkeypatch)
    assert_one_line_error(run_cli(["report", "--no-simulate", "--out", mount]), "mount point")


@pytest.mark.parametrize("kind", ["new", "new_nested", "empty", "previous_report", "symlink_dir"])
def test_good_output_folders_reach_the_analysis(tmp_path, monkeypatch, kind):
    """The checks refuse no legitimate folder: each of these gets as far as the analysis."""
    forbid_computation(monkeypatch)
    out = tmp_path / "out"
    if kind == "new_nested":
        out = tmp_path / "a" / "b" / "c"
    elif kind == "empty":
        out.mkdir()
    elif kind == "previous_report":
        out = _report_folder(tmp_path)
    elif kind == "symlink_dir":
        (tmp_path / "real").mkdir()
        out.symlink_to(tmp_path / "real")
    run = run_cli(["report", "--out", out])
    assert run.rc == "computation", run.err


def test_an_interrupted_sfc_plot_leaves_the_previous_pngs_whole(tmp_path, monkeypatch):
    """``sfc --plot``: a Ctrl-C while a PNG is written leaves the previous PNG as it was and no
    partial or hidden file (each PNG is written beside its place and renamed in)."""
    from matplotlib.figure import Figure

    out = tmp_path / "plots"
    out.mkdir()
    previous = out / "sfc_surface_joint1.png"
    previous.write_bytes(b"\x89PNG previous")
    (out / ".sfc-verify-sfc_surface_joint2.png.new.dead").mkdir()  # a killed run's leftover
    real = Figure.savefig

    def interrupted(self, fname, *a, **k):
        Path(fname).write_bytes(b"\x89PNG half")
        raise KeyboardInterrupt

    monkeypatch.setattr(Figure, "savefig", interrupted)
    run = run_cli(["sfc", "--plot", out])
    assert run.rc == 130 and unwarned(run.err)[-1] == "sfc-verify: interrupted"
    assert sorted(p.name for p in out.iterdir()) == ["sfc_surface_joint1.png"]
    assert previous.read_bytes() == b"\x89PNG previous"
    monkeypatch.setattr(Figure, "savefig", real)
    assert run_cli(["sfc", "--plot", out]).rc == 0
    names = sorted(p.name for p in out.iterdir())
    assert names == ["sfc_surface_joint1.png", "sfc_surface_joint2.png"]
    assert previous.read_bytes().startswith(b"\x89PNG\r\n")


def _needs_sweep():
    from sfc_verify.cli import COMMANDS

    if "sweep" not in COMMANDS:
        pytest.skip("no sweep command in this version")


@pytest.mark.parametrize(
    "kind", ["foreign_file", "figures_file", "dangling", "dir_named_sweep_json"]
)
def test_sweep_out_is_checked_like_a_report_folder(tmp_path, monkeypatch, kind):
    """``sweep --out`` replaces its folder as a whole (like ``report --out``): a folder holding
    anything else, or a bad path, is refused before any run."""
    _needs_sweep()
    forbid_computation(monkeypatch)
    out = tmp_path / "sweep"
    if kind == "dangling":
        out.symlink_to(tmp_path / "nowhere")
    else:
        (out / "figures").mkdir(parents=True)
        (out / "runs.csv").write_text("old")
        if kind == "foreign_file":
            (out / "notes.txt").write_text("mine")
        elif kind == "figures_file":
            (out / "figures").rmdir()
            (out / "figures").write_text("x")
        else:
            (out / "sweep.json").mkdir()
    before = _snapshot(tmp_path)
    run = run_cli(["sweep", "--study", "study_robustness", "--workers", "1", "--out", out])
    assert_one_line_error(run, "--out")
    assert _snapshot(tmp_path) == before
