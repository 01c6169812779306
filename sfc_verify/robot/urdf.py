"""Load a URDF as Pinocchio reads it, reduced to a fixed-base serial revolute arm.

Three stages, each collecting every problem it finds before reporting them together (a list of
``FILE: ELEMENT: problem``):

1. :mod:`sfc_verify.robot.urdf_read`: the XML, size limits, every link and joint (masses, inertias,
   origins, axes, limits, friction);
2. :mod:`sfc_verify.robot.urdf_select`: the tree, the locked joints (``lock``, ``tip``) and the
   serial chain of the joints that stay movable;
3. Pinocchio builds the model of the whole file (fixed joints merged into their parent body,
   massless links as zero inertia) and ``buildReducedModel`` holds the locked joints; M(q) must
   be finite and positive definite at q = 0 and at seeded random configurations (a guard against a
   singular arm; the certified lambda_min{M} is computed by the bounds).

Continuous joints are loaded as revolute joints without position limits, so that q is always a
vector of n angles (rad) — Pinocchio's own continuous joint uses (cos q, sin q).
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
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from sfc_verify.errors import InputError
from sfc_verify.robot.findings import Findings
from sfc_verify.robot.urdf_read import (
    MAX_INERTIA_KG_M2,
    MAX_JOINTS,
    MAX_LENGTH_M,
    MAX_LINKS,
    MAX_MASS_KG,
    MAX_URDF_BYTES,
    MAX_XML_DEPTH,
    MIN_MASS_KG,
    MOVABLE,
    JointRecord,
    UrdfDocument,
    parse_xml,
    read_document,
)
from sfc_verify.robot.urdf_select import (
    Chain,
    LockedJoint,
    Selection,
    Tree,
    build_tree,
    select_chain,
)
from sfc_verify.warn import InputWarning, unique

__all__ = [
    "MAX_INERTIA_KG_M2",
    "MAX_JOINTS",
    "MAX_LENGTH_M",
    "MAX_LINKS",
    "MAX_MASS_KG",
    "MAX_URDF_BYTES",
    "MAX_XML_DEPTH",
    "MIN_MASS_KG",
    "JointSpec",
    "LockedJoint",
    "Selection",
    "UrdfArm",
    "load_urdf",
]

#: Configurations (besides q = 0) at which M(q) is checked at load time, seeded.
DYNAMICS_SAMPLES = 8


@dataclass(frozen=True)
class JointSpec:
    """What the URDF says about one movable joint (SI units)."""

    name: str
    type: str  # "revolute" or "continuous"
    parent: str
    child: str
    lower: float | None  # rad; None for continuous joints and when not given
    upper: float | None
    effort: float  # N m; inf when not given (absent, or the placeholder 0)
    velocity: float  # rad/s; inf when not given
    damping: float  # viscous friction f_v, N m s/rad
    friction: float  # Coulomb friction f_c, N m


@dataclass(frozen=True)
class UrdfArm:
    """A validated URDF reduced to the arm: its movable joints in chain order, the Pinocchio model
    of the arm (locked joints held, fixed bodies merged), the joints held, the warnings."""

    path: Path
    name: str
    joints: tuple[JointSpec, ...]
    model: pin.Model
    sha256: str
    locked: tuple[LockedJoint, ...] = ()
    tip: str | None = None
    warnings: tuple[InputWarning, ...] = ()
    #: where per-joint values replacing the URDF's came from (a scenario), or None
    overrides_from: str | None = None


def load_urdf(
    path: str | Path,
    lock: Mapping[str, float] | None = None,
    tip: str | None = None,
    *,
    selection: Selection | None = None,
) -> UrdfArm:
    """Validate the URDF at ``path`` and build the Pinocchio model of the arm it describes.

    Args:
        path: the URDF file.
        lock: joint name -> value (rad, or m for a prismatic joint) at which the joint is held and
            removed from q.
        tip: the link that ends the arm: the chain root -> tip is the arm, every other movable
            joint is held (at 0 unless ``lock`` gives its value).
        selection: ``lock`` and ``tip`` with their origin, for error messages naming a scenario's
            keys (overrides ``lock`` and ``tip``).

    Raises:
        InputError: one problem (or :class:`~sfc_verify.errors.InputErrors` for several): see the
            module docstring.
    """
    source = Path(path)
    if not source.is_file():
        raise InputError(source, "", "file not found" if not source.exists() else "not a file")
    try:
        if source.stat().st_size > MAX_URDF_BYTES:
            raise InputError(
                source,
                "",
                f"{source.stat().st_size} bytes exceeds the limit of {MAX_URDF_BYTES} bytes for "
                "a URDF",
            )
        data = source.read_bytes()
    except OSError as exc:
        raise InputError(source, "", f"cannot be read ({exc.strerror})") from None
    root = parse_xml(source, data)
    sel = selection if selection is not None else Selection(dict(lock or {}), tip)
    found = Findings(source)
    doc = read_document(source, root, found)
    tree = build_tree(doc, found)
    chain = select_chain(doc, tree, sel, found) if tree is not None else None
    _judge_physical(doc, tree, chain, found)
    found.raise_errors()
    assert chain is not None
    full = _build_pinocchio(source, root)
    model = _reduce(source, full, chain)
    _check_dynamics(source, model, chain)
    return UrdfArm(
        path=source,
        name=doc.name,
        joints=tuple(_spec(j) for j in chain.joints),
        model=model,
        sha256=hashlib.sha256(data).hexdigest(),
        locked=tuple(chain.locked),
        tip=sel.tip,
        warnings=unique(found.warnings),
    )


def _judge_physical(doc: UrdfDocument, tree: Tree | None, chain: Chain | None, found: Findings):
    """Impossible masses and inertias are errors on links the arm carries, warnings on links of the
    fixed base (no movable joint between them and the root: their inertia never enters M, C, g).
    Without a chain, every link below a joint that could move counts as carried."""
    if tree is None:
        carried = set(doc.links)
    else:
        held = {lj.name for lj in chain.locked} if chain is not None else set()
        movers = (
            chain.joints
            if chain is not None
            else [j for j in doc.joints if j.type in MOVABLE and j.name not in held]
        )
        carried = {ln for j in movers for ln in tree.subtree_links(j.child)}
    for link in doc.links.values():
        for element, problem in link.physical:
            if link.name in carried:
                found.error(element, problem)
            else:
                found.warn(
                    element,
                    problem
                    + f"; ignored: link '{link.name}' is part of the fixed base (no movable "
                    "joint carries it, so it does not enter the dynamics)",
                    "urdf.base-link-ignored",
                )


def _spec(j: JointRecord) -> JointSpec:
    return JointSpec(
        name=j.name,
        type=j.type,
        parent=j.parent,
        child=j.child,
        lower=j.lower,
        upper=j.upper,
        effort=j.effort,
        velocity=j.velocity,
        damping=j.damping,
        friction=j.friction,
    )


def _reduce(source: Path, model: pin.Model, chain: Chain) -> pin.Model:
    """Pinocchio's reduced model: the locked joints held at their values."""
    names = [j.name for j in chain.joints]
    if chain.locked:
        q_ref = pin.neutral(model)
        ids = []
        for lj in chain.locked:
            jid = model.getJointId(lj.name)
            ids.append(jid)
            q_ref[model.idx_qs[jid]] = lj.value
        model = pin.buildReducedModel(model, sorted(ids), q_ref)
    if model.nq != len(names) or model.nv != len(names):
        raise InputError(
            source,
            "<robot>",
            f"Pinocchio built nq={model.nq}, nv={model.nv} for {len(names)} revolute joints",
        )
    built = list(model.names)[1:]
    if built != names:
        raise InputError(source, "<robot>", f"Pinocchio joint order {built} differs from the chain")
    return model


