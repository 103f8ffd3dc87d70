"""Rocker feet: circular-arc feet that roll without slipping on flat ground.

A rocker foot is an arc of radius R [m] whose centre C is the foot frame of a pedexo URDF built
with ``foot="rocker"`` (:func:`pedexo.build_urdf`). Rolling puts the material contact point P,
the arc's lowest point, at rest, C at height R, and moves C forward by R φ when the shank's
absolute pitch φ (about +y) grows by φ, wherever C sits on the shank (the default arc's centre
is in front of the shank axis: the children's roll-over shape, ``urdf/config/child.yaml``).
With R = 0 it is the paper's point foot.

The arc touches the ground only where the foot has a sole, heel to toe (the foot link's visual
box ``<side>_sole``, ``urdf/config/child.yaml``): on flat ground P lies R sin φ in front of C
along the foot, so the contact rolls on the sole while φ is in :func:`sole_pitch_range`
[φ_h, φ_t]. Past the toe the foot pivots about its toe (the heel rises), behind the heel about
the heel: the contact is then that edge, a fixed point of the foot.

Both cases are one map (:func:`sole_offset`): C = O + o(φ) with O the foot's fixed ground
origin (where P is at φ = 0 when rolling) and, with e = clip(φ, φ_h, φ_t) and d = φ − e,

    o(φ) = (R e + R sin d, R cos d):   (R φ, R) while rolling (d = 0), and the arc's edge point
                                         (R sin(e − φ), −R cos(e − φ)) from C held still outside.

o is continuously differentiable; o'' jumps at the edges (the contact point's acceleration
changes when the foot starts to pivot), as a rigid foot's does.

This module holds the geometry shared by :class:`~pedexo.dynamics.BipedModel`,
:class:`~pedexo.dynamics.PinnedDynamics`, the CasADi twin and the double-support model: the
radius and the sole of a URDF, the offset o and its derivatives, the Jacobian of the contact
point, and the inelastic impact (12) of a foot contact.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

import casadi as ca
import numpy as np

__all__ = [
    "contact_acceleration",
    "contact_point_jacobian",
    "foot_radius",
    "inelastic_impact",
    "sole_extent",
    "sole_offset",
    "sole_offset_symbolic",
    "sole_pitch_range",
]

Pair = tuple[float, float]


def sole_offset(phi: float, radius: float, pitch_range: Pair) -> tuple[Pair, Pair, Pair]:
    """(o, o', o'') of the foot at shank pitch φ [rad] (see the module): o (x, z) [m] the arc
    centre's position over the foot's ground origin, o' = do/dφ [m/rad] and o'' [m/rad²].
    ``pitch_range`` (φ_h, φ_t): :func:`sole_pitch_range` ((−∞, ∞): an endless arc)."""
    R = radius
    e = min(max(phi, pitch_range[0]), pitch_range[1])
    d = phi - e
    if d == 0.0:
        return (R * phi, R), (R, 0.0), (0.0, 0.0)
    s, c = math.sin(d), math.cos(d)
    return (R * (e + s), R * c), (R * c, -R * s), (-R * s, -R * c)


def sole_offset_symbolic(phi, radius, heel, toe):
    """o(φ) (2,) of :func:`sole_offset` as a CasADi expression of φ (``radius``, ``heel`` and
    ``toe`` pitches numbers or symbols)."""
    e = ca.fmin(ca.fmax(phi, heel), toe)
    d = phi - e
    return ca.vertcat(radius * (e + ca.sin(d)), radius * ca.cos(d))


def foot_radius(urdf: str | None) -> float:
    """Radius R [m] of the rocker feet of a pedexo URDF (the ``left_foot`` link's collision
    cylinder), 0 for point feet (a contact sphere) or no URDF."""
    if not urdf:
        return 0.0
    root = ET.fromstring(urdf.encode() if urdf.lstrip().startswith("<?xml") else urdf)
    for link in root.findall("link"):
        if link.get("name") == "left_foot":
            for cylinder in link.iter("cylinder"):
                return float(cylinder.get("radius", "0"))
    return 0.0


def sole_extent(urdf: str | None) -> tuple[float, float] | None:
    """(x_heel, x_toe) [m]: the sole of a pedexo URDF's rocker foot along the foot, from the
    arc's centre (the ``left_foot`` link's visual box ``left_sole``); None without one (point
    feet, or a URDF made before the sole was in it)."""
    if not urdf:
        return None
    root = ET.fromstring(urdf.encode() if urdf.lstrip().startswith("<?xml") else urdf)
    for link in root.findall("link"):
        if link.get("name") != "left_foot":
            continue
        for visual in link.findall("visual"):
            box, origin = visual.find("geometry/box"), visual.find("origin")
            if visual.get("name") == "left_sole" and box is not None:
                x = float(origin.get("xyz", "0 0 0").split()[0]) if origin is not None else 0.0
                half = 0.5 * float(box.get("size", "0 0 0").split()[0])
                return x - half, x + half
    return None


def sole_pitch_range(extent: tuple[float, float] | None, radius: float) -> tuple[float, float]:
    """The foot's pitch φ [rad] for which the rolling contact lies on the sole ``extent``
    (x_heel, x_toe) [m] (:func:`sole_extent`): P sits R sin φ in front of the arc's centre
    along the foot, so φ ∈ [asin(x_heel / R), asin(x_toe / R)]; (−∞, ∞) for point feet or
    without a sole."""
    if extent is None or radius <= 0:
        return -math.inf, math.inf
    heel, toe = (max(-1.0, min(1.0, x / radius)) for x in extent)
    return math.asin(heel), math.asin(toe)


def contact_acceleration(
    linear: np.ndarray, alpha: float, rate: float, offset: tuple[Pair, Pair, Pair]
) -> Pair:
    """(x, z) [m/s²] of a rocker's contact: d²/dt² (C − o(φ)) = a_C − o'(φ) α − o''(φ) φ̇²
    (rolling, the slip a_C,x − R α and the arc's a_C,z; on an edge, the edge point's).

    Args:
        linear: the foot frame's classical linear acceleration a_C (3,) [m/s²], world axes.
        alpha: its angular acceleration about +y [rad/s²].
        rate: its pitch rate φ̇ [rad/s].
        offset: :func:`sole_offset` at its pitch φ.

    With the frame's drift (zero joint accelerations, so α = 0 on a planar chain) it is the
    drift of the contact constraint.
    """
    _, slope, curvature = offset
    rate2 = rate * rate
    return (
        float(linear[0] - slope[0] * alpha - curvature[0] * rate2),
        float(linear[2] - slope[1] * alpha - curvature[1] * rate2),
    )


def contact_point_jacobian(
    frame_jacobian: np.ndarray, slope: Pair, pitch_gradient: np.ndarray
) -> np.ndarray:
    """∂P/∂q_e (2 × 7) of the material contact point P of a rocker foot.

    Args:
        frame_jacobian: ∂C/∂q_e (2 × 7), rows x and z of the foot frame C in the world.
        slope: o'(φ) (2,) [m/rad] of :func:`sole_offset` at the foot's pitch; (R, 0) while
            it rolls.
        pitch_gradient: ∂φ/∂q (5,) of the foot's absolute pitch (constant on a planar chain).

    v_P = v_C − o'(φ) φ̇: while rolling v_C + ω × (0, 0, −R), so only x changes, ẋ_P = ẋ_C − R φ̇;
    on an edge v_C + ω × (the edge from C).
    """
    J = np.array(frame_jacobian, dtype=float)
    J[:, 2:] -= np.outer(slope, np.asarray(pitch_gradient, dtype=float))
    return J


def inelastic_impact(
    Me: np.ndarray, J: np.ndarray, dqe: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """(q̇_e⁺ (7,), impulse (k,) [N·s]) of a perfectly inelastic impact that stops the points
    whose stacked Jacobian is ``J`` (k × 7; 2 rows per point, x and z): the KKT system of (12),
    [M_e, −Jᵀ; J, 0] [q̇_e⁺; F] = [M_e q̇_e⁻; 0]."""
    n, k = Me.shape[0], J.shape[0]
    K = np.block([[Me, -J.T], [J, np.zeros((k, k))]])
    sol = np.linalg.solve(K, np.concatenate([Me @ dqe, np.zeros(k)]))
    return sol[:n], sol[n:]
