"""Crash-consistency driver: replace a folder, SIGKILL the writer just before its k-th
file-system operation, and record what a user would find.

    python kill_driver.py WRITER TARGET KS [exchange|fallback] [TEMPLATE]

WRITER is ``synthetic`` (``sfc_verify.outdir.replacing_dir`` filled with the files of ``NEW``),
``file`` (one file written through ``sfc_verify.outdir.atomic_file``) or ``report`` (the real
``write_report`` of the bundled scenario's verification, computed once without simulation, so
every write produces the same bytes). KS is ``all`` (one run without a kill,
then a kill before every operation), ``sample`` (the same for every 12th operation and each of the
last 10: the swap and the removal of the previous content) or comma-separated numbers.
``fallback`` disables the atomic exchange so that the two-rename path is exercised. TEMPLATE is
a folder (or file) copied to TARGET before each run (a previous report); without it TARGET does
not exist before each run.

For each k a forked child runs the writer with the file-system operations counted (creating,
opening for writing, writing, renaming, exchanging, removing, flushing, changing modes) and kills
itself before operation k; the parent then records TARGET's files (sha256) and the hidden folders
beside it, tidies up as the next run does (``remove_leftovers``), and records them again. The
results are printed as one JSON line ``RESULTS [...]``; ``ops`` is the child's operation count.
"""

from __future__ import annotations

import builtins
import functools
import hashlib
import io
import json
import os
import shutil
import signal
import sys
from pathlib import Path

NEW = {
    "sfc-verify-report.md": "new markdown\n" * 50,
    "sfc-verify-report.json": '{"new": true}\n',
    "figures/a.png": "new png a" * 100,
    "figures/b.png": "new png b" * 100,
}

_count = 0
_kill_at = 0


def _tick() -> None:
    global _count
    _count += 1
    if _count == _kill_at:
        os.kill(os.getpid(), signal.SIGKILL)


def _counted(func):
    @functools.wraps(func)
    def wrapper(*a, **k):
        _tick()
        return func(*a, **k)

    return wrapper


class _File:
    """A file object whose writes are counted."""

    def __init__(self, f):
        self._f = f

    def write(self, data):
        _tick()
        return self._f.write(data)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return self._f.__exit__(*exc)

    def __iter__(self):
        return iter(self._f)

    def __getattr__(self, name):
        return getattr(self._f, name)


def _install_hooks(fallback: bool) -> None:
    for name in ("mkdir", "rename", "replace", "unlink", "rmdir", "fsync", "chmod"):
        setattr(os, name, _counted(getattr(os, name)))
    real_open = builtins.open

    def counted_open(file, mode="r", *a, **k):
        if any(c in mode for c in "wax+"):
            _tick()
            return _File(real_open(file, mode, *a, **k))
        return real_open(file, mode, *a, **k)

    builtins.open = counted_open
    io.open = counted_open

    from sfc_verify import outdir

    outdir._exchange = (lambda a, b: False) if fallback else _counted(outdir._exchange)
    outdir.tempfile.mkdtemp = _counted(outdir.tempfile.mkdtemp)


def snapshot(target: Path) -> dict[str, str]:
    """Relative path -> sha256 of every file under ``target``."""
    if not target.exists():
        return {}
    if target.is_file():
        return {".": hashlib.sha256(target.read_bytes()).hexdigest()}
    return {
        str(p.relative_to(target)): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(target.rglob("*"))
        if p.is_file()
    }


def _synthetic_writer():
    from sfc_verify.outdir import replacing_dir

    def write(target: Path) -> None:
        with replacing_dir(target) as build:
            for rel, text in NEW.items():
                p = build / rel
                if not p.parent.exists():
                    os.mkdir(p.parent)
                with open(p, "w", encoding="utf-8") as f:
                    for i in range(0, len(text), 256):  # several writes per file
                        f.write(text[i : i + 256])

    return write


def _file_writer():
    from sfc_verify.outdir import atomic_file

    def write(target: Path) -> None:
        with atomic_file(target) as tmp, open(tmp, "w", encoding="utf-8") as f:
            for i in range(0, len(NEW["figures/a.png"]), 100):
                f.write(NEW["figures/a.png"][i : i + 100])

    return write


def _report_writer():
    import matplotlib

    matplotlib.use("Agg")
    from sfc_verify.pipeline import verify
    from sfc_verify.report.render import write_report

    v = verify(None, simulate=False)  # one record: every child writes the same bytes
    return lambda target: write_report(v, target)


def crash_loop(
    write, target: Path, template: Path | None, ks: list[int] | str | None, fallback: bool
):
    from sfc_verify.outdir import remove_leftovers

    def hidden() -> list[str]:
        return sorted(p.name for p in target.parent.iterdir() if p.name.startswith(".sfc"))

    def one(k: int) -> dict:
        global _kill_at
        if target.is_dir():
            shutil.rmtree(target)
        elif target.exists():
            target.unlink()
        if template is not None and template.is_dir():
            shutil.copytree(template, target)
        elif template is not None:
            shutil.copy(template, target)
        r, w = os.pipe()
        sys.stdout.flush()
        pid = os.fork()
        if pid == 0:  # the writer, killed before operation k
            os.close(r)
            _install_hooks(fallback)
            _kill_at = k
            code = 0
            try:
                write(target)
            except BaseException:
                code = 1
            os.write(w, str(_count).encode())
            os._exit(code)
        os.close(w)
        _, status = os.waitpid(pid, 0)
        with os.fdopen(r) as f:
            ops = f.read()
        row = {
            "k": k,
            "killed": os.WIFSIGNALED(status) and os.WTERMSIG(status) == signal.SIGKILL,
            "exit": os.waitstatus_to_exitcode(status),
            "ops": int(ops) if ops else None,
            "files": snapshot(target),
            "hidden": hidden(),
        }
        remove_leftovers(target.parent)
        row.update(files_after=snapshot(target), hidden_after=hidden())
        return row

    if ks is None or ks == "sample":
        first = one(0)
        ops = first["ops"]
        every = list(range(1, ops + 1))
        if ks == "sample":  # every 12th operation of the build, every one of the last 10
            every = sorted(set(every[::12]) | set(every[-10:]))
        return [first] + [one(k) for k in every]
    return [one(k) for k in ks]


if __name__ == "__main__":
    writer, target_arg, ks_arg = sys.argv[1:4]
    fb = len(sys.argv) > 4 and sys.argv[4] == "fallback"
    tpl = Path(sys.argv[5]) if len(sys.argv) > 5 else None
    ks_list: list[int] | str | None = (
        None
        if ks_arg == "all"
        else ks_arg
        if ks_arg == "sample"
        else [int(x) for x in ks_arg.split(",")]
    )
    fn = {"synthetic": _synthetic_writer, "file": _file_writer, "report": _report_writer}[writer]()
    print("RESULTS " + json.dumps(crash_loop(fn, Path(target_arg), tpl, ks_list, fb)))
