"""The pinned biped's hybrid dynamics as CasADi functions, for the gait optimizer.

Built from the same Pinocchio model as :class:`pedexo.BipedModel` (through
:class:`pedexo.dynamics.casadi_rbd.CasadiDynamics`, which reads the model's joint placements,
axes and inertias), so the optimizer and the simulator share one set of dynamics. Every
function is an SX ``casadi.Function``: exact first and second derivatives for IPOPT.

All functions take and return the pinned coordinates of :class:`~pedexo.BipedModel`:
``q = (torso_pitch, stance_hip, stance_knee, swing_hip, swing_knee)`` [rad] with the stance
foot at the origin, ``dq`` [rad/s], ``ddq`` [rad/s²], ``u`` (4 actuated joints) [N·m].

``BipedCasadi(biped, parametric=True)`` builds the same functions with the model's physical
numbers as a last input ``p`` (segment masses, first moments and inertias, joint and foot
placements, the rocker radius; :attr:`BipedCasadi.parameter_names`), so that one set of
functions, and one NLP built on them, serves every child of the same URDF template:
:meth:`BipedCasadi.parameter_values` gives ``p`` of another :class:`~pedexo.BipedModel`.
"""

from __future__ import annotations

import functools
from typing import Any

import casadi as ca
import numpy as np

from ..errors import InvalidInputError
from .biped import BipedModel
from .casadi_rbd import CasadiDynamics
from .rbd_tree import TreeParameters, frames, unroll
from .rocker import sole_offset_symbolic

__all__ = ["SOLE_PARAMETERS", "BipedCasadi", "structure_key"]

SOLE_PARAMETERS = ("foot_radius", "sole_heel_pitch", "sole_toe_pitch")
"""The parametric twin's last parameters with rocker feet: R [m] and the sole's pitch range
[rad] (:attr:`~pedexo.BipedModel.sole_pitch_range`)."""


