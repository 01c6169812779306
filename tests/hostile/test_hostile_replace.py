"""Reports replaced atomically (issue 13): after a failure, an interrupt or a kill at any moment
the target holds the previous complete report or the new one, never a mix; no stale file of a
previous report survives a new one; the leftovers of a killed run are removed by the next run.

The kill tests run ``kill_driver.py`` in a subprocess, which kills the writer before each of its
file-system operations in turn (every creation, write, rename, exchange, removal).
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import signal
import subprocess
import sys
import threading
from pathlib import Path

import pytest
from hostile.hostile_support import (
    assert_one_line_error,
    cli_env,
    hidden_leftovers,
    run_cli,
    serve_verification,
    substitute,
    tree,
    unwarned,
)

from sfc_verify import outdir
from sfc_verify.errors import InputError
from sfc_verify.outdir import atomic_file, remove_leftovers, replacing_dir
from sfc_verify.report import render
from sfc_verify.report.render import REPORT_FILES, REPORT_STEM

DRIVER = Path(__file__).with_name("kill_driver.py")


def _previous_full_report(out: Path) -> dict[str, bytes]:
    """A previous report with a PDF and simulation figures (which a --no-simulate report lacks)."""
    (out / "figures").mkdir(parents=True)
    for name in REPORT_FILES:
        (out / name).write_text(f"old {name}\n")
    for fig in ("lambda_M", "sfc_surfaces", "sim_error_joint1", "sim_torque_joint2"):
        (out / "figures" / f"{fig}.png").write_bytes(b"\x89PNG old " + fig.encode())
    return tree(out)


# -- stale files, targets, failures (in-process, one real verification)
# ---------------------------------------------------------------------------------
def test_no_simulate_report_over_a_full_one_keeps_nothing_stale(
    tmp_path, monkeypatch, verification
):
    serve_verification(monkeypatch, verification)
    out = tmp_path / "rep"
    old = _previous_full_report(out)
    run = run_cli(["report", "--no-simulate", "--out", out])
    assert run.rc == 0, run.err
    new = tree(out)
    assert not any(name.startswith("figures/sim_") for name in new)  # issue 13: kept sim_*.png
    assert f"{REPORT_STEM}.pdf" not in new
    assert {f"{REPORT_STEM}.md", f"{REPORT_STEM}.tex", f"{REPORT_STEM}.json"} <= set(new)
    assert all(new[k] != old.get(k) for k in new)
    assert hidden_leftovers(tmp_path) == []
    json.loads(new[f"{REPORT_STEM}.json"])  # complete
    assert sorted(p.name for p in tmp_path.iterdir()) == ["rep"]


def test_report_into_a_new_nested_folder_and_through_a_symlink(tmp_path, monkeypatch, verification):
    serve_verification(monkeypatch, verification)
    assert run_cli(["report", "--out", tmp_path / "a" / "b" / "rep"]).rc == 0
    assert (tmp_path / "a" / "b" / "rep" / f"{REPORT_STEM}.md").is_file()
    (tmp_path / "real").mkdir()
    (tmp_path / "link").symlink_to(tmp_path / "real")
    run = run_cli(["report", "--out", tmp_path / "link"])
    assert run.rc == 0, run.err
    assert (tmp_path / "link").is_symlink()  # the folder it points to was replaced, not the link
    assert (tmp_path / "real" / f"{REPORT_STEM}.md").is_file()
    assert hidden_leftovers(tmp_path) == [] and hidden_leftovers(tmp_path / "a" / "b") == []


def test_the_folder_mode_is_kept(tmp_path, monkeypatch, verification):
    serve_verification(monkeypatch, verification)
    out = tmp_path / "rep"
    out.mkdir()
    out.chmod(0o750)
    assert run_cli(["report", "--out", out]).rc == 0
    assert (out.stat().st_mode & 0o777) == 0o750


def _fail_in_build(monkeypatch, exc: BaseException | int):
    """Make the figures stage write a partial file and then fail with ``exc`` (or send the signal
    ``exc`` to this process)."""
    real = render.make_figures

    def failing(verification, folder):  # a figure written, then the failure
        (folder / "figures").mkdir()
        (folder / "figures" / "lambda_M.png").write_bytes(b"\x89PNG")
        (folder / "partial.md").write_text("half")
        if isinstance(exc, int):
            os.kill(os.getpid(), exc)
            raise AssertionError("the signal did not interrupt")
        raise exc

    substitute(monkeypatch, real, failing)


@pytest.mark.parametrize("previous", [True, False])
@pytest.mark.parametrize(
    "failure",
    ["pdf", "error", "keyboard", "sigint", "sigterm"],
)
def test_a_failed_or_interrupted_write_leaves_the_target_as_it_was(
    tmp_path, monkeypatch, verification, previous, failure
):
    serve_verification(monkeypatch, verification)
    out = tmp_path / "x" / "y" / "rep"
    old = _previous_full_report(out) if previous else {}
    before = sorted(p.name for p in tmp_path.iterdir())
    if failure == "pdf":  # pdflatex missing or failing: exit 3

        def no_pdf(path):
            path.with_suffix(".pdf").write_bytes(b"%PDF-half")
            raise RuntimeError("pdflatex failed (simulated)")

        substitute(monkeypatch, render.compile_pdf, no_pdf)
        run = run_cli(["report", "--pdf", "--out", out])
        assert run.rc == 3
    elif failure == "error":  # the disk fills up
        _fail_in_build(monkeypatch, OSError(28, "No space left on device"))
        run = run_cli(["report", "--out", out])
        assert_one_line_error(run, "--out", "No space left on device", "left as it was")
    else:
        exc = {
            "keyboard": KeyboardInterrupt(),
            "sigint": signal.SIGINT,
            "sigterm": signal.SIGTERM,
        }[failure]
        _fail_in_build(monkeypatch, exc)
        run = run_cli(["report", "--out", out])
        expected = (
            (143, "sfc-verify: terminated")
            if failure == "sigterm"
            else (130, "sfc-verify: interrupted")
        )
        assert (run.rc, unwarned(run.err)[-1]) == expected
    assert tree(out) == old
    if previous:
        assert hidden_leftovers(out.parent) == []
    else:  # nothing created at all, not even the parents
        assert sorted(p.name for p in tmp_path.iterdir()) == before


@pytest.mark.parametrize("change", ["file_added", "replaced_by_file"])
def test_a_folder_changed_during_the_run_is_not_swapped_away(
    tmp_path, monkeypatch, verification, change
):
    """A user's file put into --out while the report is built is never removed by the swap."""
    serve_verification(monkeypatch, verification)
    out = tmp_path / "rep"
    _previous_full_report(out)
    real = render.make_figures

    def meanwhile(v, folder):
        if change == "file_added":
            (out / "notes.txt").write_text("mine")
        else:
            shutil.rmtree(out)
            out.write_text("mine")
        return real(v, folder)

    substitute(monkeypatch, real, meanwhile)
    before = tree(out) if out.is_dir() else None
    assert_one_line_error(run_cli(["report", "--out", out]), "--out", "during the run")
    if change == "file_added":
        assert tree(out) == {**before, "notes.txt": b"mine"}  # the previous report, and the file
    else:
        assert out.read_text() == "mine"
    assert hidden_leftovers(tmp_path) == []


