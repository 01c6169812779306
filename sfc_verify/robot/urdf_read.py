"""Read the links and joints of a URDF into plain records, collecting every problem of the file.

The checks are those of the URDF specification and of what urdfdom (Pinocchio's parser) would
otherwise silently drop or misread, plus plausibility limits that keep the certified bounds inside
double precision. What real exporters write and Pinocchio reads sensibly is accepted, with a warning
where it is suspicious:

- a link without ``<inertial>`` or with mass 0 is massless (Pinocchio gives it zero inertia);
- an inertia tensor that is positive semi-definite is accepted (a thin rod, a point mass); one that
  violates the triangle inequality of principal moments is a warning (a CAD rounding, no rigid body
  has it), a negative eigenvalue an error;
- ``<limit effort="0">``, ``velocity="0"`` and ``lower = upper`` are exporter placeholders: read as
  "not given" (effort and velocity inf, no position limits), with a warning.

Size limits (refused before anything else reads the file; far above any real arm): at most
:data:`MAX_URDF_BYTES` bytes, :data:`MAX_XML_DEPTH` nested elements, :data:`MAX_LINKS` links and
:data:`MAX_JOINTS` joints. Pinocchio's URDF parser recurses once per link of a chain and overflows
the stack (a segmentation fault, not an exception) at about 4000 links.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from sfc_verify.errors import InputError
from sfc_verify.robot.findings import Findings

MAX_URDF_BYTES = 64 * 1024 * 1024
MAX_XML_DEPTH = 64
MAX_LINKS = 1000
MAX_JOINTS = 1000

#: Plausibility limits: far beyond any arm, but below the magnitudes at which M(q), g(q) and their
#: interval enclosures under- or overflow double precision (products like m l^2 dq^2 must stay
#: finite). A mass of exactly 0 is a massless link.
MIN_MASS_KG = 1e-9
MAX_MASS_KG = 1e9
MAX_INERTIA_KG_M2 = 1e9
MAX_LENGTH_M = 1e3
#: Relative tolerance of the semi-definiteness and triangle-inequality checks (rounding of the
#: six decimal numbers of a tensor).
INERTIA_RTOL = 1e-9
#: Moments below this are zero (rounding in a massless link's tensor; a 1 mg sphere of 1 mm radius
#: has 4e-13 kg m^2).
INERTIA_ATOL_KG_M2 = 1e-15

MOVABLE = ("revolute", "continuous", "prismatic")
REJECTED = {
    "floating": "floating joints are not supported (fixed-base arms only)",
    "planar": "planar joints are not supported (fixed-base arms only)",
}
HOW_TO_LOCK = (
    "--lock NAME=VALUE on the command line, or [robot] lock = {NAME = VALUE} in a scenario"
)


@dataclass
class LinkRecord:
    """One ``<link>``: mass (kg, 0 when massless), inertia about the centre of mass (kg m^2)."""

    name: str
    mass: float = 0.0
    inertia: np.ndarray | None = None
    #: (element, problem) of physically impossible values (negative mass, indefinite inertia, ...):
    #: errors when a movable joint carries the link, warnings when it is part of the fixed base (its
    #: inertia then never enters the dynamics).
    physical: list[tuple[str, str]] = field(default_factory=list)


@dataclass
class JointRecord:
    """One ``<joint>`` as read (SI units; rad or m). ``valid`` is False when an error was found in
    it: later stages then leave it out of their own checks."""

    name: str
    type: str
    parent: str
    child: str
    valid: bool = True
    mimic: str | None = None
    mimic_multiplier: float = 1.0
    mimic_offset: float = 0.0
    lower: float | None = None  # None: no position limits (continuous, or not given)
    upper: float | None = None
    effort: float = math.inf  # inf: not given
    velocity: float = math.inf
    damping: float = 0.0
    friction: float = 0.0
    placeholders: list[str] = field(default_factory=list)

    @property
    def unit(self) -> str:
        return "m" if self.type == "prismatic" else "rad"


@dataclass
class UrdfDocument:
    """What the file holds: the robot name, the parsed XML root, links by name, joints in order."""

    name: str
    root: ET.Element
    links: dict[str, LinkRecord]
    joints: list[JointRecord]


def scenario_joint_table(name: str) -> str:
    """The scenario table of per-joint values of joint ``name``: ``[robot.joints.NAME]`` (the
    name quoted when it is not a bare TOML key)."""
    bare = name and all(c.isascii() and (c.isalnum() or c in "_-") for c in name)
    quoted = name if bare else '"' + name.replace("\\", "\\\\").replace('"', '\\"') + '"'
    return f"[robot.joints.{quoted}]"


def parse_xml(source: Path, data: bytes) -> ET.Element:
    """Parse ``data`` after the size and nesting limits; the root must be ``<robot>``."""
    if len(data) > MAX_URDF_BYTES:
        raise InputError(
            source,
            "",
            f"{len(data)} bytes exceeds the limit of {MAX_URDF_BYTES} bytes for a URDF",
        )
    parser: ET.XMLPullParser = ET.XMLPullParser(events=("start", "end"))
    depth, root = 0, None
    try:
        parser.feed(data)
        parser.close()
        events: Any = parser.read_events()  # (event, Element) pairs for start/end events
        for event, el in events:
            depth += 1 if event == "start" else -1
            if depth == 0:
                root = el
            if depth > MAX_XML_DEPTH:
                raise InputError(
                    source,
                    f"<{el.tag}>",
                    f"elements nested more than {MAX_XML_DEPTH} deep, the limit (no URDF needs "
                    "that many)",
                )
    except ET.ParseError as exc:
        raise InputError(
            source, f"line {exc.position[0]}, column {exc.position[1]}", f"malformed XML ({exc})"
        ) from None
    if root is None:  # pragma: no cover - close() raises on a document without an element
        raise InputError(source, "", "malformed XML (no element)")
    if root.tag != "robot":
        raise InputError(source, f"<{root.tag}>", "the root element must be <robot>")
    return root


def num(source: Path, el: ET.Element, attr: str, what: str, default: float | None = None) -> float:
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


def vec3(source: Path, el: ET.Element | None, attr: str, what: str, default: str) -> np.ndarray:
    raw = el.get(attr) if el is not None else None
    raw = default if raw is None else raw
    try:
        v = np.array([float(x) for x in raw.split()])
    except ValueError:
        raise InputError(source, what, f"attribute '{attr}'='{raw}' is not three numbers") from None
    if v.shape != (3,) or not np.all(np.isfinite(v)):
        raise InputError(source, what, f"attribute '{attr}'='{raw}' is not three finite numbers")
    return v


def _origin(source: Path, el: ET.Element | None, what: str) -> None:
    """``<origin xyz rpy>``: three finite numbers each (urdfdom would otherwise drop the
    element)."""
    if el is None:
        return
    xyz = vec3(source, el, "xyz", what, "0 0 0")
    vec3(source, el, "rpy", what, "0 0 0")
    if np.max(np.abs(xyz)) > MAX_LENGTH_M:
        raise InputError(
            source, what, f"xyz offset {np.max(np.abs(xyz)):g} m exceeds {MAX_LENGTH_M:g} m"
        )


def _attempt(found: Findings, check, *args):
    """Run one check; an InputError becomes a finding (returns None), else the check's value."""
    try:
        return check(*args)
    except InputError as exc:
        found.add(exc)
        return None


