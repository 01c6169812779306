"""On-disk cache of compiled simulation kernels and pre-trained NN weights.

Where: ``$SFC_VERIFY_CACHE_DIR`` if set, else ``$XDG_CACHE_HOME/sfc-verify``, else
``~/.cache/sfc-verify``. Layout::

    kernels/<code key>.so   + .json   compiled kernels; meta holds the .so's sha256
    index/<build key>.json            build key -> code key (skips building the graph when warm)
    weights/<key>.npz       + .json   pre-trained weights; meta holds the .npz's sha256
    locks/<key>.lock                  one builder per key at a time (flock; other processes wait)
    tmp/<random>/                     generated C and the compiler's output while building

Keys. A kernel's *code key* is the SHA-256 of the generated C source, the compiler flags, the
compiler (resolved path and its ``--version``), the CasADi version and, while the flags hold
``-march=native``, the CPU (``/proc/cpuinfo`` model name and flags, or ``platform`` elsewhere): the
binary depends on nothing else. Generating the source means building the CasADi graph first
(0.4-0.7 s per controller), so a second, *build key* (everything the graph is built from: the
caller's description of the model, trajectory, fuzzy controller, controller structure, integrator,
step and the source code of the modules that build it, plus flags, compiler, CasADi and CPU) maps
to the code key; a warm run looks up the build key and loads the binary without building anything.
Weights are keyed by what they depend on (the caller passes it: pre-training settings, seed, model,
trajectory, activation, input layout) and the numpy/scipy versions.

Safety. Every file is written under a temporary name in the same folder and renamed into place
(``os.replace``), so processes sharing the cache never see a partial file. Every entry is checked
before use (meta parses, recorded sha256 matches, the binary loads, the arrays have the recorded
names); anything else is a corrupt entry: it is deleted and rebuilt, never trusted, and a warning
says so. A build happens in ``tmp/`` (never in the working directory); the temporary folder is
removed when the build ends, also on Ctrl-C (the compiler is stopped first); folders left by a
killed process are removed by a later build once they are a day old. If the cache folder cannot be
written, the kernel is built in a temporary folder (a warning says so) and nothing is cached.
"""

from __future__ import annotations

import contextlib
import dataclasses
import hashlib
import json
import os
import shutil
import tempfile
import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from sfc_verify.native import (
    CACHE_ENV,
    LAYOUT,
    CompileError,
    atomic_write,
    cache_root,
    compile_shared,
    compiler_identity,
    cpu_identity,
    digest,
    source_digest,
    toolchain,
    warn,
)
from sfc_verify.native import file_lock as _lock
from sfc_verify.native import read_json as _read_json
from sfc_verify.native import sha256_file as _sha256_file

__all__ = [
    "CACHE_ENV",
    "LAYOUT",
    "CompileError",
    "atomic_write",
    "cache_root",
    "compile_shared",
    "compiler_identity",
    "cpu_identity",
    "digest",
    "source_digest",
    "toolchain",
    "warn",
]

#: Age (s) after which a build folder in tmp/ is considered left behind by a killed process.
STALE_TMP_S = 86400.0


#: Held while a thread builds CasADi graphs, generates C or loads a kernel (CasADi's symbolic layer
#: is not documented as thread-safe): kernels of several controllers are built in threads
#: (:func:`sfc_verify.simulation.run.compile_all`) whose C compilers run in parallel outside it.
GRAPH_LOCK = threading.RLock()


def generate_c(fn: Any, folder: Path, name: str) -> Path:
    """Write the C code of the CasADi Function ``fn`` to ``folder/name.c``."""
    import casadi as ca

    cg = ca.CodeGenerator(f"{name}.c", {"with_header": False})
    cg.add(fn)
    cg.generate(str(folder) + os.sep)
    return folder / f"{name}.c"


@dataclass
class KernelInfo:
    """How a kernel was obtained (recorded in the simulation's integration record)."""

    status: str  #: "hit", "built", "rebuilt (corrupt entry)", "not cached (...)"
    code_key: str | None = None
    path: str | None = None
    build_time_s: float = 0.0  #: building the CasADi graph and generating C (0 on a hit)
    compile_time_s: float = 0.0  #: the C compiler (0 on a hit)
    load_time_s: float = 0.0

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


