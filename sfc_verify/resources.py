"""Locate the bundled data: URDFs (``urdf/``) and scenarios (``sim/``).

In the repository they are the top-level ``urdf/`` and ``sim/`` folders; in an installed wheel the
same files are the packages ``sfc_verify.urdf`` and ``sfc_verify.sim`` (see ``pyproject.toml``).
"""

from __future__ import annotations

import importlib.resources
from pathlib import Path

_REPO_ROOT = Path(__file__).resolve().parent.parent

#: The bundled default scenario: the paper's experiment on the CICESE arm.
DEFAULT_SCENARIO = "paper_cicese.toml"
#: The bundled default arm.
DEFAULT_URDF = "cicese_2dof.urdf"


def _data_dir(kind: str) -> Path:
    """The folder holding bundled files of ``kind`` ("urdf" or "sim"): inside the installed package,
    else the repository's top-level folder."""
    path = Path(str(importlib.resources.files("sfc_verify"))) / kind
    if path.is_dir():
        return path
    path = _REPO_ROOT / kind
    if path.is_dir():
        return path
    raise FileNotFoundError(f"bundled '{kind}' data not found (installation is incomplete)")


def urdf_dir() -> Path:
    """Folder of the bundled URDF files."""
    return _data_dir("urdf")


def sim_dir() -> Path:
    """Folder of the bundled scenario files."""
    return _data_dir("sim")


def bundled_urdfs() -> list[Path]:
    """All bundled URDF files, sorted by name."""
    return sorted(urdf_dir().glob("*.urdf"))


def resolve_urdf(name: str | Path, relative_to: Path | None = None) -> Path:
    """Resolve a URDF reference: an existing path, a path relative to ``relative_to``, or the name
    of a bundled file (``cicese_2dof`` or ``cicese_2dof.urdf``). Returns the path even if it does
    not exist, so that the loader reports the missing file by name."""
    p = Path(name)
    if p.is_absolute() or p.exists():
        return p
    if relative_to is not None and (relative_to / p).exists():
        return relative_to / p
    stem = p.name if p.suffix == ".urdf" else p.name + ".urdf"
    bundled = urdf_dir() / stem
    if bundled.exists():
        return bundled
    return p if relative_to is None else relative_to / p


def resolve_scenario(name: str | Path | None) -> Path:
    """Resolve a scenario reference (path or bundled name); ``None`` is the bundled default."""
    if name is None:
        return sim_dir() / DEFAULT_SCENARIO
    p = Path(name)
    if p.exists() or p.is_absolute():
        return p
    stem = p.name if p.suffix == ".toml" else p.name + ".toml"
    bundled = sim_dir() / stem
    return bundled if bundled.exists() else p


def display_path(path: str | Path) -> str:
    """``bundled:NAME`` for a bundled file (so records do not depend on the install location), else
    the absolute path."""
    path = Path(path).resolve()
    for folder in (urdf_dir(), sim_dir()):
        try:
            return f"bundled:{path.relative_to(folder.resolve())}"
        except ValueError:
            continue
    return str(path)


def displayed_source(source: str) -> str:
    """A warning's or error's source as records show it: a file as :func:`display_path` names it,
    other sources (``--lock``, ``what-if``) as they are."""
    return display_path(source) if Path(source).is_file() else source
