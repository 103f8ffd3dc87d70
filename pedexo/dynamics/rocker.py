"""Rocker feet: circular-arc feet that roll without slipping on flat ground.

A rocker foot is an arc of radius R [m] whose centre C is the foot frame of a pedexo URDF built
with ``foot="rocker"`` (:func:`pedexo.build_urdf`). Rolling puts the material contact point P,
the arc's lowest point, at rest, C at height R, and moves C forward by R φ when the shank's
absolute pitch φ (about +y) grows by φ, wherever C sits on the shank (the default arc's centre
is in front of the shank axis: the children's roll-over shape, ``urdf/config/child.yaml``).
With R = 0 it is the paper's point foot.

The arc touches the ground only where the foot has a sole, heel to toe (the foot link's visual
box ``<side>_sole``, ``urdf/config/child.yaml``): on flat ground P lies R sin φ in front of C
along the foot, so the contact stays on the sole while φ is in :func:`sole_pitch_range`. Past
the toe a real foot would pivot about its toe (the heel rises), behind the heel about the heel.

This module holds the geometry shared by :class:`~pedexo.dynamics.BipedModel` and
:class:`~pedexo.dynamics.PinnedDynamics`: the radius and the sole of a URDF, the Jacobian of P,
and the inelastic impact (12) of a rolling contact.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

import numpy as np

__all__ = [
    "contact_point_jacobian",
    "foot_radius",
    "inelastic_impact",
    "sole_extent",
    "sole_pitch_range",
]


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


def contact_point_jacobian(
    frame_jacobian: np.ndarray, radius: float, pitch_gradient: np.ndarray
) -> np.ndarray:
    """∂P/∂q_e (2 × 7) of the material contact point P of a rocker foot.

    Args:
        frame_jacobian: ∂C/∂q_e (2 × 7), rows x and z of the foot frame C in the world.
        radius: R [m].
        pitch_gradient: ∂φ/∂q (5,) of the foot's absolute pitch (constant on a planar chain).

    v_P = v_C + ω × (0, 0, −R), so only x changes: ẋ_P = ẋ_C − R φ̇.
    """
    J = np.array(frame_jacobian, dtype=float)
    J[0, 2:] -= radius * np.asarray(pitch_gradient, dtype=float)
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