def _build_pinocchio(source: Path, root: ET.Element) -> pin.Model:
    """Pinocchio model with continuous joints turned into unlimited revolute joints."""
    root = copy.deepcopy(root)
    _rename_clashing_links(root)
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


def _rename_clashing_links(root: ET.Element) -> None:
    """Give links named like a joint another name (in place): Pinocchio names a frame after each
    link and each joint, and ``buildReducedModel`` refuses a model where two frames share a name."""
    joints = {j.get("name") for j in root.findall("joint")}
    taken = joints | {ln.get("name") for ln in root.findall("link")}
    renamed = {}
    for link in root.findall("link"):
        name = link.get("name")
        if name in joints:
            new, k = f"{name}_link", 1
            while new in taken:
                new, k = f"{name}_link{k}", k + 1
            taken.add(new)
            renamed[name] = new
            link.set("name", new)
    for j in root.findall("joint"):
        for tag in ("parent", "child"):
            el = j.find(tag)
            if el is not None and el.get("link") in renamed:
                el.set("link", renamed[el.get("link")])


def _check_dynamics(source: Path, model: pin.Model, chain: Chain) -> None:
    """M(q) finite and positive definite, g(q) finite, at q = 0 and at seeded random q inside the
    position limits (a guard against magnitudes that overflow and against a joint that moves no
    inertia about its axis; sampled, so not a proof: the certified lambda_min{M} is the bounds')."""
    data = model.createData()
    rng = np.random.default_rng(0)
    lo = np.array([-math.pi if j.lower is None else j.lower for j in chain.joints])
    hi = np.array([math.pi if j.upper is None else j.upper for j in chain.joints])
    for k in range(DYNAMICS_SAMPLES + 1):
        q = np.zeros(model.nq) if k == 0 else rng.uniform(lo, hi)
        M = pin.crba(model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        g = pin.computeGeneralizedGravity(model, data, q)
        at = "q = 0" if k == 0 else f"q = {np.array2string(q, precision=3)} rad"
        if not (np.all(np.isfinite(M)) and np.all(np.isfinite(g))):
            raise InputError(
                source,
                "<robot>",
                f"M(q) or g(q) at {at} is not finite: masses, inertias or lengths are too large "
                "for double precision",
            )
        lam, vec = np.linalg.eigh(M)
        if not lam[0] > 1e-12 * lam[-1]:
            joint = chain.joints[int(np.argmax(np.abs(vec[:, 0])))].name
            raise InputError(
                source,
                f"joint '{joint}'",
                f"M(q) at {at} is singular (eigenvalues {lam[0]:.3g} .. {lam[-1]:.3g} kg m^2): "
                "the joint moves no inertia about its axis (its links' masses lie on the axis)",
            )
