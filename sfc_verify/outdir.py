"""Output folders given on the command line (``report --out``, ``sfc --plot``, ``simulate
--plots``): checked before any work, written without ever leaving a half-written result.

:func:`check_output_dir` runs before any computation, so that a bad folder is an InputError
(exit 2) in a second, not a traceback after minutes of analysis, and it creates nothing. It refuses
a path through a file, a dangling symlink, a symlink loop and a place that cannot be written.

:func:`replacing_dir` replaces a whole folder atomically (the report): the new content is built in
a hidden folder beside the target (``.sfc-verify-NAME.new.XXXX``) and swapped in with one
``renameat2(RENAME_EXCHANGE)`` (Linux; ``renamex_np(RENAME_SWAP)`` on macOS), so that after a kill
at any moment the target holds either the previous complete content or the new one, never a mix,
and nothing of the previous content survives. Where the file system cannot exchange, two renames
are used (target -> ``.sfc-verify-NAME.old.XXXX``, new -> target); a kill between them is repaired
by the next run, which puts the previous content back. Each run holds an advisory lock
(``flock``) on its own hidden folder, so the next run removes the leftovers of killed runs (and
only those) before it starts.

:func:`atomic_file` writes one file the same way (built beside it, one ``rename`` into place), for
the PNG folders of ``sfc --plot`` and ``simulate --plots``.
"""

from __future__ import annotations

import contextlib
import ctypes
import ctypes.util
import errno
import os
import shutil
import stat
import sys
import tempfile
import time
from collections.abc import Callable, Iterator
from pathlib import Path

from sfc_verify.errors import InputError

try:
    import fcntl
except ImportError:  # pragma: no cover  (not POSIX: leftovers are removed by age only)
    fcntl = None  # type: ignore[assignment]

#: Prefix of every hidden folder sfc-verify creates beside an output (build folders, previous
#: content being removed, write probes).
HIDDEN_PREFIX = ".sfc-verify-"
#: Without advisory locks, a leftover is only removed when it is older than this (s).
UNLOCKED_LEFTOVER_AGE_S = 3600.0


# -- checks before any work
# ---------------------------------------------------------------------------------
def nearest_existing(path: Path) -> Path:
    """The path itself or its nearest existing ancestor."""
    p = path.absolute()
    while not p.exists() and p != p.parent:
        p = p.parent
    return p


def _broken_link(p: Path) -> str | None:
    """Why the symlink ``p`` does not lead to an existing place (None when it does)."""
    try:
        os.stat(p)
    except OSError as exc:
        if exc.errno == errno.ELOOP:
            return "is a symlink loop"
        if exc.errno == errno.ENOENT:
            return f"is a dangling symlink (to {os.readlink(p)!r}, which does not exist)"
        return f"is a symlink that cannot be followed ({exc.strerror})"
    return None


def _probe(folder: Path) -> None:
    """Create and remove a folder in ``folder`` (os.access is not enough: root, read-only or
    virtual file systems); raises OSError when ``folder`` cannot be written."""
    probe = tempfile.mkdtemp(dir=folder, prefix=HIDDEN_PREFIX + "probe-")
    with contextlib.suppress(FileNotFoundError):  # a concurrent run may have tidied it away
        os.rmdir(probe)


def check_output_dir(path: str | Path, option: str) -> Path:
    """``path`` if it is a writable directory or can be created as one; creates nothing.

    Every component of the path is looked at: a dangling symlink or a symlink loop anywhere in it
    would make the folder impossible to create after the work is done.

    Raises:
        InputError: ``path`` (or an ancestor) is a file, a dangling symlink or a symlink loop, or
            the folder that would hold it is not writable.
    """
    out = Path(path)
    if str(path).strip() == "":
        raise InputError(option, "", "the output folder is empty")
    full = Path.cwd() / out  # not normalised: ".." after a symlink is what the kernel follows
    prefix = Path(full.anchor)
    for part in full.parts[1:]:
        prefix = prefix / part
        try:
            st = os.lstat(prefix)
        except FileNotFoundError:
            break  # this and everything below it is created when the result is written
        except OSError as exc:
            raise InputError(out, option, f"cannot be used: {prefix}: {exc.strerror}") from None
        if stat.S_ISLNK(st.st_mode):
            broken = _broken_link(prefix)
            if broken:
                where = "" if prefix == full else f"cannot be created: {prefix} "
                raise InputError(out, option, (where + broken) if where else broken)
        if not prefix.is_dir():
            what = (
                "is a file, not a folder"
                if prefix == full
                else f"cannot be created: {prefix} is a file"
            )
            raise InputError(out, option, what)
    anchor = nearest_existing(out)
    try:
        _probe(anchor)
    except OSError as exc:
        raise InputError(out, option, f"cannot be written: {anchor}: {exc.strerror}") from None
    return out


