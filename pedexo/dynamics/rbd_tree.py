"""A Pinocchio model as a tree of 1-DoF bodies, and its physical numbers as named parameters.

:class:`~pedexo.dynamics.casadi_rbd.CasadiDynamics` writes the dynamics on this tree
(:func:`unroll`). A composite joint is unrolled into a chain of one-degree-of-freedom joints
joined by massless bodies.

:class:`TreeParameters` splits a tree into its *structure* (joint types, axes and rotations,
parents, coordinate indices, gravity, and which numbers are zero) and its *values*: the
nonzero placement translations [m], masses [kg], first moments m·c [kg·m], rotational
inertias about the joint frame [kg·m²] (the ten standard inertial parameters of each body,
in which the dynamics are linear) and frame translations [m]. Two children built from the same
URDF template have the same structure and different values, so one parametric CasADi problem
serves both (:mod:`pedexo.gait.problem`).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import casadi as ca
import numpy as np
import pinocchio as pin

from ..errors import InvalidInputError

__all__ = ["Body", "Frame", "TreeParameters", "frames", "unroll"]

_REVOLUTE_AXES = {"JointModelRX": 0, "JointModelRY": 1, "JointModelRZ": 2}
_PRISMATIC_AXES = {"JointModelPX": 0, "JointModelPY": 1, "JointModelPZ": 2}
SUPPORTED = (
    "JointModelRX, JointModelRY, JointModelRZ, JointModelPX, JointModelPY, JointModelPZ, "
    "JointModelRevoluteUnaligned, JointModelPrismaticUnaligned, or a JointModelComposite "
    "of those"
)
_INERTIA_ENTRIES = ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2))


@dataclass(frozen=True)
class Body:
    """One body of the unrolled kinematic tree, moved by a single 1-DoF joint.

    Attributes:
        parent: index of the parent body in the unrolled tree, -1 for the world.
        rotation, translation: placement of the joint frame in the parent body frame
            (Pinocchio ``jointPlacements``, possibly times a composite's inner placement).
        revolute: True for a revolute joint, False for a prismatic one.
        axis: unit joint axis in the joint frame.
        index: index of the joint coordinate in q and v.
        mass [kg], first_moment [kg·m] (mass times CoM), inertia [kg·m²] (rotational
            inertia about the body-frame origin): the body's spatial inertia. Numbers, or
            ``casadi.SX`` symbols in a parametric tree (:meth:`TreeParameters.symbolic`).
    """

    parent: int
    rotation: np.ndarray
    translation: Any
    revolute: bool
    axis: np.ndarray
    index: int
    mass: Any
    first_moment: Any
    inertia: Any


@dataclass(frozen=True)
class Frame:
    """A Pinocchio frame on the unrolled tree: its body (-1: the world) and its placement in
    the body's joint frame (rotation, translation [m]; numbers or ``casadi.SX``)."""

    body: int
    rotation: np.ndarray
    translation: Any


def unroll(model: pin.Model) -> tuple[list[Body], list[int]]:
    """The model's joints as a tree of 1-DoF bodies.

    Returns:
        bodies: the unrolled bodies, parents before children.
        joint_body: for each Pinocchio joint index, the unrolled body that carries the
            joint's inertia and frames (-1 for the universe).
    """
    bodies: list[Body] = []
    joint_body = [-1] * model.njoints
    zero3 = np.zeros(3)
    for i in range(1, model.njoints):
        joint = model.joints[i]
        placement = model.jointPlacements[i]
        R0 = np.asarray(placement.rotation, dtype=float)
        p0 = np.asarray(placement.translation, dtype=float).reshape(3)
        leaves = _leaf_joints(joint, R0, p0, model.names[i])
        parent = joint_body[model.parents[i]]
        idx = int(joint.idx_q)
        for k, (revolute, axis, R, p) in enumerate(leaves):
            last = k == len(leaves) - 1
            if last:
                inertia = model.inertias[i]
                mass = float(inertia.mass)
                c = np.asarray(inertia.lever, dtype=float).reshape(3)
                Ic = np.asarray(inertia.inertia, dtype=float)
                h = mass * c
                Ibar = Ic - mass * _np_skew(c) @ _np_skew(c)
            else:
                mass, h, Ibar = 0.0, zero3, np.zeros((3, 3))
            bodies.append(Body(parent, R, p, revolute, axis, idx + k, mass, h.copy(), Ibar.copy()))
            parent = len(bodies) - 1
        joint_body[i] = parent
    return bodies, joint_body


def frames(model: pin.Model, joint_body: list[int]) -> dict[str, Frame]:
    """Every frame of the model by name (the first one of a repeated name)."""
    out: dict[str, Frame] = {}
    for f in model.frames:
        parent = int(f.parentJoint if hasattr(f, "parentJoint") else f.parent)
        out.setdefault(
            f.name,
            Frame(
                joint_body[parent],
                np.asarray(f.placement.rotation, dtype=float).copy(),
                np.asarray(f.placement.translation, dtype=float).reshape(3).copy(),
            ),
        )
    return out


class TreeParameters:
    """The named physical numbers of an unrolled tree (see the module).

    A number that is exactly zero in the tree it was made from is structure, not a parameter
    (it stays a constant 0, which keeps the CasADi expressions as small as the constant ones).

    Attributes:
        names: one name per parameter, e.g. ``"body3.translation[1]"``, ``"body2.mass"``,
            ``"body2.inertia[1,1]"``, ``"frame left_foot.translation[2]"``.
        structure: a hashable key of everything that is not a parameter; two trees with the
            same key share one parametric problem.
    """

    def __init__(self, bodies: list[Body], frame_map: dict[str, Frame], gravity: np.ndarray):
        self._slots: list[tuple[str, Any, str, Any]] = []
        for i, b in enumerate(bodies):
            for k in range(3):
                if b.translation[k] != 0.0:
                    self._slots.append(("body", i, "translation", k))
            if b.mass != 0.0:
                self._slots.append(("body", i, "mass", None))
            for k in range(3):
                if b.first_moment[k] != 0.0:
                    self._slots.append(("body", i, "first_moment", k))
            for rc in _INERTIA_ENTRIES:
                if b.inertia[rc] != 0.0:
                    self._slots.append(("body", i, "inertia", rc))
        for name, f in frame_map.items():
            for k in range(3):
                if f.translation[k] != 0.0:
                    self._slots.append(("frame", name, "translation", k))
        self.names: tuple[str, ...] = tuple(_slot_name(s) for s in self._slots)
        self.structure: tuple = (
            tuple((b.parent, _key(b.rotation), b.revolute, _key(b.axis), b.index) for b in bodies),
            tuple((name, f.body, _key(f.rotation)) for name, f in frame_map.items()),
            _key(gravity),
            self.names,
        )

    def __len__(self) -> int:
        return len(self._slots)

    def values(self, bodies: list[Body], frame_map: dict[str, Frame]) -> np.ndarray:
        """The parameter values (n,) of a numeric tree of this structure (SI units)."""
        out = np.empty(len(self._slots))
        for j, (kind, owner, field, k) in enumerate(self._slots):
            item = bodies[owner] if kind == "body" else frame_map[owner]
            value = getattr(item, field)
            out[j] = float(value if k is None else value[k])
        return out

    def symbolic(
        self, bodies: list[Body], frame_map: dict[str, Frame], p: ca.SX
    ) -> tuple[list[Body], dict[str, Frame]]:
        """Copies of a numeric tree with its parameters replaced by the symbols ``p`` (n,)."""
        fields: dict[tuple[str, Any], dict[str, Any]] = {}
        for i, b in enumerate(bodies):
            fields[("body", i)] = {name: _as_sx(getattr(b, name)) for name in _BODY}
        for frame_name, f in frame_map.items():
            fields[("frame", frame_name)] = {"translation": _as_sx(f.translation)}
        for j, (kind, owner, name, k) in enumerate(self._slots):
            if k is None:
                fields[(kind, owner)][name] = p[j]
            elif isinstance(k, tuple):
                matrix = fields[(kind, owner)][name]
                matrix[k[0], k[1]] = p[j]
                matrix[k[1], k[0]] = p[j]
            else:
                fields[(kind, owner)][name][k] = p[j]
        out_bodies = [replace(b, **fields[("body", i)]) for i, b in enumerate(bodies)]
        out_frames = {n: replace(f, **fields[("frame", n)]) for n, f in frame_map.items()}
        return out_bodies, out_frames


_BODY = ("translation", "mass", "first_moment", "inertia")


def _slot_name(slot: tuple[str, Any, str, Any]) -> str:
    kind, owner, field, k = slot
    head = f"body{owner}" if kind == "body" else f"frame {owner}"
    if k is None:
        return f"{head}.{field}"
    if isinstance(k, tuple):
        return f"{head}.{field}[{k[0]},{k[1]}]"
    return f"{head}.{field}[{k}]"


def _key(x: Any) -> tuple[float, ...]:
    return tuple(float(v) for v in np.asarray(x, dtype=float).ravel())


def _as_sx(x: Any) -> Any:
    """A numeric value as an SX (a float stays a float: a massless body's mass is 0)."""
    if isinstance(x, float):
        return x
    return ca.SX(ca.DM(np.asarray(x, dtype=float)))


def _leaf_joints(
    joint: Any, R0: np.ndarray, p0: np.ndarray, name: str
) -> list[tuple[bool, np.ndarray, np.ndarray, np.ndarray]]:
    """(revolute, axis, placement rotation, placement translation) of each 1-DoF joint.

    ``R0, p0`` is the placement of ``joint`` in its parent; for a composite it is applied
    before the placement of the first inner joint.
    """
    kind = joint.shortname()
    if kind == "JointModelComposite":
        comp = joint.extract() if hasattr(joint, "extract") else joint
        out: list[tuple[bool, np.ndarray, np.ndarray, np.ndarray]] = []
        for k, (sub, pl) in enumerate(zip(comp.joints, comp.jointPlacements, strict=True)):
            R = np.asarray(pl.rotation, dtype=float)
            p = np.asarray(pl.translation, dtype=float).reshape(3)
            if k == 0:
                R, p = R0 @ R, p0 + R0 @ p
            out.extend(_leaf_joints(sub, R, p, f"{name}[{k}]"))
        return out
    if kind in _REVOLUTE_AXES or kind in _PRISMATIC_AXES:
        axis = np.zeros(3)
        axis[_REVOLUTE_AXES.get(kind, _PRISMATIC_AXES.get(kind, 0))] = 1.0
        return [(kind in _REVOLUTE_AXES, axis, R0.copy(), p0.copy())]
    if kind in ("JointModelRevoluteUnaligned", "JointModelPrismaticUnaligned"):
        concrete = joint.extract() if hasattr(joint, "extract") else joint
        axis = np.asarray(concrete.axis, dtype=float).reshape(3).copy()
        revolute = kind == "JointModelRevoluteUnaligned"
        return [(revolute, axis, R0.copy(), p0.copy())]
    raise InvalidInputError(f"joint {name!r}", kind, SUPPORTED)


def _np_skew(x: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -x[2], x[1]], [x[2], 0.0, -x[0]], [-x[1], x[0], 0.0]])
