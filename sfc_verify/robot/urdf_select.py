"""From the links and joints of a URDF to the arm: the tree, the locked joints, the serial chain.

The file may describe a tree (a robot with a head and two arms, a hand with fingers, sensors and
tool frames on fixed joints). The arm is the chain of joints that stay movable:

- ``lock = {NAME: VALUE}`` holds joints at a value (rad, or m for prismatic joints) and removes
  them from q, as Pinocchio's ``buildReducedModel`` does;
- ``tip = LINK`` makes the chain from the root link to LINK the arm: every other movable joint is
  locked, at 0 unless ``lock`` gives its value;
- what stays movable must be revolute or continuous joints on one path from the root (side
  branches are allowed when all their joints are fixed or locked); prismatic and mimic joints are
  accepted only when locked;
- every movable joint must move a link with mass.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

from sfc_verify.robot.findings import Findings
from sfc_verify.robot.urdf_read import HOW_TO_LOCK, MOVABLE, JointRecord, UrdfDocument

HOW_TO_TIP = '--tip LINK on the command line, or [robot] tip = "LINK" in a scenario'


@dataclass(frozen=True)
class Selection:
    """What the user asked for, and where each part was given (for error messages).

    Args:
        lock: joint name -> value held (rad, or m for prismatic joints).
        tip: the link that ends the arm, or None.
        lock_origin: joint name -> (source, element) naming where its lock was given; default
            ``("--lock", NAME)`` (the command line, or the Python API).
        tip_origin: (source, element) of the tip; default ``("--tip", "")``.
    """

    lock: Mapping[str, float] = field(default_factory=dict)
    tip: str | None = None
    lock_origin: Mapping[str, tuple[str, str]] = field(default_factory=dict)
    tip_origin: tuple[str, str] = ("--tip", "")
    #: joint name -> rad per unit of its lock value when the joint is revolute or continuous (a
    #: scenario's angle_unit); prismatic lock values are always m
    angle_scale: Mapping[str, float] = field(default_factory=dict)

    def where_lock(self, name: str) -> tuple[str, str]:
        return self.lock_origin.get(name, ("--lock", name))


@dataclass(frozen=True)
class LockedJoint:
    """A joint held at ``value`` (rad or m) and removed from q; ``reason``: "lock" (asked for) or
    "tip" (off the chain to the tip, held at 0 or at the ``lock`` value)."""

    name: str
    type: str
    value: float
    unit: str
    reason: str

    def to_dict(self) -> dict:
        return {
            "name": self.name,
            "type": self.type,
            "value": self.value,
            "unit": self.unit,
            "reason": self.reason,
        }


@dataclass
class Tree:
    """Parent joint of every link, child joints of every link, the root link."""

    parent_joint: dict[str, JointRecord]
    child_joints: dict[str, list[JointRecord]]
    root: str

    def path_to_root(self, link: str) -> list[JointRecord]:
        """The joints from the root down to ``link``, in order."""
        out = []
        while link in self.parent_joint:
            j = self.parent_joint[link]
            out.append(j)
            link = j.parent
        return out[::-1]

    def subtree_links(self, link: str) -> list[str]:
        out, stack = [], [link]
        while stack:
            ln = stack.pop()
            out.append(ln)
            stack.extend(j.child for j in self.child_joints.get(ln, []))
        return out


def build_tree(doc: UrdfDocument, found: Findings) -> Tree | None:
    """The kinematic tree, or None when it is not one (the problems go to ``found``)."""
    parent_joint: dict[str, JointRecord] = {}
    child_joints: dict[str, list[JointRecord]] = {}
    ok = True
    for j in doc.joints:
        if j.parent not in doc.links or j.child not in doc.links:
            ok = False  # reported by the reader
            continue
        if j.child in parent_joint:
            found.error(
                f"joint '{j.name}'",
                f"link '{j.child}' already has a parent joint ('{parent_joint[j.child].name}'): "
                "not a tree",
            )
            ok = False
            continue
        parent_joint[j.child] = j
        child_joints.setdefault(j.parent, []).append(j)
    if not ok or not doc.links:
        return None
    roots = [ln for ln in doc.links if ln not in parent_joint]
    if len(roots) != 1:
        shown = ", ".join(f"'{r}'" for r in roots[:5]) + (" ..." if len(roots) > 5 else "")
        found.error("<robot>", f"expected one root link, found {len(roots)}: {shown}")
        if not roots:
            found.error("<robot>", "every link has a parent joint: the joints form a cycle")
        return None
    tree = Tree(parent_joint, child_joints, roots[0])
    reached = set(tree.subtree_links(tree.root))
    lost = [ln for ln in doc.links if ln not in reached]
    if lost:
        shown = ", ".join(f"'{ln}'" for ln in lost[:5]) + (" ..." if len(lost) > 5 else "")
        found.error(
            "<robot>",
            f"{len(lost)} link(s) not connected to the root link '{tree.root}' (their joints form "
            f"a cycle): {shown}",
        )
        return None
    return tree


@dataclass
class Chain:
    """The movable joints in order from the root, and every joint locked."""

    joints: list[JointRecord]
    locked: list[LockedJoint]


def select_chain(doc: UrdfDocument, tree: Tree, sel: Selection, found: Findings) -> Chain | None:
    """Apply ``sel`` (locks, tip) and check that the movable joints form a serial revolute chain."""
    by_name = {j.name: j for j in doc.joints}
    errors_before = len(found.errors)
    locks: dict[str, float] = {}
    for name, value in sel.lock.items():
        origin, key = sel.where_lock(name)
        jr = by_name.get(name)
        if jr is None:
            known = [x.name for x in doc.joints if x.type in MOVABLE]
            shown = ", ".join(known[:12]) + (" ..." if len(known) > 12 else "")
            found.error(
                key, f"no joint named '{name}' in {found.source} (movable: {shown})", origin
            )
            continue
        if jr.type not in MOVABLE:
            found.error(key, f"joint '{name}' is {jr.type or 'untyped'}: nothing to lock", origin)
            continue
        if not isinstance(value, (int, float)) or not math.isfinite(value):
            found.error(key, f"lock value {value!r} is not a finite number ({jr.unit})", origin)
            continue
        if jr.type != "prismatic":
            value = value * sel.angle_scale.get(name, 1.0)
        if jr.lower is not None and jr.upper is not None and not jr.lower <= value <= jr.upper:
            found.error(
                key,
                f"{value:g} {jr.unit} is outside the joint's limits [{jr.lower:g}, {jr.upper:g}] "
                f"{jr.unit}",
                origin,
            )
            continue
        locks[name] = float(value)
    locked = [LockedJoint(n, by_name[n].type, v, by_name[n].unit, "lock") for n, v in locks.items()]
    if sel.tip is not None:
        origin, key = sel.tip_origin
        if sel.tip not in doc.links:
            found.error(key, f"no link named '{sel.tip}' in {found.source}", origin)
            return None
        if sel.tip == tree.root:
            found.error(key, f"'{sel.tip}' is the root link: no joint leads to it", origin)
            return None
        on_path = {j.name for j in tree.path_to_root(sel.tip)}
        for j in doc.joints:
            if j.type in MOVABLE and j.name not in on_path and j.name not in locks:
                locked.append(LockedJoint(j.name, j.type, 0.0, j.unit, "tip"))
                if j.lower is not None and j.upper is not None and not j.lower <= 0.0 <= j.upper:
                    found.warn(
                        f"joint '{j.name}'",
                        f"off the chain to the tip '{sel.tip}', so held at 0 {j.unit}, outside "
                        f"its limits [{j.lower:g}, {j.upper:g}] {j.unit}: give its value with "
                        f"{HOW_TO_LOCK}",
                        "urdf.lock-outside-limits",
                    )
    held = {lj.name for lj in locked}
    movable = [j for j in doc.joints if j.type in MOVABLE and j.name not in held and j.valid]
    for j in movable:
        what = f"joint '{j.name}'"
        if j.type == "prismatic":
            found.error(
                what,
                "prismatic joints are accepted only when locked (the stability analysis is for "
                f"revolute arms): hold it at a position in m with {HOW_TO_LOCK}, or end the arm "
                f"before it with {HOW_TO_TIP}",
            )
        elif j.mimic is not None:
            found.error(
                what + " <mimic>",
                f"mimic joints (this one follows '{j.mimic}') are accepted only when locked "
                f"(every joint of the analysis is an independent degree of freedom): hold it "
                f"with {HOW_TO_LOCK}, or end the arm before it with {HOW_TO_TIP}",
            )
    for lj in locked:
        j = by_name[lj.name]
        if j.mimic is not None and j.mimic in {m.name for m in movable}:
            found.warn(
                f"joint '{j.name}' <mimic>",
                f"held at {lj.value:g} {lj.unit} although it follows '{j.mimic}', which moves: "
                "the model treats it as fixed",
                "urdf.mimic-master-moves",
            )
    if len(found.errors) > errors_before or not all(j.valid for j in doc.joints):
        return None  # the structure is only judged on a file whose joints all read cleanly
    movable = [j for j in movable if j.type != "prismatic" and j.mimic is None]
    if not movable:
        found.error(
            "<robot>",
            "has no movable (revolute or continuous) joint"
            + (" left after the locks" if locked else ""),
        )
        return None
    # one path from the root holds every movable joint: the path to the deepest one
    depth = {j.name: len(tree.path_to_root(j.child)) for j in movable}
    deepest = max(movable, key=lambda j: depth[j.name])
    path = tree.path_to_root(deepest.child)
    on_path = {j.name for j in path}
    off = [j for j in movable if j.name not in on_path]
    if off:
        other = off[0]
        branch = _branch_link(tree, deepest, other)
        names = ", ".join(f"'{j.name}'" for j in off[:6]) + (" ..." if len(off) > 6 else "")
        found.error(
            f"link '{branch}'",
            f"the movable joints are not one serial chain: '{deepest.name}' and {names} are on "
            f"different branches below link '{branch}'; choose the arm with {HOW_TO_TIP} (every "
            f"other joint is then held at 0), or lock the other branch with {HOW_TO_LOCK}",
        )
        return None
    chain = [j for j in path if j.name in {m.name for m in movable}]
    for j in chain:
        carried = [doc.links[ln] for ln in tree.subtree_links(j.child)]
        # a link whose mass could not be read is reported on its own; no consequence here
        if not any(lk.mass > 0.0 or lk.physical for lk in carried):
            found.error(f"joint '{j.name}'", "moves no link with mass (M(q) would be singular)")
    if len(found.errors) > errors_before:
        return None
    return Chain(chain, locked)


def _branch_link(tree: Tree, a: JointRecord, b: JointRecord) -> str:
    """The link where the paths to joints ``a`` and ``b`` part."""
    pa, pb = tree.path_to_root(a.child), tree.path_to_root(b.child)
    link = tree.root
    for x, y in zip(pa, pb, strict=False):
        if x.name != y.name:
            break
        link = x.child
    return link
