"""Load and validate a URDF of a serial revolute arm.

The XML is checked first, with errors that name the file, the element and the problem (a missing
file, malformed XML, a joint that is not revolute/continuous/fixed, a link with non-positive mass or
an inertia that is not positive definite, a branching tree, missing limits). Only then is it handed
to Pinocchio. Continuous joints are loaded as revolute joints without position limits, so that
q is always a vector of n angles (rad) — Pinocchio's own continuous joint uses (cos q, sin q).
"""

from __future__ import annotations

import contextlib
import copy
import hashlib
import math
import os
import sys
import tempfile
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from sfc_verify.errors import InputError

_MOVABLE = ("revolute", "continuous")
_REJECTED = {
    "prismatic": "prismatic joints are not supported (the stability analysis is for revolute arms)",
    "floating": "floating joints are not supported (fixed-base serial arms only)",
    "planar": "planar joints are not supported (fixed-base serial arms only)",
}


#: Plausibility limits: far beyond any arm, but below the magnitudes at which M(q), g(q) and their
#: interval enclosures under- or overflow double precision (products like m l^2 dq^2 must stay
#: finite).
MIN_MASS_KG = 1e-9
MAX_MASS_KG = 1e9
MAX_INERTIA_KG_M2 = 1e9
MAX_LENGTH_M = 1e3


def _origin(source: Path, el: ET.Element | None, what: str, max_xyz: float) -> None:
    """``<origin xyz rpy>``: three finite numbers each (urdfdom would otherwise drop the
    element)."""
    if el is None:
        return
    xyz = _vec(source, el, "xyz", what, "0 0 0")
    _vec(source, el, "rpy", what, "0 0 0")
    if np.max(np.abs(xyz)) > max_xyz:
        raise InputError(
            source, what, f"xyz offset {np.max(np.abs(xyz)):g} m exceeds {max_xyz:g} m"
        )


@dataclass(frozen=True)
class JointSpec:
    """What the URDF says about one movable joint (SI units)."""

    name: str
    type: str  # "revolute" or "continuous"
    parent: str
    child: str
    lower: float | None  # rad; None for continuous
    upper: float | None
    effort: float  # N m; inf when the URDF gives none (continuous joint without <limit>)
    velocity: float  # rad/s; inf when not given
    damping: float  # viscous friction f_v, N m s/rad
    friction: float  # Coulomb friction f_c, N m


@dataclass(frozen=True)
class UrdfArm:
    """A validated URDF: the robot name, its movable joints in chain order, the Pinocchio model."""

    path: Path
    name: str
    joints: tuple[JointSpec, ...]
    model: pin.Model
    sha256: str


def _num(source: Path, el: ET.Element, attr: str, what: str, default: float | None = None) -> float:
    raw = el.get(attr)
    if raw is None:
        if default is not None:
            return default
        raise InputError(source, what, f"attribute '{attr}' is missing")
    try:
        value = float(raw)
    except ValueError:
        raise InputError(source, what, f"attribute '{attr}'='{raw}' is not a number") from None
    if not math.isfinite(value):
        raise InputError(source, what, f"attribute '{attr}'='{raw}' is not finite")
    return value


def _vec(source: Path, el: ET.Element | None, attr: str, what: str, default: str) -> np.ndarray:
    raw = default if el is None else el.get(attr, default)
    try:
        v = np.array([float(x) for x in raw.split()])
    except ValueError:
        raise InputError(source, what, f"attribute '{attr}'='{raw}' is not three numbers") from None
    if v.shape != (3,) or not np.all(np.isfinite(v)):
        raise InputError(source, what, f"attribute '{attr}'='{raw}' is not three finite numbers")
    return v