def check_replaceable_dir(
    path: str | Path, option: str, foreign: Callable[[Path], str | None]
) -> Path:
    """:func:`check_output_dir` for a folder that :func:`replacing_dir` replaces as a whole.

    An existing folder must hold only what the writer owns (``foreign(folder)`` returns why not,
    or None), and it must not be a mount point, the current folder or one of its ancestors (it is
    swapped for a new folder); the folder beside it, where the new content is built, must be
    writable.
    """
    out = check_output_dir(path, option)
    real = Path(os.path.realpath(out))
    if len(os.fsencode(real.name)) > 200:
        raise InputError(out, option, "the folder name is longer than 200 bytes")
    if not real.exists():
        return out
    cwd = Path.cwd().resolve()
    why = (
        "is a mount point"
        if os.path.ismount(real)
        else "is the current folder or contains it"
        if real == cwd or real in cwd.parents
        else None
    )
    if why:
        raise InputError(
            out, option, f"{why}; the output replaces the whole folder: use a folder inside it"
        )
    problem = foreign(real)
    if problem:
        raise InputError(out, option, problem)
    try:
        _probe(real.parent)
    except OSError as exc:
        raise InputError(
            out,
            option,
            f"cannot be replaced: the folder that holds it ({real.parent}) cannot be written: "
            f"{exc.strerror}",
        ) from None
    return out


def only_entries(files: tuple[str, ...], figures: str, what: str) -> Callable[[Path], str | None]:
    """The rule of a folder replaced as a whole by a writer (``what``, e.g. "a report") that
    writes exactly ``files`` and PNGs into the folder ``figures``: the returned function says why
    an existing folder holds something else (another file, a ``figures`` file, a folder named like
    one of ``files``, a symlink, a non-PNG in ``figures/``), or returns None."""
    note = (
        f"{what} replaces the whole folder, so --out must be a new or empty folder or one that "
        f"holds only a previous {what.split()[-1]}"
    )

    def foreign(folder: Path) -> str | None:
        for entry in sorted(os.scandir(folder), key=lambda e: e.name):
            name = entry.name
            if name in files:
                if entry.is_symlink() or not entry.is_file():
                    kind = "a folder" if entry.is_dir() else "not a regular file"
                    return f"{name!r} in it is {kind} ({what} writes a file of that name); {note}"
            elif name == figures:
                if entry.is_symlink() or not entry.is_dir():
                    return (
                        f"{name!r} in it is not a folder ({what} writes its figures into a "
                        f"folder {name!r}); {note}"
                    )
                for fig in sorted(os.scandir(entry.path), key=lambda e: e.name):
                    if fig.is_symlink() or not fig.is_file() or not fig.name.endswith(".png"):
                        return (
                            f"'{name}/{fig.name}' is not a figure {what} writes (PNG files "
                            f"only); {note}"
                        )
            else:
                return f"it holds {name!r}, which is not part of {what}; {note}"
        return None

    return foreign


def recheck_entries(
    foreign: Callable[[Path], str | None], option: str = "--out"
) -> Callable[[Path], None]:
    """A ``recheck`` for :func:`replacing_dir`: the folder still holds only what ``foreign``
    allows (nothing was put there during the run)."""

    def recheck(folder: Path) -> None:
        if not folder.is_dir() or folder.is_symlink():
            raise InputError(folder, option, "was replaced by something else during the run")
        problem = foreign(folder)
        if problem:
            raise InputError(folder, option, f"changed during the run: {problem}")

    return recheck


# -- atomic replacement of a folder
# -------------------------------------------------------------------------
def _exchange(a: Path, b: Path) -> bool:
    """Swap the paths ``a`` and ``b`` atomically; False when the system or file system cannot."""
    if sys.platform.startswith("linux"):
        libc = ctypes.CDLL(None, use_errno=True)
        func = getattr(libc, "renameat2", None)
        if func is None:
            return False
        at_fdcwd, rename_exchange = -100, 2
        rc = func(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), rename_exchange)
    elif sys.platform == "darwin":  # pragma: no cover  (not testable here)
        libc = ctypes.CDLL(ctypes.util.find_library("c"), use_errno=True)
        func = getattr(libc, "renamex_np", None)
        if func is None:
            return False
        rc = func(os.fsencode(a), os.fsencode(b), 0x2)  # RENAME_SWAP
    else:  # pragma: no cover
        return False
    if rc == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.EINVAL, errno.ENOSYS, errno.ENOTSUP, errno.EOPNOTSUPP):
        return False
    raise OSError(err, os.strerror(err), str(b))