class BipedCasadi:
    """CasADi functions of one :class:`~pedexo.BipedModel`.

    Attributes (``casadi.Function``; inputs → outputs):
        extended: q → q_e (7).
        extended_velocity: (q, dq) → dq_e (7).
        inverse_dynamics: (q, dq, ddq) → τ (5) = M ddq + C dq + G; the swing phase (10)
            holds with u when τ[0] = 0 and τ[1:] = u.
        mass_matrix: q → M (5 × 5); bias: (q, dq) → C dq + G (5).
        forward_dynamics: (q, dq, u) → ddq (5).
        stance_force: (q, dq, ddq) → ground reaction on the stance foot (F_x, F_z) [N].
        swing_foot: q → E = (E_h, E_v) [m]; swing_foot_velocity: (q, dq) → dE/dt [m/s].
        hip: q → hip (x, z) [m]; hip_velocity: (q, dq) → [m/s].
        phase: q → θ = hip x relative to the stance foot [m].
        impact: (q⁻, dq⁻) → (q⁺, dq⁺, impulse (F^T, F^N) [N·s], trailing-foot velocity
            just after impact (2) [m/s]); q⁺, dq⁺ relabelled (Δ_q).
        free_foot_acceleration: (q, dq, u) → a_free (2) [m/s²]: the stance foot's (x, z)
            acceleration with the contact removed (the extended 7-DoF model, foot free) under
            the same state and torques, ``a_free = J_f M_e⁻¹ (B_e u − h_e) + J̇_f q̇_e`` with
            h_e = C_e q̇_e + G_e and J_f = ∂(stance foot)/∂q_e (2 × 7).
        delassus: q → G = J_f M_e⁻¹ J_fᵀ (2 × 2, symmetric positive definite) [1/kg]. On a
            state that satisfies the pinned dynamics with the contact force F,
            ``a_free = −G F`` (the contact acceleration is zero: a_free + G F = 0).
        extended_mass_matrix: q → M_e (7 × 7); stance_foot_jacobian: q → J_f (2 × 7).
        parametric: whether every function takes the parameters ``p`` as a last input.
        parameters: the symbols ``p`` (SX, empty unless parametric).
        total_mass: m [kg], an expression of ``p`` when parametric.
        structure: hashable key of what is not a parameter (see
            :class:`~pedexo.dynamics.rbd_tree.TreeParameters`), the leg order and the foot
            shape: the parametric functions serve every model with this key.
    """

    def __init__(self, biped: BipedModel, *, parametric: bool = False, pivots: bool = True) -> None:
        self.biped = biped
        self.parametric = bool(parametric)
        dyn = CasadiDynamics(biped.model, parametric=parametric)
        self._dynamics = dyn
        p = dyn.parameters if parametric else None
        order = biped.pin_index  # our extended index -> Pinocchio velocity index
        inverse = np.argsort(order)

        def to_pin(x):
            return ca.vertcat(*[x[int(i)] for i in inverse])

        def from_pin(x):
            return ca.vertcat(*[x[int(i)] for i in order])

        stance = f"{biped.stance_leg}_foot"
        swing = f"{biped.swing_leg}_foot"
        q, dq = ca.SX.sym("q", 5), ca.SX.sym("dq", 5)
        ddq, u = ca.SX.sym("ddq", 5), ca.SX.sym("u", 4)
        qz = to_pin(ca.vertcat(0, 0, q))
        p_stance = dyn.frame_position(qz, stance, p)
        p_swing = dyn.frame_position(qz, swing, p)
        # rocker feet (radius R, 0: point feet): the foot frame C is the arc's centre, at
        # O + o(φ_stance) in the world, (R φ, R) while it rolls on its sole and the heel's or
        # toe's point beyond (pedexo.dynamics.rocker.sole_offset)
        rocker = parametric and biped.foot_radius != 0.0
        sole = ca.SX.sym("foot_radius"), ca.SX.sym("sole_heel_pitch"), ca.SX.sym("sole_toe_pitch")
        R, heel, toe = sole if rocker else (float(biped.foot_radius), *_arc(biped, pivots))
        self.parameters: ca.SX = ca.vertcat(dyn.parameters, *sole) if rocker else dyn.parameters
        self.parameter_names: tuple[str, ...] = dyn.tree_parameters.names + (
            SOLE_PARAMETERS if rocker else ()
        )
        self.structure: tuple = structure_key(biped)
        self.total_mass: Any = float(biped.total_mass)
        if parametric:
            names = dyn.tree_parameters.names
            masses = [dyn.parameters[j] for j, n in enumerate(names) if n.endswith(".mass")]
            self.total_mass = ca.sum1(ca.vertcat(*masses))
        k_st = ca.DM(biped.stance_pitch_gradient).T
        k_sw = ca.DM(biped.swing_pitch_gradient).T
        o_st = sole_offset_symbolic(ca.mtimes(k_st, q), R, heel, toe)
        o_sw = sole_offset_symbolic(ca.mtimes(k_sw, q), R, heel, toe)
        qe = ca.vertcat(o_st[0] - p_stance[0], o_st[1] - p_stance[2], q)
        Jphi = ca.jacobian(qe, q)
        dqe = ca.mtimes(Jphi, dq)
        ddqe = ca.mtimes(ca.jacobian(dqe, q), dq) + ca.mtimes(Jphi, ddq)
        tau_e = from_pin(dyn.rnea(to_pin(qe), to_pin(dqe), to_pin(ddqe), p))
        tau = ca.mtimes(Jphi.T, tau_e)
        M = ca.jacobian(tau, ddq)
        bias = ca.substitute(tau, ddq, ca.DM.zeros(5))
        B = ca.DM(biped.B)
        E = ca.vertcat(
            p_swing[0] - p_stance[0] + o_st[0] - o_sw[0],
            p_swing[2] - p_stance[2] + o_st[1] - o_sw[1],
        )
        dE = ca.mtimes(ca.jacobian(E, q), dq)

        # Impact (12) in extended coordinates: [M_e, -Jᵀ; J, 0] [dq_e⁺; F] = [M_e dq_e⁻; 0].
        Me = from_pin_matrix(dyn.mass_matrix(qz, p), order)
        p_swing_xz = ca.vertcat(p_swing[0], p_swing[2])
        # ∂(the landing foot's material contact point in the world)/∂q_e
        J_swing = ca.horzcat(ca.DM.eye(2), ca.jacobian(p_swing_xz - o_sw, q))
        J_stance = ca.horzcat(ca.DM.eye(2), -Jphi[:2, :])
        kkt = ca.blockcat([[Me, -J_swing.T], [J_swing, ca.DM.zeros(2, 2)]])
        sol = ca.solve(kkt, ca.vertcat(ca.mtimes(Me, dqe), ca.DM.zeros(2)))
        dqe_plus = sol[:7]
        impulse = sol[7:]
        relabel = ca.DM(biped.relabel_matrix)
        trailing = ca.mtimes(J_stance, dqe_plus)

        # Free (unconstrained) stance-foot acceleration: a_free = J_f M_e⁻¹ (B_e u − h_e) +
        # J̇_f q̇_e. The foot is hip + p_rel(q), so J̇_f q̇_e = d/dt(∂p_rel/∂q) q̇ = −(∂(J_φ q̇)/∂q
        # q̇)[:2] (the first two rows of J_φ are −∂p_rel/∂q).
        h_e = from_pin(dyn.rnea(to_pin(qe), to_pin(dqe), ca.DM.zeros(7), p))
        ddqe_free = ca.solve(Me, ca.mtimes(ca.DM(biped.B_e), u) - h_e)
        drift = -ca.mtimes(ca.jacobian(dqe, q), dq)[:2]
        a_free = ca.mtimes(J_stance, ddqe_free) + drift
        delassus = ca.mtimes(J_stance, ca.solve(Me, J_stance.T))

        def F(name: str, ins: list, outs: list, in_names: list, out_names: list) -> ca.Function:
            if parametric:
                ins, in_names = [*ins, self.parameters], [*in_names, "p"]
            return ca.Function(name, ins, outs, in_names, out_names)

        self.extended = F("extended", [q], [qe], ["q"], ["q_e"])
        self.extended_velocity = F("extended_velocity", [q, dq], [dqe], ["q", "dq"], ["dq_e"])
        self.inverse_dynamics = F(
            "inverse_dynamics", [q, dq, ddq], [tau], ["q", "dq", "ddq"], ["tau"]
        )
        self.mass_matrix = F("mass_matrix", [q], [M], ["q"], ["M"])
        self.bias = F("bias", [q, dq], [bias], ["q", "dq"], ["n"])
        self.forward_dynamics = F(
            "forward_dynamics",
            [q, dq, u],
            [ca.solve(M, ca.mtimes(B, u) - bias)],
            ["q", "dq", "u"],
            ["ddq"],
        )
        self.stance_force = F("stance_force", [q, dq, ddq], [tau_e[:2]], ["q", "dq", "ddq"], ["F"])
        self.swing_foot = F("swing_foot", [q], [E], ["q"], ["E"])
        self.swing_foot_velocity = F("swing_foot_velocity", [q, dq], [dE], ["q", "dq"], ["dE"])
        self.hip = F("hip", [q], [qe[:2]], ["q"], ["p_hip"])
        self.hip_velocity = F("hip_velocity", [q, dq], [dqe[:2]], ["q", "dq"], ["v_hip"])
        self.phase = F("phase", [q], [qe[0]], ["q"], ["theta"])
        self.impact = F(
            "impact",
            [q, dq],
            [ca.mtimes(relabel, q), ca.mtimes(relabel, dqe_plus[2:]), impulse, trailing],
            ["q", "dq"],
            ["q_plus", "dq_plus", "impulse", "trailing_velocity"],
        )
        self.free_foot_acceleration = F(
            "free_foot_acceleration", [q, dq, u], [a_free], ["q", "dq", "u"], ["a_free"]
        )
        self.delassus = F("delassus", [q], [delassus], ["q"], ["G"])
        self.extended_mass_matrix = F("extended_mass_matrix", [q], [Me], ["q"], ["M_e"])
        self.stance_foot_jacobian = F("stance_foot_jacobian", [q], [J_stance], ["q"], ["J_f"])

    def parameter_values(
        self, biped: BipedModel | None = None, *, pivots: bool = True
    ) -> np.ndarray:
        """``p`` (n,) of ``biped`` (default: the model built from), in the order of
        :attr:`parameter_names` (SI units: m, kg, kg·m, kg·m², rad); ``pivots`` as for the
        functions that are not parametric.

        Raises:
            InvalidInputError: ``biped`` has another structure (:attr:`structure`).
        """
        biped = self.biped if biped is None else biped
        if biped is not self.biped and structure_key(biped) != self.structure:
            raise InvalidInputError(
                "model", "another structure", "a model of the structure the functions serve"
            )
        values = self._dynamics.parameter_values(biped.model)
        if "foot_radius" in self.parameter_names:
            values = np.append(values, [float(biped.foot_radius), *_arc(biped, pivots)])
        return values

    @functools.cached_property
    def functions(self) -> dict[str, ca.Function]:
        """Every function by name."""
        names = [
            "extended",
            "extended_velocity",
            "inverse_dynamics",
            "mass_matrix",
            "bias",
            "forward_dynamics",
            "stance_force",
            "swing_foot",
            "swing_foot_velocity",
            "hip",
            "hip_velocity",
            "phase",
            "impact",
            "free_foot_acceleration",
            "delassus",
            "extended_mass_matrix",
            "stance_foot_jacobian",
        ]
        return {name: getattr(self, name) for name in names}