class Cache:
    """The cache at ``root`` (default :func:`cache_root`); ``enabled=False`` (``--no-cache``) builds
    every kernel in a temporary folder and caches nothing."""

    def __init__(
        self,
        root: Path | None = None,
        enabled: bool = True,
        progress: Callable[[str], None] | None = None,
    ) -> None:
        self.root = Path(root) if root is not None else cache_root()
        self.enabled = enabled
        self.progress = progress  #: told (one line) before anything slow is built
        self._writable: bool | None = None

    def _say(self, message: str) -> None:
        if self.progress is not None:
            self.progress(message)

    # -- folders
    def _dir(self, name: str) -> Path:
        p = self.root / name
        p.mkdir(parents=True, exist_ok=True)
        return p

    @property
    def usable(self) -> bool:
        """Enabled and writable (checked once; a warning when not writable)."""
        if not self.enabled:
            return False
        if self._writable is None:
            try:
                for d in ("kernels", "index", "weights", "locks", "tmp"):
                    self._dir(d)
                os.rmdir(tempfile.mkdtemp(dir=self.root / "tmp"))
                self._writable = True
            except OSError as exc:
                warn(
                    f"cache folder {self.root} cannot be written ({exc.strerror}); "
                    "working without the cache"
                )
                self._writable = False
        return self._writable

    @contextlib.contextmanager
    def build_folder(self) -> Iterator[Path]:
        """A fresh temporary folder (in the cache's tmp/, else the system's), removed afterwards."""
        base = self.root / "tmp" if self.usable else None
        if base is not None:
            self._remove_stale(base)
        folder = Path(tempfile.mkdtemp(prefix="build-", dir=base))
        try:
            yield folder
        finally:
            shutil.rmtree(folder, ignore_errors=True)

    @staticmethod
    def _remove_stale(base: Path) -> None:
        now = time.time()
        for p in base.glob("build-*"):
            with contextlib.suppress(OSError):
                if now - p.stat().st_mtime > STALE_TMP_S:
                    shutil.rmtree(p, ignore_errors=True)

    # -- kernels
    def _kernel_paths(self, code_key: str) -> tuple[Path, Path]:
        d = self.root / "kernels"
        return d / f"{code_key}.so", d / f"{code_key}.json"

    def _load_kernel(self, code_key: str, name: str) -> tuple[Any | None, bool]:
        """(the cached kernel or None, whether a corrupt entry was found and deleted)."""
        import casadi as ca

        so, meta_p = self._kernel_paths(code_key)
        if not so.exists() and not meta_p.exists():
            return None, False
        meta = _read_json(meta_p)
        problem = None
        if meta is None or meta.get("name") != name or not so.is_file():
            problem = "unreadable metadata or missing binary"
        elif _sha256_file(so) != meta.get("so_sha256"):
            problem = "binary does not match its recorded sha256"
        else:
            try:
                return ca.external(name, str(so)), False
            except Exception as exc:  # any load failure means a corrupt entry
                problem = f"binary does not load ({str(exc).splitlines()[0][:200]})"
        warn(f"cache entry {so.name} is corrupt ({problem}); rebuilding it")
        for p in (so, meta_p):
            with contextlib.suppress(OSError):
                p.unlink()
        return None, True

    def _indexed(self, index: Path, name: str) -> tuple[Any | None, str | None, bool]:
        """(kernel, code key, corrupt) through the build-key index."""
        entry = _read_json(index)
        if entry is None or not isinstance(entry.get("code_key"), str):
            return None, None, False
        fn, corrupt = self._load_kernel(entry["code_key"], name)
        return fn, entry["code_key"], corrupt

    def kernel(
        self,
        build_key: str,
        name: str,
        make: Callable[[], Any],
        flags: list[str],
        compiler: str,
    ) -> tuple[Any, KernelInfo]:
        """The compiled kernel for ``build_key``: from the cache, or ``make()`` (a CasADi Function
        named ``name``) generated, compiled with ``compiler flags`` and stored.

        ``build_key`` must determine the generated code (see the module docstring); the
        toolchain is added to it here."""
        if not self.usable:
            return self._build_uncached(name, make, flags, compiler)
        tools = toolchain(flags, compiler)
        index = self._dir("index") / f"{digest('build', build_key, tools)}.json"
        t0 = time.perf_counter()
        with GRAPH_LOCK:
            fn, code_key, corrupt = self._indexed(index, name)
        if fn is not None:
            hit = str(self._kernel_paths(code_key)[0])  # type: ignore[arg-type]
            return fn, KernelInfo("hit", code_key, hit, load_time_s=time.perf_counter() - t0)
        with _lock(self._dir("locks") / f"{index.stem}.lock"):
            with GRAPH_LOCK:
                fn, code_key, c2 = self._indexed(index, name)  # built meanwhile elsewhere?
            corrupt = corrupt or c2
            if fn is not None:
                hit = str(self._kernel_paths(code_key)[0])  # type: ignore[arg-type]
                return fn, KernelInfo("hit", code_key, hit, load_time_s=time.perf_counter() - t0)
            with self.build_folder() as folder:
                self._say(f"building the {name} kernel (cached for later runs) ...")
                with GRAPH_LOCK:
                    t1 = time.perf_counter()
                    src = generate_c(make(), folder, name)
                    build_s = time.perf_counter() - t1
                code_key = digest("kernel", src.read_text(), tools)
                so, meta_p = self._kernel_paths(code_key)
                with GRAPH_LOCK:
                    fn, c3 = self._load_kernel(code_key, name)  # same code, other build key
                corrupt = corrupt or c3
                compile_s = 0.0
                t3 = time.perf_counter()
                if fn is None:
                    out = folder / f"{name}.so"
                    compile_shared(src, out, compiler, flags)
                    compile_s = time.perf_counter() - t3
                    self._say(
                        f"compiled the {name} kernel in {compile_s:.1f} s "
                        f"({src.stat().st_size / 1e3:.0f} kB of C)"
                    )
                    os.replace(out, so)  # same file system (tmp/ is inside the cache)
                    meta = {
                        "name": name,
                        "so_sha256": _sha256_file(so),
                        "toolchain": tools,
                        "created": time.time(),
                    }
                    atomic_write(meta_p, json.dumps(meta, indent=1).encode())
                    t3 = time.perf_counter()
                    with GRAPH_LOCK:
                        fn, _ = self._load_kernel(code_key, name)
                    if fn is None:
                        raise CompileError(f"the freshly compiled kernel {so} does not load")
                atomic_write(index, json.dumps({"code_key": code_key}).encode())
        status = "rebuilt (corrupt entry)" if corrupt else "built" if compile_s else "hit (code)"
        return fn, KernelInfo(
            status, code_key, str(so), build_s, compile_s, time.perf_counter() - t3
        )

    def _build_uncached(
        self, name: str, make: Callable[[], Any], flags: list[str], compiler: str
    ) -> tuple[Any, KernelInfo]:
        import casadi as ca

        with self.build_folder() as folder:
            self._say(f"building the {name} kernel (not cached) ...")
            with GRAPH_LOCK:
                t1 = time.perf_counter()
                src = generate_c(make(), folder, name)
                t2 = time.perf_counter()
            out = folder / f"{name}.so"
            compile_shared(src, out, compiler, flags)
            t3 = time.perf_counter()
            self._say(
                f"compiled the {name} kernel in {t3 - t2:.1f} s ({src.stat().st_size / 1e3:.0f} kB "
                "of C)"
            )
            with GRAPH_LOCK:  # loaded: the file may go (POSIX keeps the mapping)
                fn = ca.external(name, str(out))
            why = "disabled (--no-cache)" if not self.enabled else "cache folder not writable"
            return fn, KernelInfo(
                f"not cached ({why})", None, None, t2 - t1, t3 - t2, time.perf_counter() - t3
            )

    # -- arrays (pre-trained weights)
    def arrays(
        self, key: str, make: Callable[[], tuple[dict[str, np.ndarray], dict[str, Any]]]
    ) -> tuple[dict[str, np.ndarray], dict[str, Any], str]:
        """(arrays, record, status) for ``key``: cached, or ``make()`` computed and stored.

        ``make`` returns (named arrays, JSON-able record)."""
        if not self.usable:
            self._say("pre-training the NN weights (not cached) ...")
            arrays, record = make()
            return arrays, record, "not cached"
        d = self._dir("weights")
        npz, meta_p = d / f"{key}.npz", d / f"{key}.json"
        status = "computed"
        if npz.exists() or meta_p.exists():
            got = self._load_arrays(npz, meta_p)
            if got is not None:
                return got[0], got[1], "hit"
            status = "recomputed (corrupt entry)"
        with _lock(self._dir("locks") / f"{key}.lock"):
            got = self._load_arrays(npz, meta_p) if npz.exists() else None
            if got is not None:
                return got[0], got[1], "hit"
            self._say("pre-training the NN weights (cached for later runs) ...")
            arrays, record = make()
            import io

            buf = io.BytesIO()
            np.savez(buf, **arrays)  # type: ignore[arg-type]
            data = buf.getvalue()
            atomic_write(npz, data)
            meta = {
                "npz_sha256": hashlib.sha256(data).hexdigest(),
                "arrays": sorted(arrays),
                "record": record,
            }
            atomic_write(meta_p, json.dumps(meta, indent=1).encode())
        return arrays, record, status

    @staticmethod
    def _load_arrays(
        npz: Path, meta_p: Path
    ) -> tuple[dict[str, np.ndarray], dict[str, Any]] | None:
        meta = _read_json(meta_p)
        problem = None
        if meta is None or not npz.is_file():
            problem = "unreadable metadata or missing data"
        elif _sha256_file(npz) != meta.get("npz_sha256"):
            problem = "data does not match its recorded sha256"
        else:
            try:
                with np.load(npz, allow_pickle=False) as z:
                    arrays = {k: z[k] for k in z.files}
                if sorted(arrays) != meta.get("arrays") or not all(
                    np.all(np.isfinite(a)) for a in arrays.values()
                ):
                    problem = "unexpected or non-finite arrays"
                else:
                    return arrays, meta.get("record", {})
            except (OSError, ValueError) as exc:
                problem = f"data does not load ({exc})"
        warn(f"cache entry {npz.name} is corrupt ({problem}); recomputing it")
        for p in (npz, meta_p):
            with contextlib.suppress(OSError):
                p.unlink()
        return None