def test_interrupt_in_the_analysis_exits_130_and_writes_nothing(tmp_path, monkeypatch):
    from hostile.hostile_support import verify_function

    def interrupted(*_a, **_k):
        raise KeyboardInterrupt

    substitute(monkeypatch, verify_function(), interrupted)
    run = run_cli(["report", "--out", tmp_path / "rep"])
    assert run.rc == 130 and unwarned(run.err) == ["sfc-verify: interrupted"]
    assert list(tmp_path.iterdir()) == []


# -- leftovers of killed runs
# ---------------------------------------------------------------------------------
_HOLD = """
import fcntl, os, sys, time
fd = os.open(sys.argv[1], os.O_RDONLY)
fcntl.flock(fd, fcntl.LOCK_EX)
print("locked", flush=True)
time.sleep(120)
"""


def test_the_next_run_removes_leftovers_of_killed_runs_only(tmp_path, monkeypatch, verification):
    serve_verification(monkeypatch, verification)
    out = tmp_path / "rep"
    _previous_full_report(out)
    dead = [
        tmp_path / ".sfc-verify-rep.new.dead1",  # a killed build
        tmp_path / ".sfc-verify-other.new.dead2",  # a killed build of another folder
        tmp_path / ".sfc-verify-probe-dead3",  # a killed write probe
        tmp_path / ".sfc-verify-a1b2c3",  # the temporary folder of an earlier version
    ]
    for d in dead:
        (d / "figures").mkdir(parents=True)
        (d / "figures" / "x.png").write_bytes(b"partial")
    alive = tmp_path / ".sfc-verify-rep.new.alive"
    alive.mkdir()
    (alive / "x").write_text("in progress")
    holder = subprocess.Popen(
        [sys.executable, "-c", _HOLD, str(alive)], stdout=subprocess.PIPE, text=True
    )
    try:
        assert holder.stdout.readline().strip() == "locked"
        assert run_cli(["report", "--no-simulate", "--out", out]).rc == 0
        assert hidden_leftovers(tmp_path) == [alive.name]  # a run in progress is left alone
        assert (alive / "x").read_text() == "in progress"
    finally:
        holder.kill()
        holder.wait()
    assert remove_leftovers(tmp_path) == [alive]
    assert hidden_leftovers(tmp_path) == []


