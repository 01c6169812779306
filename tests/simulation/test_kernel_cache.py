"""The on-disk cache of compiled kernels and weights: keys, hits, corrupt entries, Ctrl-C."""

from __future__ import annotations

import _thread
import contextlib
import os
import shutil
import stat
import threading
import time
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from sfc_verify.simulation import cache as C

GCC = shutil.which("gcc") or shutil.which("cc")
needs_cc = pytest.mark.skipif(GCC is None, reason="no C compiler")
FLAGS = ["-O1"]


def make_fn(scale: float = 2.0):
    x = ca.SX.sym("x", 3)
    return ca.Function("kern", [x], [scale * ca.sin(x)])


def counting_compiler(tmp_path: Path, sleep_s: float = 0.0) -> tuple[str, Path]:
    """A compiler wrapper that logs every call (and optionally sleeps first)."""
    log = tmp_path / "calls.log"
    script = tmp_path / "cc-wrapper"
    script.write_text(
        f'#!/bin/sh\ncase "$1" in --version) exec {GCC} "$@";; esac\necho $$ >> {log}\n'
        + (f"sleep {sleep_s}\n" if sleep_s else "")
        + f'exec {GCC} "$@"\n'
    )
    script.chmod(script.stat().st_mode | stat.S_IEXEC)
    return str(script), log


def calls(log: Path) -> int:
    return len(log.read_text().split()) if log.exists() else 0