def read_document(source: Path, root: ET.Element, found: Findings) -> UrdfDocument:
    """Every link and joint of ``root``; problems go to ``found`` (nothing is raised)."""
    link_els, joint_els = root.findall("link"), root.findall("joint")
    for what, els, limit in (("links", link_els, MAX_LINKS), ("joints", joint_els, MAX_JOINTS)):
        if len(els) > limit:
            raise InputError(
                source,
                "<robot>",
                f"{len(els)} {what} exceed the limit of {limit} {what} (Pinocchio's URDF parser "
                "recurses once per link and overflows the stack on long chains)",
            )
    links: dict[str, LinkRecord] = {}
    for el in link_els:
        name = el.get("name")
        if not name:
            found.error("<link>", "a link has no name")
            continue
        if name in links:
            found.error(f"link '{name}'", "defined twice")
            continue
        links[name] = _read_link(source, name, el, found)
    if not link_els:
        found.error("<robot>", "has no <link>")
    joints: list[JointRecord] = []
    names: set[str] = set()
    for el in joint_els:
        name = el.get("name")
        if not name:
            found.error("<joint>", "a joint has no name")
            continue
        if name in names:
            found.error(f"joint '{name}'", "defined twice")
            continue
        names.add(name)
        joints.append(_read_joint(source, name, el, links, found))
    return UrdfDocument(root.get("name") or source.stem, root, links, joints)


