"""The native toolchain and on-disk cache primitives shared by the compiled simulation kernels
(:mod:`sfc_verify.simulation.cache`) and the compiled interval evaluator of the certified bounds
(:mod:`sfc_verify.bounds.poly.ckernel`): the cache folder, canonical keys, the compiler's and CPU's
identity, atomic writes, file locks, and running the C compiler (stoppable by Ctrl-C).
See :mod:`sfc_verify.simulation.cache` for the layout and the safety rules."""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import hashlib
import json
import math
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

CACHE_ENV = "SFC_VERIFY_CACHE_DIR"
#: Version of the cache layout and key recipe; bumping it invalidates every entry.
LAYOUT = 1


def warn(message: str) -> None:
    """A one-line warning on stderr."""
    print(f"sfc-verify: warning: {message}", file=sys.stderr)


def cache_root() -> Path:
    """The cache folder (not created here)."""
    env = os.environ.get(CACHE_ENV)
    if env:
        return Path(env)
    xdg = os.environ.get("XDG_CACHE_HOME")
    base = Path(xdg) if xdg and Path(xdg).is_absolute() else Path.home() / ".cache"
    return base / "sfc-verify"


# ------------------------------------------------------------------------------------------------
# Keys


def canonical(obj: Any) -> Any:
    """A JSON-able canonical form of ``obj`` (floats by repr, arrays by dtype/shape/bytes)."""
    if isinstance(obj, np.ndarray):
        a = np.ascontiguousarray(obj)
        return {
            "ndarray": str(a.dtype),
            "shape": list(a.shape),
            "sha256": hashlib.sha256(a.tobytes()).hexdigest(),
        }
    if isinstance(obj, np.generic):
        return canonical(obj.item())
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {
            "dataclass": type(obj).__qualname__,
            "fields": {
                f.name: canonical(getattr(obj, f.name))
                for f in dataclasses.fields(obj)
                if f.compare
            },
        }
    if isinstance(obj, dict):
        return {"dict": [[canonical(k), canonical(v)] for k, v in sorted(obj.items(), key=str)]}
    if isinstance(obj, (list, tuple)):
        return [canonical(v) for v in obj]
    if isinstance(obj, float):
        return {"float": repr(obj)} if math.isfinite(obj) else {"float": str(obj)}
    if isinstance(obj, (bool, int, str)) or obj is None:
        return obj
    if isinstance(obj, Path):
        return {"path": str(obj)}
    raise TypeError(f"cannot key a {type(obj).__name__}")


def digest(*parts: Any) -> str:
    """SHA-256 (hex) of the canonical form of ``parts``."""
    text = json.dumps(
        [LAYOUT, *(canonical(p) for p in parts)], sort_keys=True, separators=(",", ":")
    )
    return hashlib.sha256(text.encode()).hexdigest()


@functools.lru_cache(maxsize=32)
def source_digest(*modules: Any) -> str:
    """SHA-256 of the source files of ``modules`` (module objects): part of every build key, so
    a change of the code that builds a kernel (or fits weights) never reuses an old entry (read
    once per process)."""
    h = hashlib.sha256()
    for m in modules:
        path = Path(m.__file__)
        h.update(path.name.encode())
        h.update(path.read_bytes())
    return h.hexdigest()


@functools.lru_cache(maxsize=8)
def compiler_identity(compiler: str) -> dict[str, str]:
    """Resolved path and first line of ``--version`` of a C compiler."""
    real = os.path.realpath(compiler)
    try:
        out = subprocess.run(
            [compiler, "--version"], capture_output=True, text=True, timeout=30, check=False
        ).stdout
        version = out.splitlines()[0] if out else ""
    except (OSError, subprocess.SubprocessError) as exc:
        version = f"unknown ({exc})"
    return {"path": real, "version": version}