def test_a_previous_report_set_aside_by_a_killed_fallback_run_is_put_back(tmp_path):
    """A kill between the two renames of the fallback leaves no target; the next run restores it."""
    aside = tmp_path / ".sfc-verify-rep.old.x1"
    old = _previous_full_report(aside)
    (tmp_path / ".sfc-verify-rep.new.x2").mkdir()  # the complete new build, never swapped in
    remove_leftovers(tmp_path)
    assert tree(tmp_path / "rep") == old
    assert hidden_leftovers(tmp_path) == []


def test_fallback_without_atomic_exchange_replaces_too(tmp_path, monkeypatch, verification):
    serve_verification(monkeypatch, verification)
    monkeypatch.setattr(outdir, "_exchange", lambda a, b: False)
    out = tmp_path / "rep"
    _previous_full_report(out)
    assert run_cli(["report", "--no-simulate", "--out", out]).rc == 0
    assert not any(k.startswith("figures/sim_") for k in tree(out))
    assert hidden_leftovers(tmp_path) == []


def test_the_exchange_is_atomic_on_this_file_system(tmp_path):
    (tmp_path / "a").mkdir()
    (tmp_path / "a" / "f").write_text("a")
    (tmp_path / "b").mkdir()
    assert outdir._exchange(tmp_path / "a", tmp_path / "b")
    assert (tmp_path / "b" / "f").read_text() == "a" and not (tmp_path / "a" / "f").exists()