def _check_inertial(source: Path, link: ET.Element) -> None:
    name = link.get("name")
    inertial = link.find("inertial")
    if inertial is None:
        return
    what = f"link '{name}' <inertial>"
    mass_el = inertial.find("mass")
    if mass_el is None:
        raise InputError(source, what, "has no <mass>")
    mass = _num(source, mass_el, "value", what + " <mass>")
    if mass <= 0.0:
        raise InputError(source, what, f"mass {mass:g} kg is not positive")
    if not MIN_MASS_KG <= mass <= MAX_MASS_KG:
        raise InputError(
            source,
            what,
            f"mass {mass:g} kg is outside [{MIN_MASS_KG:g}, {MAX_MASS_KG:g}] kg "
            "(the certified bounds would under- or overflow double precision)",
        )
    _origin(source, inertial.find("origin"), what + " <origin>", MAX_LENGTH_M)
    inertia_el = inertial.find("inertia")
    if inertia_el is None:
        raise InputError(source, what, "has no <inertia>")
    # All six are required by the URDF specification; urdfdom (Pinocchio's parser) silently drops
    # the rotational inertia when an off-diagonal one is missing, so a default of 0 here would hide
    # that.
    names = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
    absent = [k for k in names if inertia_el.get(k) is None]
    if absent:
        raise InputError(
            source,
            what + " <inertia>",
            f"attribute '{absent[0]}' is missing (the URDF "
            "specification requires all six: ixx ixy ixz iyy iyz izz)",
        )
    vals = {k: _num(source, inertia_el, k, what + " <inertia>") for k in names}
    I = np.array(
        [
            [vals["ixx"], vals["ixy"], vals["ixz"]],
            [vals["ixy"], vals["iyy"], vals["iyz"]],
            [vals["ixz"], vals["iyz"], vals["izz"]],
        ]
    )
    eig = np.linalg.eigvalsh(I)
    if eig[-1] > MAX_INERTIA_KG_M2:
        raise InputError(
            source,
            what,
            f"inertia {eig[-1]:g} kg m^2 exceeds {MAX_INERTIA_KG_M2:g} kg m^2 "
            "(the certified bounds would overflow double precision)",
        )
    if eig[0] <= 0.0:
        raise InputError(
            source,
            what,
            f"inertia tensor is not positive definite "
            f"(eigenvalues {', '.join(f'{e:.6g}' for e in eig)} kg m^2)",
        )
    if eig[0] + eig[1] < eig[2] * (1 - 1e-12):
        raise InputError(
            source,
            what,
            "inertia tensor violates the triangle inequality "
            f"(principal moments {', '.join(f'{e:.6g}' for e in eig)} kg m^2): "
            "no rigid body has it",
        )