def _read_link(source: Path, name: str, link: ET.Element, found: Findings) -> LinkRecord:
    rec = LinkRecord(name)
    inertial = link.find("inertial")
    if inertial is None:
        return rec
    what = f"link '{name}' <inertial>"
    mass_el = inertial.find("mass")
    if mass_el is None:
        found.error(what, "has no <mass>")
    else:
        mass = _attempt(found, num, source, mass_el, "value", what + " <mass>")
        if mass is not None:
            if mass < 0.0:
                rec.physical.append((what, f"mass {mass:g} kg is not positive"))
            elif mass != 0.0 and not MIN_MASS_KG <= mass <= MAX_MASS_KG:
                rec.physical.append(
                    (
                        what,
                        f"mass {mass:g} kg is outside [{MIN_MASS_KG:g}, {MAX_MASS_KG:g}] kg (the "
                        "certified bounds would under- or overflow double precision; 0 = massless)",
                    )
                )
            else:
                rec.mass = mass
    _attempt(found, _origin, source, inertial.find("origin"), what + " <origin>")
    inertia_el = inertial.find("inertia")
    if inertia_el is None:
        found.error(what, "has no <inertia>")
        return rec
    # All six are required by the URDF specification; urdfdom (Pinocchio's parser) silently drops
    # the rotational inertia when an off-diagonal one is missing, so a default of 0 would hide it.
    keys = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
    absent = [k for k in keys if inertia_el.get(k) is None]
    if absent:
        found.error(
            what + " <inertia>",
            f"attribute '{absent[0]}' is missing (the URDF specification requires all six: "
            "ixx ixy ixz iyy iyz izz)",
        )
        return rec
    vals = {k: _attempt(found, num, source, inertia_el, k, what + " <inertia>") for k in keys}
    if any(v is None for v in vals.values()):
        return rec
    I = np.array(
        [
            [vals["ixx"], vals["ixy"], vals["ixz"]],
            [vals["ixy"], vals["iyy"], vals["iyz"]],
            [vals["ixz"], vals["iyz"], vals["izz"]],
        ]
    )
    eig = np.linalg.eigvalsh(I)
    moments = ", ".join(f"{e:.6g}" for e in eig)
    scale = max(abs(eig[-1]), abs(eig[0]))
    tol = INERTIA_RTOL * scale + INERTIA_ATOL_KG_M2
    if scale > MAX_INERTIA_KG_M2:
        rec.physical.append(
            (
                what,
                f"inertia {scale:g} kg m^2 exceeds {MAX_INERTIA_KG_M2:g} kg m^2 "
                "(the certified bounds would overflow double precision)",
            )
        )
        return rec
    if eig[0] < -tol:
        rec.physical.append(
            (
                what,
                f"inertia tensor is not positive semi-definite (eigenvalues {moments} kg m^2): "
                "no body has a negative moment of inertia",
            )
        )
        return rec
    if eig[0] + eig[1] < eig[2] - tol:
        found.warn(
            what,
            f"inertia tensor violates the triangle inequality (principal moments {moments} kg "
            "m^2; no rigid body has it: rounded or made up): used as given, as Pinocchio does",
            "urdf.triangle-inequality",
        )
    if rec.mass == 0.0 and scale > tol and mass_el is not None:
        found.warn(
            what,
            f"mass 0 kg with a rotational inertia (largest moment {scale:g} kg m^2): not a rigid "
            "body; the inertia is used as given, as Pinocchio does",
            "urdf.massless-inertia",
        )
    rec.inertia = I
    return rec


