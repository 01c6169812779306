"""Signals sent to a real ``sfc-verify report`` at each stage (start-up, analysis, writing):
Ctrl-C exits 130 with "interrupted", SIGTERM 143 with "terminated", both after removing what
the run had started; SIGKILL leaves the previous report intact and its leftovers are removed by
the next run. Subprocesses of about 8 s each: slow.
"""

from __future__ import annotations

import signal
import subprocess
import threading
import time
from pathlib import Path

import pytest
from hostile.hostile_support import (
    cli_command,
    cli_env,
    hidden_leftovers,
    run_cli,
    serve_verification,
    tree,
)

from sfc_verify.report.render import REPORT_FILES


def _previous_report(out: Path) -> dict[str, bytes]:
    (out / "figures").mkdir(parents=True)
    for name in REPORT_FILES:
        (out / name).write_text(f"previous {name}\n")
    (out / "figures" / "sim_error_joint1.png").write_bytes(b"\x89PNG previous")
    return tree(out)


class _Reader(threading.Thread):
    """Collects a pipe's lines as they come."""

    def __init__(self, pipe):
        super().__init__(daemon=True)
        self.pipe, self.lines = pipe, []

    def run(self):
        for line in self.pipe:
            self.lines.append(line)


def _wait(predicate, timeout: float) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if predicate():
            return True
        time.sleep(0.005)
    return False


@pytest.mark.slow
@pytest.mark.parametrize("stage", ["start-up", "analysis", "writing"])
@pytest.mark.parametrize("sig", ["SIGINT", "SIGTERM", "SIGKILL"])
def test_a_signal_at_each_stage_of_a_report(tmp_path, monkeypatch, verification, stage, sig):
    out = tmp_path / "rep"
    old = _previous_report(out)
    proc = subprocess.Popen(
        cli_command("report", "--no-simulate", "--no-certify", "--out", out),
        cwd=tmp_path,
        env=cli_env(),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    err = _Reader(proc.stderr)
    err.start()
    try:
        if stage == "start-up":
            time.sleep(0.3)
        elif stage == "analysis":
            assert _wait(lambda: any("robot constants" in x for x in err.lines), 120)
        else:  # the report is being built beside the target
            assert _wait(lambda: any(".new." in n for n in hidden_leftovers(tmp_path)), 120)
        proc.send_signal(getattr(signal, sig))
        proc.wait(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    err.join(timeout=10)
    stderr = "".join(err.lines)
    assert "Traceback" not in stderr
    if proc.returncode == 0:  # it finished before the signal took effect: the new report
        assert tree(out) != old and not hidden_leftovers(tmp_path)
        return
    assert tree(out) == old  # the previous report, untouched
    if sig == "SIGKILL":
        assert proc.returncode == -signal.SIGKILL
        serve_verification(monkeypatch, verification)  # the next run: fast, same code path
        assert run_cli(["report", "--no-simulate", "--out", out]).rc == 0
        assert tree(out) != old
    else:
        code, word = {"SIGINT": (130, "interrupted"), "SIGTERM": (143, "terminated")}[sig]
        # A Ctrl-C inside an extension's start-up code (run by PyRun_String during the imports)
        # makes CPython end by re-sending SIGINT to itself after main() returned 130: the shell
        # shows 130 either way.
        codes = (code, -signal.SIGINT) if sig == "SIGINT" and stage == "start-up" else (code,)
        assert proc.returncode in codes, stderr
        assert stderr.splitlines()[-1] == f"sfc-verify: {word}"  # after progress and warnings
    assert hidden_leftovers(tmp_path) == []
    assert sorted(p.name for p in tmp_path.iterdir()) == ["rep"]


@pytest.mark.slow
def test_two_reports_into_one_folder_at_once(tmp_path):
    """Two real runs racing for the same --out: both succeed, the folder ends as one complete
    report (the last swap wins), nothing is left beside it."""
    out = tmp_path / "rep"
    _previous_report(out)
    procs = [
        subprocess.Popen(
            cli_command("report", "--no-simulate", "--no-certify", "--out", out),
            cwd=tmp_path,
            env=cli_env(),
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        for _ in range(2)
    ]
    results = [p.communicate(timeout=300) for p in procs]
    assert [p.returncode for p in procs] == [0, 0], [e for _, e in results]
    files = tree(out)
    assert "figures/sim_error_joint1.png" not in files  # nothing of the previous report
    assert {"sfc-verify-report.md", "sfc-verify-report.tex", "sfc-verify-report.json"} <= set(files)
    import json

    json.loads(files["sfc-verify-report.json"])
    assert hidden_leftovers(tmp_path) == []