def load_urdf(path: str | Path) -> UrdfArm:
    """Validate the URDF at ``path`` and build its Pinocchio model.

    Raises:
        InputError: for every problem listed in the module docstring.
    """
    source = Path(path)
    if not source.is_file():
        raise InputError(source, "", "file not found" if not source.exists() else "not a file")
    data = source.read_bytes()
    try:
        root = ET.fromstring(data)
    except ET.ParseError as exc:
        raise InputError(
            source, f"line {exc.position[0]}, column {exc.position[1]}", f"malformed XML ({exc})"
        ) from None
    if root.tag != "robot":
        raise InputError(source, f"<{root.tag}>", "the root element must be <robot>")
    links = {}
    for link in root.findall("link"):
        name = link.get("name")
        if not name:
            raise InputError(source, "<link>", "a link has no name")
        if name in links:
            raise InputError(source, f"link '{name}'", "defined twice")
        links[name] = link
        _check_inertial(source, link)
    if not links:
        raise InputError(source, "<robot>", "has no <link>")

    joints = root.findall("joint")
    children_of: dict[str, list[ET.Element]] = {}
    parent_of: dict[str, str] = {}
    joint_names: set[str] = set()
    for j in joints:
        jname = j.get("name")
        if not jname:
            raise InputError(source, "<joint>", "a joint has no name")
        what = f"joint '{jname}'"
        if jname in joint_names:
            raise InputError(source, what, "defined twice")
        joint_names.add(jname)
        if j.find("mimic") is not None:
            raise InputError(
                source,
                what + " <mimic>",
                "mimic joints are not supported (every joint is an "
                "independent degree of freedom in the analysis)",
            )
        _origin(source, j.find("origin"), what + " <origin>", MAX_LENGTH_M)
        jtype = j.get("type")
        if jtype in _REJECTED:
            raise InputError(source, what, f"type '{jtype}': {_REJECTED[jtype]}")
        if jtype not in (*_MOVABLE, "fixed"):
            raise InputError(
                source,
                what,
                f"unknown joint type '{jtype}' (expected revolute, continuous or fixed)",
            )
        p_el, c_el = j.find("parent"), j.find("child")
        if p_el is None or c_el is None:
            raise InputError(source, what, "needs both <parent link=...> and <child link=...>")
        # str(): a missing attribute is reported as link 'None' (no such link is defined)
        parent, child = str(p_el.get("link")), str(c_el.get("link"))
        for role, ln in (("parent", parent), ("child", child)):
            if ln not in links:
                raise InputError(source, what, f"{role} link '{ln}' is not defined")
        if child in parent_of:
            raise InputError(source, what, f"link '{child}' already has a parent joint: not a tree")
        parent_of[child] = jname
        children_of.setdefault(parent, []).append(j)
    roots = [ln for ln in links if ln not in parent_of]
    if len(roots) != 1:
        raise InputError(source, "<robot>", f"expected one root link, found {len(roots)}: {roots}")
    for parent, js in children_of.items():
        if len(js) > 1:
            names = ", ".join(f"'{j.get('name')}'" for j in js)
            raise InputError(
                source,
                f"link '{parent}'",
                f"is the parent of {len(js)} joints ({names}): branching trees are not "
                "supported, the arm must be a serial chain",
            )

    # Walk the chain from the root; collect the movable joints in order.
    specs: list[JointSpec] = []
    cur, seen = roots[0], {roots[0]}
    while cur in children_of:
        j = children_of[cur][0]
        jname = j.get("name")
        child = _child_link(j)
        if child in seen:  # pragma: no cover - excluded by the single-parent check
            raise InputError(source, f"joint '{jname}'", "closes a cycle")
        seen.add(child)
        if j.get("type") in _MOVABLE:
            specs.append(_joint_spec(source, j))
        cur = child
    if not specs:
        raise InputError(source, "<robot>", "has no revolute or continuous joint")
    for spec in specs:  # a joint that moves no mass makes M(q) singular
        if not _subtree_has_mass(links, children_of, spec.child):
            raise InputError(
                source, f"joint '{spec.name}'", "moves no link with mass (M(q) would be singular)"
            )

    model = _build_pinocchio(source, root)
    if model.nq != len(specs) or model.nv != len(specs):
        raise InputError(
            source,
            "<robot>",
            f"Pinocchio built nq={model.nq}, nv={model.nv} for {len(specs)} revolute joints",
        )
    pin_names = list(model.names)[1:]
    if pin_names != [s.name for s in specs]:
        raise InputError(
            source, "<robot>", f"Pinocchio joint order {pin_names} differs from the chain"
        )
    _check_dynamics(source, model)
    return UrdfArm(
        path=source,
        name=root.get("name") or source.stem,
        joints=tuple(specs),
        model=model,
        sha256=hashlib.sha256(data).hexdigest(),
    )


def _subtree_has_mass(links: dict, children_of: dict, link: str) -> bool:
    while True:
        inertial = links[link].find("inertial")
        if inertial is not None:
            return True
        if link not in children_of:
            return False
        link = children_of[link][0].find("child").get("link")


def _joint_spec(source: Path, j: ET.Element) -> JointSpec:
    jname = j.get("name")
    what = f"joint '{jname}'"
    jtype = j.get("type")
    axis = _vec(source, j.find("axis"), "xyz", what + " <axis>", "1 0 0")
    if np.linalg.norm(axis) < 1e-12:
        raise InputError(source, what + " <axis>", "axis is the zero vector")
    lim = j.find("limit")
    if jtype == "revolute" and lim is None:
        raise InputError(source, what, "a revolute joint needs <limit lower upper effort velocity>")
    lower = upper = None
    effort = velocity = math.inf
    if lim is not None:
        effort = _num(source, lim, "effort", what + " <limit>")
        velocity = _num(source, lim, "velocity", what + " <limit>")
        if effort <= 0.0:
            raise InputError(source, what + " <limit>", f"effort {effort:g} N m is not positive")
        if velocity <= 0.0:
            raise InputError(
                source, what + " <limit>", f"velocity {velocity:g} rad/s is not positive"
            )
        if jtype == "revolute":
            lower = _num(source, lim, "lower", what + " <limit>", 0.0)
            upper = _num(source, lim, "upper", what + " <limit>", 0.0)
            if not lower < upper:
                absent = [a for a in ("lower", "upper") if lim.get(a) is None]
                raise InputError(
                    source,
                    what + " <limit>",
                    f"lower {lower:g} rad is not below upper {upper:g} rad"
                    + (
                        f" ({' and '.join(absent)} absent: 0 by the URDF specification)"
                        if absent
                        else ""
                    ),
                )
    dyn = j.find("dynamics")
    damping = _num(source, dyn, "damping", what + " <dynamics>", 0.0) if dyn is not None else 0.0
    friction = _num(source, dyn, "friction", what + " <dynamics>", 0.0) if dyn is not None else 0.0
    if damping < 0.0 or friction < 0.0:
        raise InputError(source, what + " <dynamics>", "damping and friction must be >= 0")
    return JointSpec(
        name=str(jname),
        type=str(jtype),
        parent=_parent_link(j),
        child=_child_link(j),
        lower=lower,
        upper=upper,
        effort=effort,
        velocity=velocity,
        damping=damping,
        friction=friction,
    )