def test_cache_root_precedence(monkeypatch, tmp_path):
    monkeypatch.delenv(C.CACHE_ENV, raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert C.cache_root() == tmp_path / "xdg" / "sfc-verify"
    monkeypatch.setenv("XDG_CACHE_HOME", "relative/ignored")
    assert C.cache_root() == Path.home() / ".cache" / "sfc-verify"
    monkeypatch.setenv(C.CACHE_ENV, str(tmp_path / "explicit"))
    assert C.cache_root() == tmp_path / "explicit"


def test_digest_is_canonical_and_sensitive():
    a = {"kp": np.array([225.0, 10.0]), "name": "x", "n": 2, "g": 0.4}
    b = {"g": 0.4, "n": 2, "name": "x", "kp": np.array([225.0, 10.0])}
    assert C.digest(a) == C.digest(b)
    assert C.digest(a) != C.digest({**a, "g": 0.4000000000000001})
    assert C.digest(a) != C.digest({**a, "kp": np.array([225.0, 10.0], dtype=np.float32)})
    assert C.digest(1) != C.digest(1.0) != C.digest("1")
    with pytest.raises(TypeError):
        C.digest(object())


def test_toolchain_keys_the_cpu_only_with_march_native():
    assert C.toolchain(["-O2"], None)["cpu"] is None
    assert C.toolchain(["-O2", "-march=native"], None)["cpu"]


@needs_cc
def test_miss_then_hit_without_building(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    cc, log = counting_compiler(tmp_path)
    cache = C.Cache(tmp_path / "cache")
    fn, info = cache.kernel("key-1", "kern", make_fn, FLAGS, cc)
    assert info.status == "built" and calls(log) == 1
    assert np.allclose(np.array(fn([1, 2, 3])).ravel(), 2 * np.sin([1, 2, 3]))

    def boom():
        raise AssertionError("a hit must not build the graph")

    fn2, info2 = C.Cache(tmp_path / "cache").kernel("key-1", "kern", boom, FLAGS, cc)
    assert info2.status == "hit" and info2.code_key == info.code_key and calls(log) == 1
    assert np.array_equal(np.array(fn2([1, 2, 3])), np.array(fn([1, 2, 3])))
    # other flags: another entry; another build key with the same code: no second compile
    _, info3 = cache.kernel("key-1", "kern", make_fn, ["-O0"], cc)
    assert info3.status == "built" and info3.code_key != info.code_key and calls(log) == 2
    _, info4 = cache.kernel("key-2", "kern", make_fn, FLAGS, cc)
    assert info4.status == "hit (code)" and info4.code_key == info.code_key and calls(log) == 2
    # nothing in the working directory, nothing left in tmp/
    assert sorted(p.name for p in tmp_path.iterdir()) == ["cache", "calls.log", "cc-wrapper"]
    assert list((tmp_path / "cache" / "tmp").iterdir()) == []


@needs_cc
@pytest.mark.parametrize("damage", ["truncate", "flip", "meta", "delete-so"])
def test_corrupt_kernel_is_rebuilt_never_trusted(tmp_path, capsys, damage):
    cc, log = counting_compiler(tmp_path)
    cache = C.Cache(tmp_path / "cache")
    _, info = cache.kernel("k", "kern", make_fn, FLAGS, cc)
    so = Path(info.path)
    meta = so.with_suffix(".json")

    def replace(path, data):  # never modify a loaded library in place (SIGBUS): a new file
        tmp = path.with_suffix(".damaged")
        tmp.write_bytes(data)
        os.replace(tmp, path)

    if damage == "truncate":
        replace(so, so.read_bytes()[:100])
    elif damage == "flip":
        data = bytearray(so.read_bytes())
        data[len(data) // 2] ^= 0xFF
        replace(so, bytes(data))
    elif damage == "meta":
        meta.write_text("{not json")
    else:
        so.unlink()
    capsys.readouterr()
    fn, info2 = C.Cache(tmp_path / "cache").kernel("k", "kern", make_fn, FLAGS, cc)
    assert info2.status == "rebuilt (corrupt entry)" and calls(log) == 2
    assert "corrupt" in capsys.readouterr().err
    assert np.allclose(np.array(fn([0.5, 1, 2])).ravel(), 2 * np.sin([0.5, 1, 2]))
    assert C.Cache(tmp_path / "cache").kernel("k", "kern", make_fn, FLAGS, cc)[1].status == "hit"


@needs_cc
def test_no_cache_and_unwritable_cache_write_nothing(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    cc, log = counting_compiler(tmp_path)
    fn, info = C.Cache(tmp_path / "cache", enabled=False).kernel("k", "kern", make_fn, FLAGS, cc)
    assert info.status.startswith("not cached (disabled") and not (tmp_path / "cache").exists()
    assert np.allclose(np.array(fn([1, 2, 3])).ravel(), 2 * np.sin([1, 2, 3]))
    blocker = tmp_path / "file"
    blocker.write_text("")
    fn, info = C.Cache(blocker / "cache").kernel("k", "kern", make_fn, FLAGS, cc)
    assert "not writable" in info.status and "cannot be written" in capsys.readouterr().err
    assert np.allclose(np.array(fn([1, 2, 3])).ravel(), 2 * np.sin([1, 2, 3]))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["calls.log", "cc-wrapper", "file"]


@needs_cc
def test_ctrl_c_during_compilation_leaves_nothing(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    cc, log = counting_compiler(tmp_path, sleep_s=30)
    cache = C.Cache(tmp_path / "cache")
    timer = threading.Timer(1.0, _thread.interrupt_main)
    timer.start()
    t0 = time.perf_counter()
    with pytest.raises(KeyboardInterrupt):
        cache.kernel("k", "kern", make_fn, FLAGS, cc)
    timer.cancel()
    assert time.perf_counter() - t0 < 10  # the compiler was stopped, not waited for
    pid = int(log.read_text().split()[0])
    time.sleep(0.2)
    with pytest.raises(ProcessLookupError):
        os.kill(pid, 0)
    root = tmp_path / "cache"
    assert list((root / "tmp").iterdir()) == []
    assert list((root / "kernels").iterdir()) == [] and list((root / "index").iterdir()) == []
    assert sorted(p.name for p in tmp_path.iterdir()) == ["cache", "calls.log", "cc-wrapper"]


def test_stale_build_folders_are_removed(tmp_path):
    cache = C.Cache(tmp_path / "cache")
    assert cache.usable
    old = tmp_path / "cache" / "tmp" / "build-old"
    old.mkdir()
    past = time.time() - 2 * C.STALE_TMP_S
    os.utime(old, (past, past))
    young = tmp_path / "cache" / "tmp" / "build-young"
    young.mkdir()
    with cache.build_folder() as f:
        assert f.exists()
    assert not old.exists() and young.exists() and not f.exists()


def test_arrays_hit_and_corrupt(tmp_path, capsys):
    made = []

    def make():
        made.append(1)
        return {"V": np.arange(6.0).reshape(2, 3), "W": np.ones(2)}, {"seed": 0}

    cache = C.Cache(tmp_path / "cache")
    a, rec, st = cache.arrays("w1", make)
    assert st == "computed" and rec == {"seed": 0}
    b, rec2, st2 = C.Cache(tmp_path / "cache").arrays("w1", make)
    assert st2 == "hit" and len(made) == 1 and rec2 == rec
    assert all(np.array_equal(a[k], b[k]) for k in a)
    npz = tmp_path / "cache" / "weights" / "w1.npz"
    npz.write_bytes(npz.read_bytes()[:-10])
    _, _, st3 = C.Cache(tmp_path / "cache").arrays("w1", make)
    assert st3 == "recomputed (corrupt entry)" and len(made) == 2
    assert "corrupt" in capsys.readouterr().err
    _, _, st4 = C.Cache(tmp_path / "cache", enabled=False).arrays("w1", make)
    assert st4 == "not cached" and len(made) == 3


SCRIPT = """
import sys
import casadi as ca
from sfc_verify.simulation import cache as C
x = ca.SX.sym("x", 3)
print("building", flush=True)
make = lambda: ca.Function("kern", [x], [x])  # noqa: E731
C.Cache(sys.argv[1]).kernel("k", "kern", make, ["-O1"], sys.argv[2])
"""


@needs_cc
@pytest.mark.parametrize("sig", ["SIGINT", "SIGKILL"])
def test_interrupted_process_leaves_nothing_in_the_working_directory(tmp_path, sig):
    """A real signal to a separate process (Ctrl-C reaches the whole foreground group)."""
    import signal
    import subprocess
    import sys

    work = tmp_path / "work"
    work.mkdir()
    cc, log = counting_compiler(tmp_path, sleep_s=30)
    env = {**os.environ, "PYTHONPATH": str(Path(C.__file__).resolve().parents[2])}
    proc = subprocess.Popen(
        [sys.executable, "-c", SCRIPT, str(tmp_path / "cache"), cc],
        cwd=work,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        start_new_session=True,
    )
    try:
        assert proc.stdout.readline().strip() == b"building"
        for _ in range(100):  # until the compiler runs
            if calls(log):
                break
            time.sleep(0.05)
        assert calls(log) == 1
        os.killpg(proc.pid, getattr(signal, sig)) if sig == "SIGINT" else proc.kill()
        proc.wait(timeout=20)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert list(work.iterdir()) == []
    assert list((tmp_path / "cache" / "kernels").iterdir()) == []
    if sig == "SIGINT":
        assert proc.returncode != 0 and b"KeyboardInterrupt" in proc.stderr.read()
        assert list((tmp_path / "cache" / "tmp").iterdir()) == []
    else:  # a killed build leaves its folder in the cache's tmp/ (removed once stale)
        with contextlib.suppress(ProcessLookupError):
            os.killpg(int(log.read_text().split()[0]), 9)  # the orphaned compiler's group
