"""Hostile standard streams: output into a full disk, a reader that goes away, a closed stdout,
an ASCII-only terminal. Never a traceback."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import pytest
from hostile.hostile_support import cli_command, cli_env, unwarned

COMMANDS = [["model", "--json"], ["model"], ["sfc"]]


@pytest.mark.skipif(not Path("/dev/full").exists(), reason="no /dev/full")
@pytest.mark.parametrize("argv", COMMANDS, ids=" ".join)
def test_output_into_a_full_disk(tmp_path, argv):
    with open("/dev/full", "w") as full:
        proc = subprocess.run(
            cli_command(*argv),
            cwd=tmp_path,
            env=cli_env(),
            stdout=full,
            stderr=subprocess.PIPE,
            text=True,
            timeout=120,
        )
    assert proc.returncode == 2
    assert unwarned(proc.stderr) == [
        "sfc-verify: error: writing failed: [Errno 28] No space left on device"
    ]


@pytest.mark.parametrize("argv", COMMANDS, ids=" ".join)
def test_a_reader_that_goes_away(tmp_path, argv):
    """``sfc-verify ... | head -c 10``: a quiet stop, 128 + SIGPIPE."""
    proc = subprocess.Popen(
        cli_command(*argv),
        cwd=tmp_path,
        env=cli_env(),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    assert proc.stdout is not None and proc.stderr is not None
    proc.stdout.read(10)
    proc.stdout.close()  # the reader is gone before the command has written everything
    err = proc.stderr.read().decode()
    proc.wait(timeout=120)
    assert "Traceback" not in err and "Exception ignored" not in err, err
    assert proc.returncode in (0, 141)  # 0: everything fitted in the pipe before the close


def test_a_closed_stdout(tmp_path):
    proc = subprocess.run(
        cli_command("model"),
        cwd=tmp_path,
        env=cli_env(),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        timeout=120,
        preexec_fn=lambda: os.close(1),
    )
    assert proc.returncode == 0 and "Traceback" not in proc.stderr


@pytest.mark.parametrize("command", ["sfc", "check"])
def test_an_ascii_only_terminal(tmp_path, command):
    """Non-ASCII text (the verdict's dash, Greek letters) on a stream that cannot encode it:
    escaped (``check`` ended in a UnicodeEncodeError)."""
    proc = subprocess.run(
        cli_command(command),
        cwd=tmp_path,
        env=cli_env(PYTHONIOENCODING="ascii"),
        capture_output=True,
        timeout=120,
    )
    assert proc.returncode in (0, 1), proc.stderr  # check: 1 = the verdict is not "proven"
    assert b"Traceback" not in proc.stderr