# -- concurrent writers
# ---------------------------------------------------------------------------------
def test_concurrent_writers_leave_one_complete_result(tmp_path):
    target = tmp_path / "rep"
    barrier = threading.Barrier(4)
    errors = []

    def writer(i: int) -> None:
        try:
            with replacing_dir(target) as build:
                barrier.wait(timeout=30)
                for j in range(20):
                    (build / f"f{j}").write_text(f"writer {i}")
        except BaseException as exc:  # pragma: no cover
            errors.append(exc)

    threads = [threading.Thread(target=writer, args=(i,)) for i in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert errors == []
    files = tree(target)
    assert len(files) == 20 and len(set(files.values())) == 1  # one writer's complete result
    assert hidden_leftovers(tmp_path) == []


# -- a kill before every file-system operation
# ---------------------------------------------------------------------------------
def _driver(writer: str, target: Path, ks: str, mode: str, template: Path | None) -> list[dict]:
    args = [sys.executable, str(DRIVER), writer, str(target), ks, mode]
    if template is not None:
        args.append(str(template))
    proc = subprocess.run(args, capture_output=True, text=True, env=cli_env(), timeout=900)
    assert proc.returncode == 0, proc.stderr
    line = next(x for x in proc.stdout.splitlines() if x.startswith("RESULTS "))
    return json.loads(line[len("RESULTS ") :])


def _check_crash_results(rows: list[dict], old: dict, mode: str) -> None:
    """rows[0]: the run without a kill (its files are the new result); then one row per kill."""
    clean, kills = rows[0], rows[1:]
    assert clean["k"] == 0 and clean["exit"] == 0 and clean["hidden"] == []
    new = clean["files"]
    assert new and new != old
    for r in kills:
        assert r["killed"], f"k={r['k']}: the kill point was not reached"
        # right after the kill: the previous or the new complete result, never a mix (the
        # fallback has one instant between its two renames without a target: repaired next)
        allowed = (old, new, {}) if mode == "fallback" else (old, new)
        assert r["files"] in allowed, f"k={r['k']}: a mix of files: {sorted(r['files'])}"
        # after the next run's tidying (before it writes): the same, and no leftovers
        assert r["files_after"] in (old, new), f"k={r['k']}: {sorted(r['files_after'])}"
        assert r["hidden_after"] == [], f"k={r['k']}: leftovers {r['hidden_after']}"
    assert kills[-1]["files"] == new  # killed before its last operation: the new one is in place


@pytest.mark.parametrize("mode", ["exchange", "fallback"])
@pytest.mark.parametrize("previous", [True, False])
def test_a_kill_before_any_operation_leaves_old_or_new(tmp_path, record_property, mode, previous):
    template = tmp_path / "template"
    old = _previous_full_report(template) if previous else {}
    old = {k: hashlib.sha256(v).hexdigest() for k, v in old.items()}
    work = tmp_path / "work"
    work.mkdir()
    rows = _driver("synthetic", work / "rep", "all", mode, template if previous else None)
    ops = rows[0]["ops"]
    assert len(rows) == ops + 1 and ops >= 20  # every operation was a kill point
    _check_crash_results(rows, old, mode)
    record_property("kill_points", ops)


@pytest.mark.parametrize("previous", [True, False])
def test_a_kill_before_any_operation_of_a_single_file_write(tmp_path, record_property, previous):
    """``atomic_file`` (the PNGs of ``sfc --plot`` and ``simulate --plots``)."""
    template = tmp_path / "old.png"
    template.write_bytes(b"old picture")
    old = {".": hashlib.sha256(b"old picture").hexdigest()} if previous else {}
    work = tmp_path / "work"
    work.mkdir()
    rows = _driver("file", work / "plot.png", "all", "exchange", template if previous else None)
    assert rows[0]["ops"] >= 5
    _check_crash_results(rows, old, "exchange")
    record_property("kill_points", len(rows) - 1)


# -- single files
# ---------------------------------------------------------------------------------
def test_atomic_file_replaces_or_leaves_the_file(tmp_path):
    target = tmp_path / "plots" / "p.png"
    with atomic_file(target) as tmp:
        assert tmp.name == "p.png" and tmp.parent != target.parent
        tmp.write_bytes(b"one")
    assert target.read_bytes() == b"one"
    for exc in (RuntimeError("boom"), KeyboardInterrupt()):
        with pytest.raises(type(exc)), atomic_file(target) as tmp:
            tmp.write_bytes(b"half")
            raise exc
        assert target.read_bytes() == b"one"
    assert sorted(p.name for p in target.parent.iterdir()) == ["p.png"]
    link = tmp_path / "link.png"
    link.symlink_to(target)
    with atomic_file(link) as tmp:
        tmp.write_bytes(b"two")
    assert link.is_symlink() and target.read_bytes() == b"two"


def test_atomic_file_creates_no_folder_when_it_fails(tmp_path):
    with pytest.raises(RuntimeError), atomic_file(tmp_path / "a" / "b" / "p.png") as tmp:
        tmp.write_bytes(b"x")
        raise RuntimeError
    assert list(tmp_path.iterdir()) == []


def test_atomic_file_refuses_a_folder_in_the_way(tmp_path):
    (tmp_path / "p.png").mkdir()
    with pytest.raises(InputError, match="is a folder"), atomic_file(tmp_path / "p.png"):
        pass


@pytest.mark.slow
def test_kills_during_the_real_report_writer(tmp_path, record_property):
    """The real writer (figures, Markdown, LaTeX, JSON) killed before every 12th of its
    operations and before each of the last 10 (about 15 kills, 1-2 s each)."""
    mode = "exchange"
    template = tmp_path / "template"
    old = {k: hashlib.sha256(v).hexdigest() for k, v in _previous_full_report(template).items()}
    work = tmp_path / "work"
    work.mkdir()
    rows = _driver("report", work / "rep", "sample", mode, template)
    assert rows[0]["ops"] > 30 and len(rows) > 12
    _check_crash_results(rows, old, mode)
    record_property("kill_points", len(rows) - 1)


_FAKE_PDFLATEX = {
    "error": "printf 'This is pdfTeX\\n! Undefined control sequence.\\nl.16 \\\\maketitle\\n'; "
    "printf '\\377\\376 not UTF-8\\n'; exit 1",
    "silent": "exit 1",
    "hang": "sleep 30",
}


@pytest.mark.parametrize("kind", sorted(_FAKE_PDFLATEX))
def test_a_failing_pdflatex_is_one_line_exit_3_and_changes_nothing(
    tmp_path, monkeypatch, verification, kind
):
    serve_verification(monkeypatch, verification)
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    fake = bin_dir / "pdflatex"
    fake.write_text("#!/bin/sh\n" + _FAKE_PDFLATEX[kind] + "\n")
    fake.chmod(0o755)
    monkeypatch.setenv("PATH", f"{bin_dir}{os.pathsep}{os.environ['PATH']}")
    monkeypatch.setattr(render, "PDFLATEX_TIMEOUT_S", 1)
    out = tmp_path / "rep"
    old = _previous_full_report(out)
    run = run_cli(["report", "--pdf", "--out", out])
    assert run.rc == 3
    lines = unwarned(run.err)
    assert len(lines) == 1 and lines[0].startswith("sfc-verify: error: pdflatex ")
    expected = {
        "error": "Undefined control sequence. (at l.16 \\maketitle)",
        "silent": "no output",
        "hang": "did not finish sfc-verify-report.tex within 1 s",
    }[kind]
    assert expected in lines[0]
    assert tree(out) == old and hidden_leftovers(tmp_path) == []