@functools.lru_cache(maxsize=1)
def cpu_identity() -> str:
    """What ``-march=native`` depends on: the CPU's model name and feature flags."""
    try:
        info = Path("/proc/cpuinfo").read_text(errors="replace")
    except OSError:
        return f"{platform.machine()} {platform.processor()}"
    keep = []
    for line in info.splitlines():
        name = line.split(":", 1)[0].strip()
        if name in ("vendor_id", "model name", "flags", "Features", "CPU implementer", "CPU part"):
            keep.append(line.strip())
            if len(keep) >= 3 and name in ("flags", "Features"):
                break
    return hashlib.sha256("\n".join(keep).encode()).hexdigest()[:16] + " " + platform.machine()


def toolchain(flags: list[str], compiler: str | None) -> dict[str, Any]:
    """The compiler-side part of every kernel key."""
    import casadi as ca

    return {
        "flags": list(flags),
        "compiler": compiler_identity(compiler) if compiler else None,
        "casadi": str(getattr(ca, "__version__", "unknown")),
        "cpu": cpu_identity() if any("native" in f for f in flags) else None,
    }


# ------------------------------------------------------------------------------------------------
# Files


def sha256_file(path: Path) -> str:
    h = hashlib.sha256()
    with path.open("rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def atomic_write(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file in the same folder and a rename."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def read_json(path: Path) -> dict | None:
    try:
        d = json.loads(path.read_text())
    except (OSError, ValueError, UnicodeDecodeError):
        return None
    return d if isinstance(d, dict) else None


@contextlib.contextmanager
def file_lock(path: Path) -> Iterator[None]:
    """An exclusive advisory lock on ``path`` (no-op where fcntl is unavailable)."""
    try:
        import fcntl
    except ImportError:  # pragma: no cover - not POSIX
        yield
        return
    fh = path.open("a")
    try:
        fcntl.flock(fh, fcntl.LOCK_EX)
        yield
    finally:
        fcntl.flock(fh, fcntl.LOCK_UN)
        fh.close()


# ------------------------------------------------------------------------------------------------
# Compiling


class CompileError(RuntimeError):
    """The C compiler failed on generated code (a bug, or a broken compiler installation)."""


def compile_shared(
    source: Path, output: Path, compiler: str, flags: list[str], timeout_s: float = 3600
) -> None:
    """``compiler flags -fPIC -shared source -o output -lm`` in ``source``'s folder.

    The compiler runs in its own process group and is waited for in short slices, so Ctrl-C
    (KeyboardInterrupt) or any other exception stops it (the whole group is killed) within about
    0.1 s; its messages go to a file next to the source."""
    cmd = [compiler, *flags, "-fPIC", "-shared", str(source), "-o", str(output), "-lm"]
    log = source.with_suffix(".log")
    with log.open("w") as err:
        proc = subprocess.Popen(
            cmd,
            cwd=source.parent,
            stdin=subprocess.DEVNULL,
            stdout=err,
            stderr=subprocess.STDOUT,
            start_new_session=True,
        )
        deadline = time.monotonic() + timeout_s
        try:
            while True:
                try:
                    proc.wait(timeout=0.1)
                    break
                except subprocess.TimeoutExpired:
                    if time.monotonic() > deadline:
                        raise CompileError(
                            f"{' '.join(cmd)} took more than {timeout_s:g} s"
                        ) from None
        except BaseException:
            kill_group(proc)
            raise
    if proc.returncode != 0:
        text = log.read_text(errors="replace").strip()[-2000:]
        raise CompileError(f"{' '.join(cmd)} failed (exit {proc.returncode}): {text}")


def kill_group(proc: subprocess.Popen) -> None:
    with contextlib.suppress(OSError):
        if hasattr(os, "killpg"):
            os.killpg(proc.pid, 9)
        else:  # pragma: no cover - not POSIX
            proc.kill()
    proc.wait()


def c_compiler() -> str | None:
    """Path of the system C compiler CasADi's "shell" JIT would use (None when absent)."""
    for name in ("gcc", "cc", "clang"):
        p = shutil.which(name)
        if p:
            return p
    return None