def _read_joint(
    source: Path, name: str, j: ET.Element, links: dict[str, LinkRecord], found: Findings
) -> JointRecord:
    what = f"joint '{name}'"
    errors_before = len(found.errors)
    jtype = j.get("type") or ""
    p_el, c_el = j.find("parent"), j.find("child")
    parent = p_el.get("link") if p_el is not None else None
    child = c_el.get("link") if c_el is not None else None
    rec = JointRecord(name, jtype, parent or "", child or "")
    if jtype in REJECTED:
        found.error(what, f"type '{jtype}': {REJECTED[jtype]}")
    elif jtype not in (*MOVABLE, "fixed"):
        found.error(
            what,
            f"unknown joint type '{jtype}' (expected revolute, continuous, prismatic or fixed)",
        )
    if p_el is None or c_el is None:
        found.error(what, "needs both <parent link=...> and <child link=...>")
    else:
        for role, ln in (("parent", parent), ("child", child)):
            if ln not in links:
                found.error(what, f"{role} link '{ln}' is not defined")
    _attempt(found, _origin, source, j.find("origin"), what + " <origin>")
    mimic = j.find("mimic")
    if mimic is not None and jtype != "fixed":
        rec.mimic = mimic.get("joint") or ""
        mult = _attempt(found, num, source, mimic, "multiplier", what + " <mimic>", 1.0)
        off = _attempt(found, num, source, mimic, "offset", what + " <mimic>", 0.0)
        rec.mimic_multiplier = 1.0 if mult is None else mult
        rec.mimic_offset = 0.0 if off is None else off
    if jtype in MOVABLE:
        axis = _attempt(found, vec3, source, j.find("axis"), "xyz", what + " <axis>", "1 0 0")
        if axis is not None and np.linalg.norm(axis) < 1e-12:
            found.error(what + " <axis>", "axis is the zero vector")
        _read_limits(source, rec, j, found)
        dyn = j.find("dynamics")
        if dyn is not None:
            damping = _attempt(found, num, source, dyn, "damping", what + " <dynamics>", 0.0)
            friction = _attempt(found, num, source, dyn, "friction", what + " <dynamics>", 0.0)
            if damping is not None and friction is not None:
                if damping < 0.0 or friction < 0.0:
                    found.error(what + " <dynamics>", "damping and friction must be >= 0")
                else:
                    rec.damping, rec.friction = damping, friction
    rec.valid = len(found.errors) == errors_before
    return rec


def _read_limits(source: Path, rec: JointRecord, j: ET.Element, found: Findings) -> None:
    what = f"joint '{rec.name}' <limit>"
    lim = j.find("limit")
    if lim is None:
        if rec.type != "continuous":
            found.error(
                f"joint '{rec.name}'",
                f"a {rec.type} joint needs <limit lower upper effort velocity> "
                "(the URDF specification; urdfdom refuses it)",
            )
        return
    unit = "N m" if rec.type != "prismatic" else "N"
    vunit = "rad/s" if rec.type != "prismatic" else "m/s"
    effort = _attempt(found, num, source, lim, "effort", what)
    velocity = _attempt(found, num, source, lim, "velocity", what)
    for attr, value, u, key in (
        ("effort", effort, unit, "effort"),
        ("velocity", velocity, vunit, "velocity"),
    ):
        if value is None:
            continue
        if value < 0.0:
            found.error(what, f"{attr} {value:g} {u} is negative")
        elif value == 0.0:
            rec.placeholders.append(key)
            needs = {
                "effort": "torque saturation and the torque-limit checks need it",
                "velocity": "the velocity-limit check of the trajectory needs it",
            }[key]
            field_name = {"effort": "effort_N_m", "velocity": "velocity"}[key]
            found.warn(
                what,
                f"{attr} 0 {u} read as 'not given' (an exporter placeholder): {needs}; give it "
                f"in a scenario as {scenario_joint_table(rec.name)} {field_name} = ...",
                f"urdf.placeholder-{key}",
            )
        else:
            setattr(rec, key, value)
    if rec.type == "continuous":
        return
    lower = _attempt(found, num, source, lim, "lower", what, 0.0)
    upper = _attempt(found, num, source, lim, "upper", what, 0.0)
    if lower is None or upper is None:
        return
    absent = [a for a in ("lower", "upper") if lim.get(a) is None]
    note = f" ({' and '.join(absent)} absent: 0 by the URDF specification)" if absent else ""
    if lower > upper:
        found.error(what, f"lower {lower:g} {rec.unit} is above upper {upper:g} {rec.unit}{note}")
    elif lower == upper:
        rec.placeholders.append("position")
        found.warn(
            what,
            f"lower = upper = {lower:g} {rec.unit}{note} read as 'no position limits given' (an "
            "exporter placeholder): the trajectory is not checked against position limits unless "
            f"a scenario gives {scenario_joint_table(rec.name)} position_limits = [lower, upper]",
            "urdf.placeholder-position",
        )
    else:
        rec.lower, rec.upper = lower, upper