def _lock(fd: int, blocking: bool) -> bool:
    """An exclusive advisory lock on ``fd``; False when another process holds it (non-blocking)
    or when the file system has no locks."""
    if fcntl is None:  # pragma: no cover
        return False
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | (0 if blocking else fcntl.LOCK_NB))
    except BlockingIOError:
        return False
    except OSError:  # no locks on this file system
        return False
    return True


def _open_dir(path: Path) -> int | None:
    try:
        return os.open(path, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0) | os.O_NOFOLLOW)
    except OSError:
        return None


def _hidden_siblings(parent: Path) -> list[tuple[Path, str, str]]:
    """``(path, target name, kind)`` of the hidden folders sfc-verify left in ``parent``; kind is
    ``new`` (a build folder), ``old`` (previous content set aside), or ``other`` (a write probe,
    or a temporary folder of an older version)."""
    out: list[tuple[Path, str, str]] = []
    try:
        entries = list(os.scandir(parent))
    except OSError:
        return out
    for e in entries:
        if not e.name.startswith(HIDDEN_PREFIX) or not e.is_dir(follow_symlinks=False):
            continue
        stem, _, rest = e.name[len(HIDDEN_PREFIX) :].rpartition(".")
        name, _, kind = stem.rpartition(".")
        if rest and name and kind in ("new", "old"):
            out.append((Path(e.path), name, kind))
        else:
            out.append((Path(e.path), "", "other"))
    return out


def _remove_tree(path: Path) -> None:
    def retry_writable(func, p, _exc):  # a read-only folder inside: make it writable, retry
        with contextlib.suppress(OSError):
            os.chmod(os.path.dirname(p), stat.S_IRWXU)
            func(p)

    if os.path.isdir(path) and not os.path.islink(path):
        if sys.version_info >= (3, 12):
            shutil.rmtree(path, onexc=retry_writable)
        else:
            shutil.rmtree(path, onerror=retry_writable)
    else:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(path)


def remove_leftovers(parent: Path) -> list[Path]:
    """Remove what killed runs left in ``parent`` (hidden folders nobody holds a lock on); put a
    set-aside previous content back when its target is missing (a kill between the two renames of
    the fallback). Returns the paths removed or restored."""
    done = []
    aside: dict[str, list[Path]] = {}
    for path, name, kind in _hidden_siblings(parent):
        fd = _open_dir(path)
        if fd is None:
            continue
        try:
            if fcntl is not None:
                if not _lock(fd, blocking=False):
                    continue  # a run in progress
            elif time.time() - os.fstat(fd).st_mtime < UNLOCKED_LEFTOVER_AGE_S:  # pragma: no cover
                continue
            if kind == "old":
                aside.setdefault(name, []).append(path)
                continue
            _remove_tree(path)
            done.append(path)
        finally:
            os.close(fd)
    for name, paths in aside.items():
        paths.sort(key=lambda p: p.stat().st_mtime)
        target = parent / name
        if not os.path.lexists(target):
            os.rename(paths.pop(), target)
            done.append(target)
        for p in paths:
            _remove_tree(p)
            done.append(p)
    return done


def _make_parents(folder: Path) -> list[Path]:
    """Create ``folder`` and its missing ancestors; returns those created, outermost first."""
    missing = []
    p = folder
    while not os.path.lexists(p):
        missing.append(p)
        p = p.parent
    for p in reversed(missing):
        with contextlib.suppress(FileExistsError):
            os.mkdir(p)
    return list(reversed(missing))


