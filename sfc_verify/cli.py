"""sfc-verify: do the sufficient stability conditions of the sectorial-fuzzy + adaptive-NN tracking
controller (Pizarro-Lerma et al., Mathematics 2025, 13, 977) hold for my arm, gains and trajectory?

Main job:  sfc-verify --report   (the same as ``sfc-verify report``: the gain-condition report
           of the bundled default scenario, the paper's experiment, into ./reports)

Sub-commands (``sfc-verify COMMAND --help`` explains each):
  check      verdict on conditions (63), (78a), (78b), (80): margins, feasible gamma, what-if
  report     write the report (Markdown, LaTeX, JSON, figures) into --out (default ./reports)
  model      joints, masses, friction, limits and M(q), g(q) of a URDF arm
  sfc        the fuzzy controller's design-guideline checks and constants (rho, zeta, alpha, ...)
  bounds     the robot constants (lambda{M}, k_M, k_C1, k_C2, k_g, k_h1, k_h2, ...), certified
  simulate   closed-loop simulation of PD+FF, SFC+FF and SFC+ANN: RMS errors, torques, convergence
  sweep      parameter study (grid, Monte Carlo) of the simulation on a Dask cluster
  init       a complete, commented starting scenario for a URDF arm (--lock, --tip, --trajectory)
  certify    a certified invariant set and ultimate bound of the real loop, or the obstruction

Exit codes: 0 success (for ``check``, ``certify``: proven); 1 ``check``: the verdict is fails or
unproven, ``certify``: none or undecided,
``sfc``: analysed with --allow-non-sectorial although a guideline fails; 2 bad input (named with its
file and key, nothing written); 3 ``report --pdf``: the PDF could not be made; 130 interrupted
(Ctrl-C), 143 terminated (SIGTERM): nothing is left half-written.
"""

from __future__ import annotations

import argparse
import contextlib
import errno
import importlib
import os
import signal
import sys
from collections.abc import Iterator, Sequence

from sfc_verify import __version__
from sfc_verify.errors import InputError, one_line

#: One module per sub-command under ``sfc_verify.commands``, each with ``register(subparsers)``;
#: ``register`` sets ``func`` (args -> exit code) on its parser.
COMMANDS = ["check", "report", "model", "sfc", "bounds", "simulate", "sweep", "init", "certify"]


class _Parser(argparse.ArgumentParser):
    """Argument errors exit with code 2 and the sub-command's usage (see :func:`parse_args`)."""


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="sfc-verify", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--version", action="version", version=f"sfc-verify {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMANDS:
        importlib.import_module(f"sfc_verify.commands.{name}").register(sub)
    parser.set_defaults(_subparsers=sub)
    return parser


def parse_args(parser: argparse.ArgumentParser, argv: list[str]) -> argparse.Namespace:
    """Parse ``argv``; an unknown option is reported with the usage of the sub-command it was given
    to (argparse alone reports it against the top-level usage, which does not list the command's
    options)."""
    args, extra = parser.parse_known_args(argv)
    if extra:
        sub = getattr(args, "_subparsers", None)
        target = (
            sub.choices.get(args.command, parser) if sub is not None and args.command else parser
        )
        target.error(f"unrecognized arguments: {' '.join(extra)}")
    return args


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised like Ctrl-C's KeyboardInterrupt so that every ``finally`` (temporary
    folders, the report's build folder, Dask clusters) runs before the process ends."""


def _terminate(signum: int, _frame: object) -> None:
    raise Terminated(signum)


@contextlib.contextmanager
def _signals() -> Iterator[None]:
    """SIGINT raises KeyboardInterrupt (Python's default, re-installed in case a library changed
    it) and SIGTERM raises :class:`Terminated`, for the duration of one command; only in the main
    thread (signal handlers cannot be installed elsewhere)."""
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {
        sig: signal.signal(sig, handler)
        for sig, handler in (
            (signal.SIGINT, signal.default_int_handler),
            (signal.SIGTERM, _terminate),
        )
    }
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


#: errno values that mean "the output could not be written" (not a bug): full disk, quota, file
#: too large, I/O error.
_WRITE_FAILURES = {errno.ENOSPC, errno.EDQUOT, errno.EFBIG, errno.EIO}


def _stdout_closed() -> int:
    """The reader of stdout went away (``sfc-verify ... | head``): stop quietly, 128 + SIGPIPE."""
    with contextlib.suppress(OSError):  # no second BrokenPipeError when Python flushes at exit
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    return 128 + 13


def entry() -> None:
    """The ``sfc-verify`` command (and ``python -m sfc_verify``): exit with :func:`main`'s code.

    After a Ctrl-C (or SIGTERM, raised as a KeyboardInterrupt subclass), CPython ends the process
    by re-sending SIGINT to itself (death by signal, not exit 130 / 143) when the interrupt passed
    through code it ran as a string during an import, even though :func:`main` caught it and
    cleaned up. So these codes are made by ``os._exit`` after the exit handlers and a flush of the
    streams: the documented code on every run."""
    code = main()
    if code in (128 + signal.SIGINT, 128 + signal.SIGTERM):
        import atexit

        atexit._run_exitfuncs()
        for stream in (sys.stdout, sys.stderr):
            with contextlib.suppress(OSError, ValueError):
                stream.flush()
        os._exit(code)
    sys.exit(code)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; returns the exit code (tests call this directly).

    Bad input (:class:`InputError`, including :class:`LimitError`) is one line
    ``sfc-verify: error: FILE: KEY: problem`` and exit 2; Ctrl-C is ``sfc-verify: interrupted`` and
    exit 130, SIGTERM ``sfc-verify: terminated`` and 143, after the clean-up of whatever the
    command had started (no half-written output is left: see :mod:`sfc_verify.outdir`).
    """
    for stream in (sys.stdout, sys.stderr):  # a terminal that cannot show "—" or "γ": escape it
        reconfigure = getattr(stream, "reconfigure", None)
        if reconfigure is not None:
            with contextlib.suppress(ValueError, OSError):
                reconfigure(errors="backslashreplace")
    try:
        with _signals():
            parser = build_parser()
            argv = list(sys.argv[1:] if argv is None else argv)
            if argv[:1] == ["--report"]:
                argv[0] = "report"
            args = parse_args(parser, argv)
            if not getattr(args, "func", None):
                parser.print_help(sys.stderr)
                return 2
            try:
                return int(args.func(args))
            except InputError as exc:
                for error in getattr(exc, "errors", (exc,)):
                    print(f"sfc-verify: error: {error}", file=sys.stderr)
                return 2
    except Terminated:
        print("sfc-verify: terminated", file=sys.stderr)
        return 128 + signal.SIGTERM
    except KeyboardInterrupt:
        print("sfc-verify: interrupted", file=sys.stderr)
        return 128 + signal.SIGINT
    except BrokenPipeError:
        return _stdout_closed()
    except OSError as exc:
        if exc.errno not in _WRITE_FAILURES:
            raise
        # a full disk or an I/O error while writing (stdout redirected to a file, a cache, ...)
        print(f"sfc-verify: error: writing failed: {one_line(str(exc))}", file=sys.stderr)
        _stdout_closed()  # no second error when Python flushes stdout at exit
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