def _build_pinocchio(source: Path, root: ET.Element) -> pin.Model:
    """Pinocchio model with continuous joints turned into unlimited revolute joints."""
    root = copy.deepcopy(root)
    for j in root.findall("joint"):
        if j.get("type") == "continuous":
            j.set("type", "revolute")
            lim = j.find("limit")
            if lim is None:
                lim = ET.SubElement(j, "limit", {"effort": "1e30", "velocity": "1e30"})
            lim.set("lower", "-1e30")
            lim.set("upper", "1e30")
    xml = ET.tostring(root, encoding="unicode")
    with _captured_stderr() as log:
        try:
            model = pin.buildModelFromXML(xml)
        except Exception as exc:  # noqa: BLE001 - Pinocchio raises plain RuntimeError/ValueError
            model, failure = None, str(exc)
    # urdfdom reports elements it could not read on stderr and carries on without them (an inertial
    # dropped means wrong dynamics), so any message from it is an error.
    messages = [
        ln.strip()
        for ln in log.text.splitlines()
        if ln.strip() and not ln.strip().startswith("at line")
    ]
    if messages:
        raise InputError(
            source,
            "<robot>",
            "urdfdom (Pinocchio's URDF parser) rejected it: "
            + "; ".join(m.removeprefix("Error:").strip() for m in messages[:3]),
        )
    if model is None:
        raise InputError(source, "<robot>", f"Pinocchio could not build the model: {failure}")
    return model


class _Log:
    text = ""


@contextlib.contextmanager
def _captured_stderr():
    """Capture what C++ code writes on file descriptor 2 (urdfdom's console bridge) into
    ``.text``."""
    log = _Log()
    sys.stderr.flush()
    saved = os.dup(2)
    with tempfile.TemporaryFile(mode="w+b") as tmp:
        os.dup2(tmp.fileno(), 2)
        try:
            yield log
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            tmp.seek(0)
            log.text = tmp.read().decode("utf-8", "replace")


def _check_dynamics(source: Path, model: pin.Model) -> None:
    """M(0) finite and positive definite, g(0) finite: a last guard against magnitudes that
    overflow."""
    data = model.createData()
    q = np.zeros(model.nq)
    M = pin.crba(model, data, q)
    M = np.triu(M) + np.triu(M, 1).T
    g = pin.computeGeneralizedGravity(model, data, q)
    if not (np.all(np.isfinite(M)) and np.all(np.isfinite(g))):
        raise InputError(
            source,
            "<robot>",
            "M(q) or g(q) at q = 0 is not finite: masses, inertias or lengths "
            "are too large for double precision",
        )
    lam = np.linalg.eigvalsh(M)
    if not lam[0] > 1e-12 * lam[-1]:
        raise InputError(
            source,
            "<robot>",
            f"M(q) at q = 0 is singular (eigenvalues {lam[0]:.3g} .. {lam[-1]:.3g} "
            "kg m^2): a joint moves no inertia about its axis",
        )


def _child_link(j: ET.Element) -> str:
    """The child link's name of a joint already checked to have one."""
    el = j.find("child")
    return str(el.get("link")) if el is not None else ""


def _parent_link(j: ET.Element) -> str:
    el = j.find("parent")
    return str(el.get("link")) if el is not None else ""