def _fsync_tree(root: Path) -> None:
    """Flush every file and folder of ``root`` to disk (so a crash after the swap cannot show an
    empty file)."""
    for dirpath, _dirs, files in os.walk(root):
        for f in files:
            fd = os.open(os.path.join(dirpath, f), os.O_RDONLY)
            try:
                os.fsync(fd)
            finally:
                os.close(fd)
        fd = os.open(dirpath, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


def _default_dir_mode() -> int:
    umask = os.umask(0)
    os.umask(umask)
    return 0o777 & ~umask


@contextlib.contextmanager
def _parent_lock(parent: Path) -> Iterator[None]:
    """Hold the advisory lock on ``parent`` (short sections only: tidying up, creating a build
    folder, swapping), so that runs writing beside each other never interleave these steps."""
    fd = _open_dir(parent)
    try:
        if fd is not None:
            _lock(fd, blocking=True)
        yield
    finally:
        if fd is not None:
            os.close(fd)  # releases the lock


@contextlib.contextmanager
def _build_folder(parent: Path, name: str) -> Iterator[Path]:
    """A new hidden folder ``parent/.sfc-verify-NAME.new.XXXX``, locked by this run while the
    block runs and removed afterwards (whatever it then holds); leftovers of killed runs in
    ``parent`` are removed first."""
    with _parent_lock(parent):
        remove_leftovers(parent)
        build = Path(tempfile.mkdtemp(dir=parent, prefix=f"{HIDDEN_PREFIX}{name}.new."))
        fd = _open_dir(build)
        if fd is not None:
            _lock(fd, blocking=False)
    try:
        yield build
    finally:
        with contextlib.suppress(OSError):
            _remove_tree(build)
        if fd is not None:
            os.close(fd)


def _fsync_dir(path: Path) -> None:
    with contextlib.suppress(OSError):
        fd = os.open(path, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


@contextlib.contextmanager
def replacing_dir(
    target: str | Path, recheck: Callable[[Path], None] | None = None
) -> Iterator[Path]:
    """Build the new content of the folder ``target`` and swap it in atomically.

    Yields an empty folder beside ``target`` (resolved: when ``target`` is a symlink to a folder,
    that folder is replaced). When the block ends normally the folder takes the place of
    ``target`` with one atomic exchange and the previous content is removed; when it raises
    (including KeyboardInterrupt), the new content is removed, any folder created for it too, and
    ``target`` is untouched. Leftovers of killed runs beside ``target`` are removed first.

    ``recheck(target)`` runs just before the swap, under the lock, when ``target`` exists: it
    raises (an InputError) when the folder changed during the run in a way that forbids replacing
    it (a user's file put there meanwhile is never removed by the swap).
    """
    real = Path(os.path.realpath(target))
    parent = real.parent
    created = _make_parents(parent)
    committed = False
    try:
        with _build_folder(parent, real.name) as build:
            yield build
            _fsync_tree(build)
            old_mode = None
            with contextlib.suppress(OSError):
                old_mode = stat.S_IMODE(os.stat(real).st_mode)
            os.chmod(build, old_mode if old_mode is not None else _default_dir_mode())
            with _parent_lock(parent):
                if recheck is not None and os.path.lexists(real):
                    recheck(real)
                previous = _commit(build, real)
            committed = True
            _fsync_dir(parent)
            if previous is not None and previous != build:
                with contextlib.suppress(OSError):
                    _remove_tree(previous)
            # (after an exchange, ``build`` holds the previous content: removed on leaving)
    finally:
        if not committed:
            for p in reversed(created):
                with contextlib.suppress(OSError):
                    os.rmdir(p)


@contextlib.contextmanager
def atomic_file(path: str | Path) -> Iterator[Path]:
    """Write a file so that ``path`` holds its previous content or the complete new one, never a
    part: yields a path inside a hidden folder beside ``path`` (same name, so the suffix still
    tells a writer the format); when the block ends normally the file replaces ``path`` with one
    atomic rename (a symlink to a file: the file it points to). When it raises, nothing changes and
    any folder created for it is removed.

    Raises:
        InputError: ``path`` is a folder.
    """
    real = Path(os.path.realpath(path))
    if real.is_dir():
        raise InputError(path, "", "is a folder, but a file of that name is to be written")
    parent = real.parent
    created = _make_parents(parent)
    committed = False
    try:
        with _build_folder(parent, real.name) as build:
            tmp = build / real.name
            yield tmp
            fd = os.open(tmp, os.O_RDONLY)
            try:
                os.fsync(fd)
            finally:
                os.close(fd)
            os.replace(tmp, real)
            committed = True
            _fsync_dir(parent)
    finally:
        if not committed:
            for p in reversed(created):
                with contextlib.suppress(OSError):
                    os.rmdir(p)


def _commit(build: Path, target: Path) -> Path | None:
    """Put ``build`` in the place of ``target``; returns where the previous content now is (None
    when there was none)."""
    if not os.path.lexists(target):
        try:
            os.rename(build, target)  # atomic; also over an empty folder made meanwhile
            return None
        except OSError as exc:
            if exc.errno not in (errno.EEXIST, errno.ENOTEMPTY):
                raise
    if _exchange(build, target):
        return build  # now holds the previous content
    aside = Path(tempfile.mkdtemp(dir=target.parent, prefix=f"{HIDDEN_PREFIX}{target.name}.old."))
    os.rename(target, aside)  # replaces the empty folder just made
    try:
        os.rename(build, target)
    except BaseException:
        os.rename(aside, target)  # the previous content back in place
        raise
    return aside
