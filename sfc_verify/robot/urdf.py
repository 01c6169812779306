"""Load and validate a URDF of a serial revolute arm.

The XML is checked first, with errors that name the file, the element and the problem (a missing
file, malformed XML, a joint that is not revolute/continuous/fixed, a link with non-positive mass or
an inertia that is not positive definite, a branching tree, missing limits). Only then is it handed
to Pinocchio. Continuous joints are loaded as revolute joints without position limits, so that
q is always a vector of n angles (rad) — Pinocchio's own continuous joint uses (cos q, sin q).
"""

from __future__ import annotations

import copy
import hashlib
import math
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
    raw = default if el is None or el.get(attr) is None else el.get(attr)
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
    inertia_el = inertial.find("inertia")
    if inertia_el is None:
        raise InputError(source, what, "has no <inertia>")
    vals = {k: _num(source, inertia_el, k, what + " <inertia>", 0.0 if k[1] != k[2] else None)
            for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")}
    I = np.array([[vals["ixx"], vals["ixy"], vals["ixz"]],
                  [vals["ixy"], vals["iyy"], vals["iyz"]],
                  [vals["ixz"], vals["iyz"], vals["izz"]]])
    eig = np.linalg.eigvalsh(I)
    if eig[0] <= 0.0:
        raise InputError(source, what, f"inertia tensor is not positive definite "
                                       f"(eigenvalues {', '.join(f'{e:.6g}' for e in eig)} kg m^2)")
    if eig[0] + eig[1] < eig[2] * (1 - 1e-12):
        raise InputError(source, what, "inertia tensor violates the triangle inequality "
                                       f"(principal moments {', '.join(f'{e:.6g}' for e in eig)} kg m^2): "
                                       "no rigid body has it")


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
        raise InputError(source, f"line {exc.position[0]}, column {exc.position[1]}",
                         f"malformed XML ({exc})") from None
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
    for j in joints:
        jname = j.get("name") or "?"
        what = f"joint '{jname}'"
        jtype = j.get("type")
        if jtype in _REJECTED:
            raise InputError(source, what, f"type '{jtype}': {_REJECTED[jtype]}")
        if jtype not in (*_MOVABLE, "fixed"):
            raise InputError(source, what, f"unknown joint type '{jtype}' "
                                           "(expected revolute, continuous or fixed)")
        p_el, c_el = j.find("parent"), j.find("child")
        if p_el is None or c_el is None:
            raise InputError(source, what, "needs both <parent link=...> and <child link=...>")
        parent, child = p_el.get("link"), c_el.get("link")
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
            raise InputError(source, f"link '{parent}'",
                             f"is the parent of {len(js)} joints ({names}): branching trees are not "
                             "supported, the arm must be a serial chain")

    # Walk the chain from the root; collect the movable joints in order.
    specs: list[JointSpec] = []
    link, seen = roots[0], {roots[0]}
    while link in children_of:
        j = children_of[link][0]
        jname = j.get("name")
        child = j.find("child").get("link")
        if child in seen:  # pragma: no cover - excluded by the single-parent check
            raise InputError(source, f"joint '{jname}'", "closes a cycle")
        seen.add(child)
        if j.get("type") in _MOVABLE:
            specs.append(_joint_spec(source, j))
        link = child
    if not specs:
        raise InputError(source, "<robot>", "has no revolute or continuous joint")
    moving_mass = _subtree_has_mass(links, children_of, specs[0].child)
    if not moving_mass:
        raise InputError(source, f"joint '{specs[0].name}'", "moves no link with mass")

    model = _build_pinocchio(source, root)
    if model.nq != len(specs) or model.nv != len(specs):
        raise InputError(source, "<robot>", f"Pinocchio built nq={model.nq}, nv={model.nv} for "
                                            f"{len(specs)} revolute joints")
    names = list(model.names)[1:]
    if names != [s.name for s in specs]:
        raise InputError(source, "<robot>", f"Pinocchio joint order {names} differs from the chain")
    return UrdfArm(path=source, name=root.get("name") or source.stem, joints=tuple(specs),
                   model=model, sha256=hashlib.sha256(data).hexdigest())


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
            raise InputError(source, what + " <limit>", f"velocity {velocity:g} rad/s is not positive")
        if jtype == "revolute":
            lower = _num(source, lim, "lower", what + " <limit>", 0.0)
            upper = _num(source, lim, "upper", what + " <limit>", 0.0)
            if not lower < upper:
                raise InputError(source, what + " <limit>", f"lower {lower:g} rad is not below upper {upper:g} rad")
    dyn = j.find("dynamics")
    damping = _num(source, dyn, "damping", what + " <dynamics>", 0.0) if dyn is not None else 0.0
    friction = _num(source, dyn, "friction", what + " <dynamics>", 0.0) if dyn is not None else 0.0
    if damping < 0.0 or friction < 0.0:
        raise InputError(source, what + " <dynamics>", "damping and friction must be >= 0")
    return JointSpec(name=jname, type=jtype, parent=j.find("parent").get("link"),
                     child=j.find("child").get("link"), lower=lower, upper=upper, effort=effort,
                     velocity=velocity, damping=damping, friction=friction)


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
    try:
        return pin.buildModelFromXML(ET.tostring(root, encoding="unicode"))
    except Exception as exc:  # noqa: BLE001 - Pinocchio raises plain RuntimeError/ValueError
        raise InputError(source, "<robot>", f"Pinocchio could not build the model: {exc}") from None
