"""Helpers of the hostile-input suite: run the CLI in-process or in a subprocess, stop it at the
first heavy computation, build hostile scenario files and URDFs, and check the one-line error
contract ``sfc-verify: error: FILE: KEY: problem`` with exit code 2.

Only the public entry point ``sfc_verify.cli.main(argv)`` and the bundled data are relied on, so
the suite does not depend on where the pipeline's modules live.
"""

from __future__ import annotations

import contextlib
import importlib
import io
import os
import pkgutil
import subprocess
import sys
import tomllib
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import sfc_verify
from sfc_verify.cli import main
from sfc_verify.resources import resolve_scenario, urdf_dir

#: The folder holding the ``sfc_verify`` package (the checkout, or site-packages when installed).
PACKAGE_PARENT = Path(sfc_verify.__file__).resolve().parents[1]


@dataclass
class Run:
    """Outcome of one CLI run; ``rc`` is ``"computation"`` when it reached the heavy analysis."""

    rc: int | str
    out: str
    err: str


class ComputationStarted(BaseException):
    """Raised by the stand-ins of the heavy stages (not an Exception: nothing may swallow it)."""


def run_cli(argv: list[str]) -> Run:
    """``main(argv)`` in this process, with stdout and stderr captured."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            rc: int | str = main([str(a) for a in argv])
        except ComputationStarted:
            rc = "computation"
        except SystemExit as exc:  # argparse
            rc = int(exc.code or 0)
    return Run(rc, out.getvalue(), err.getvalue())


def unwarned(stderr: str) -> list[str]:
    """The lines of ``stderr`` other than ``sfc-verify: warning: ...`` (legal but suspicious
    input is reported before the outcome); each must itself be an ``sfc-verify:`` line."""
    lines = stderr.splitlines()
    stray = [x for x in lines if not x.startswith("sfc-verify: ")]
    assert not stray, f"lines that are not sfc-verify messages: {stray!r} in {stderr!r}"
    return [x for x in lines if not x.startswith("sfc-verify: warning: ")]


def assert_one_line_error(run: Run, *fragments: str) -> str:
    """Exit 2, no traceback, and every problem on one line of its own: each stderr line is an
    ``sfc-verify: ...`` line (an error, or a warning printed before it), at least one is
    ``sfc-verify: error: ...``, and the first error line holds every fragment; returns it."""
    assert run.rc == 2, f"rc={run.rc!r}, stderr={run.err!r}"
    assert "Traceback" not in run.err, run.err
    lines = run.err.splitlines()
    stray = [x for x in lines if not x.startswith("sfc-verify: ")]
    assert not stray, f"lines that are not sfc-verify messages: {stray!r} in {run.err!r}"
    errors = [x for x in lines if x.startswith("sfc-verify: error: ")]
    assert errors, f"no error line in {run.err!r}"
    line = errors[0]
    for f in fragments:
        assert f in line, f"{f!r} not in {line!r}"
    return line


# -- stopping at the first heavy computation
# ---------------------------------------------------------------------------------
_HEAVY = ("robot_constants", "run_scenario")


def _all_modules() -> list[Any]:
    mods = []
    for info in pkgutil.walk_packages(sfc_verify.__path__, "sfc_verify."):
        if info.name.endswith("__main__") or info.name.split(".")[1] in ("urdf", "sim"):
            continue  # the entry point runs the CLI; urdf/ and sim/ are data
        try:
            mods.append(importlib.import_module(info.name))
        except ImportError:
            continue
    return mods


def forbid_computation(monkeypatch) -> None:
    """Replace the entry points of the heavy stages (the robot constants, the simulation)
    wherever they are bound, by a function raising :class:`ComputationStarted`."""
    mods = _all_modules()
    originals = set()
    for mod in mods:
        for name in _HEAVY:
            f = getattr(mod, name, None)
            if callable(f) and getattr(f, "__module__", "").startswith("sfc_verify"):
                originals.add(f)

    def stop(*_a, **_k):
        raise ComputationStarted

    for mod in mods:
        for attr, value in list(vars(mod).items()):
            if callable(value) and value in originals:
                monkeypatch.setattr(mod, attr, stop)


# -- scenarios
# -------------------------------------------------------------------------------------------
def bundled_scenario_text() -> str:
    """The bundled default scenario with its URDF given as an absolute path (so that a copy in
    another folder loads the same arm)."""
    path = resolve_scenario(None)
    text = path.read_text(encoding="utf-8")
    raw = tomllib.loads(text)
    urdf = raw["robot"]["urdf"]
    absolute = (urdf_dir() / urdf).as_posix()
    return text.replace(f'urdf = "{urdf}"', f'urdf = "{absolute}"', 1)


def bundled_scenario() -> dict[str, Any]:
    return tomllib.loads(bundled_scenario_text())


def numeric_leaves(doc: Any, path: tuple = ()) -> Iterator[tuple[tuple, Any]]:
    """``(path, value)`` of every int/float in a parsed TOML document (bools excluded); a path is
    a tuple of keys and list indices."""
    if isinstance(doc, dict):
        for k, v in doc.items():
            yield from numeric_leaves(v, (*path, k))
    elif isinstance(doc, list):
        for i, v in enumerate(doc):
            yield from numeric_leaves(v, (*path, i))
    elif isinstance(doc, (int, float)) and not isinstance(doc, bool):
        yield path, doc


def set_at(doc: Any, path: tuple, value: Any) -> None:
    for p in path[:-1]:
        doc = doc[p]
    doc[path[-1]] = value


def path_id(path: tuple) -> str:
    return ".".join(str(p) for p in path)


def write_scenario(folder: Path, text: str, name: str = "scenario.toml") -> Path:
    p = folder / name
    p.write_text(text, encoding="utf-8")
    return p


# -- URDFs
# -------------------------------------------------------------------------------------------
def bundled_urdf_text(name: str = "cicese_2dof.urdf") -> str:
    return (urdf_dir() / name).read_text(encoding="utf-8")


def inertial(mass: float = 1.0, inertia: float = 0.01) -> str:
    return (
        f'<inertial><origin xyz="0 0 -0.1" rpy="0 0 0"/><mass value="{mass}"/>'
        f'<inertia ixx="{inertia}" ixy="0" ixz="0" iyy="{inertia}" iyz="0" izz="{inertia}"/>'
        "</inertial>"
    )


def revolute_joint(name: str, parent: str, child: str, effort: float = 50.0) -> str:
    return (
        f'<joint name="{name}" type="revolute"><parent link="{parent}"/><child link="{child}"/>'
        f'<origin xyz="0 0 -0.3" rpy="0 0 0"/><axis xyz="0 1 0"/>'
        f'<limit lower="-3.14" upper="3.14" effort="{effort}" velocity="3"/></joint>'
    )


def fixed_joint(name: str, parent: str, child: str) -> str:
    return (
        f'<joint name="{name}" type="fixed"><parent link="{parent}"/><child link="{child}"/>'
        f'<origin xyz="0 0 -0.01" rpy="0 0 0"/></joint>'
    )


def serial_arm(n: int, name: str = "arm") -> str:
    """An n-joint serial arm of identical links (revolute joints about y)."""
    parts = ['<link name="base"/>']
    parent = "base"
    for i in range(1, n + 1):
        parts.append(f'<link name="l{i}">{inertial()}</link>')
        parts.append(revolute_joint(f"j{i}", parent, f"l{i}"))
        parent = f"l{i}"
    return f'<?xml version="1.0"?>\n<robot name="{name}">' + "".join(parts) + "</robot>\n"


def with_extra(urdf: str, xml: str) -> str:
    """``urdf`` with ``xml`` inserted before ``</robot>``."""
    head, sep, tail = urdf.rpartition("</robot>")
    return head + xml + sep + tail


# -- subprocesses
# -------------------------------------------------------------------------------------------
def cli_env(**extra: str) -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(
        [str(PACKAGE_PARENT), *filter(None, [env.get("PYTHONPATH")])]
    )
    env.update(extra)
    return env


def cli_command(*args: str) -> list[str]:
    return [sys.executable, "-m", "sfc_verify", *[str(a) for a in args]]


def run_subprocess(
    *args: str, cwd: Path, timeout: float = 300.0, **kw: Any
) -> subprocess.CompletedProcess:
    return subprocess.run(
        cli_command(*args),
        cwd=cwd,
        env=cli_env(),
        capture_output=True,
        text=True,
        timeout=timeout,
        **kw,
    )


def hidden_leftovers(folder: Path) -> list[str]:
    """Names of sfc-verify's hidden folders/files in ``folder``."""
    return sorted(p.name for p in folder.iterdir() if p.name.startswith(".sfc-verify"))


def tree(folder: Path) -> dict[str, bytes]:
    """Relative path -> content of every file under ``folder`` (empty when it does not exist)."""
    if not folder.exists():
        return {}
    return {
        str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()
    }


# -- a real verification, reused
# ----------------------------------------------------------------------------
def verify_function():
    """The pipeline's ``verify``."""
    from sfc_verify.pipeline import verify

    return verify


def quick_verification():
    """The bundled scenario verified without simulation."""
    return verify_function()(None, simulate=False)


def substitute(monkeypatch, original: Any, replacement: Any) -> None:
    """Bind ``replacement`` wherever ``original`` is bound in a module of sfc_verify."""
    for mod in _all_modules():
        for attr, value in list(vars(mod).items()):
            if value is original:
                monkeypatch.setattr(mod, attr, replacement)


def serve_verification(monkeypatch, verification) -> None:
    """Make every command's ``verify(...)`` return ``verification`` at once."""
    substitute(monkeypatch, verify_function(), lambda *a, **k: verification)