def _arc(biped: BipedModel, pivots: bool) -> tuple[float, float]:
    """The pitch range [rad] of the rocker's rolling: the sole's with ``pivots`` (the foot
    pivots about its heel or toe beyond it), else (−∞, ∞) (the arc goes on: the smooth
    extension an optimizer that holds the contact on the sole uses)."""
    return biped.sole_pitch_range if pivots else (-np.inf, np.inf)


def structure_key(biped: BipedModel) -> tuple:
    """The :attr:`BipedCasadi.structure` of ``biped``'s twin, without building it: the
    kinematic tree's structure (joints, axes, rotations, frames, gravity, which numbers are
    zero), the stance leg and coordinate order, point or rocker feet, the shanks' pitch
    gradients."""
    model = biped.model
    bodies, joint_body = unroll(model)
    gravity = np.asarray(model.gravity.linear, dtype=float).reshape(3)
    tree = TreeParameters(bodies, frames(model, joint_body), gravity)
    return (
        tree.structure,
        biped.stance_leg,
        tuple(int(i) for i in biped.pin_index),
        "rocker" if biped.foot_radius != 0.0 else 0.0,
        tuple(float(k) for k in biped.stance_pitch_gradient),
        tuple(float(k) for k in biped.swing_pitch_gradient),
    )


def from_pin_matrix(A, order: np.ndarray):
    """Rows and columns of a Pinocchio-ordered matrix in our extended order."""
    return ca.vertcat(*[ca.horzcat(*[A[int(i), int(j)] for j in order]) for i in order])
