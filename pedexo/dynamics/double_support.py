"""The double-support domain of the point-footed biped: both feet on the ground.

A step of the multi-domain gait (:mod:`pedexo.gait.double_support`) is single support → heel
strike → double support → trailing-foot lift-off → single support. Both domains use the pinned
coordinates of :class:`~pedexo.BipedModel` with the *leading* foot as the "stance" foot: at the
heel strike the legs are relabelled (Δ_q) as in the single-domain gait, the trailing foot stays
on the ground at E(q) = (−L, 0) behind the new stance foot (E: the "swing" foot relative to the
stance foot), and at its lift-off nothing is relabelled (the trailing foot becomes the swing
foot). This is the two-domain cycle of multi-domain HZD (FROST: Hereid & Ames, IROS 2017;
Atalante: Gurriet et al., ICRA 2018; Cassie's walking in double support: Reher et al.).

Double support (3 DoF on the 5 pinned coordinates): with F_t = (F_x, F_z) the ground force on
the trailing foot [N] and J_E = ∂E/∂q (2 × 5),

    M(q) q̈ + C(q, q̇) q̇ + G(q) = B u + J_Eᵀ F_t,     E(q) = (−L, 0)  (J_E q̇ = 0, J_E q̈ + J̇_E q̇ = 0),

and the leading foot's force is F_l = F_e − F_t, F_e being the pinned model's stance force
(the first two rows of the extended inverse dynamics, which carry both feet's forces). Four
actuators on three degrees of freedom: the split of the load between the legs is the
optimizer's.

Heel strike with the trailing foot staying down (a perfectly inelastic impact at both feet, the
trailing foot's impulse one-sided too): in extended coordinates

    [M_e  −J_lᵀ  −J_tᵀ] [q̇_e⁺]   [M_e q̇_e⁻]
    [J_l   0     0   ] [Λ_l ] = [   0    ]        (J_t q̇_e⁻ = 0 already),
    [J_t   0     0   ] [Λ_t ]   [   0    ]

then Δ_q. The single-domain map (12) is the special case without the J_t rows (trailing foot
free, which must then lift off). :class:`DoubleSupportCasadi` gives the optimizer these as
CasADi functions (built on :class:`~pedexo.dynamics.BipedCasadi`'s public functions);
:class:`DoubleSupportModel` computes them with Pinocchio (KKT systems of ``crba``,
``nonLinearEffects``, frame Jacobians and classical accelerations; the impact also by
``pin.impulseDynamics`` with two contacts), the second implementation the tests compare.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pinocchio as pin

from .biped import BipedModel
from .casadi_twin import BipedCasadi
from .contacts import point_contacts
from .rocker import contact_acceleration, contact_point_jacobian, inelastic_impact, sole_offset

__all__ = ["DoubleSupportCasadi", "DoubleSupportModel"]


class DoubleSupportCasadi:
    """CasADi functions of the double-support domain (see the module); pinned coordinates with
    the leading foot as the stance foot unless said otherwise.

    Attributes (``casadi.Function``):
        trailing_foot: q → E (2) [m], the trailing foot relative to the leading one.
        trailing_jacobian: q → J_E (2 × 5).
        trailing_drift: (q, dq) → J̇_E q̇ (2) [m/s²].
        residual: (q, dq, ddq, u, F_t) → M q̈ + C q̇ + G − B u − J_Eᵀ F_t (5).
        forces: (q, dq, ddq, F_t) → (F_l (2), F_t (2)) [N], world x and z.
        forward: (q, dq, u) → (q̈ (5), F_l (2), F_t (2)): the KKT solve of the domain.
        impact: (q⁻, dq⁻) of single support (stance = the foot that becomes the trailing one)
            → (q⁺, dq⁺ relabelled, Λ_l (2), Λ_t (2)) [N·s]: heel strike with both feet
            staying down.
    """

    def __init__(self, sym: BipedCasadi) -> None:
        self.sym = sym
        biped = sym.biped
        q, dq = ca.SX.sym("q", 5), ca.SX.sym("dq", 5)
        ddq, u, Ft = ca.SX.sym("ddq", 5), ca.SX.sym("u", 4), ca.SX.sym("F_t", 2)
        E = sym.swing_foot(q)
        JE = ca.jacobian(E, q)
        drift = ca.mtimes(ca.jacobian(ca.mtimes(JE, dq), q), dq)
        tau = sym.inverse_dynamics(q, dq, ddq)
        B = ca.DM(biped.B)
        residual = tau - ca.mtimes(B, u) - ca.mtimes(JE.T, Ft)
        Fl = sym.stance_force(q, dq, ddq) - Ft
        # forward: [M, -J_Eᵀ; J_E, 0] [q̈; F_t] = [B u - n; -J̇_E q̇]
        M = sym.mass_matrix(q)
        n = sym.bias(q, dq)
        kkt = ca.blockcat([[M, -JE.T], [JE, ca.DM.zeros(2, 2)]])
        sol = ca.solve(kkt, ca.vertcat(ca.mtimes(B, u) - n, -drift))
        ddq_f, Ft_f = sol[:5], sol[5:]
        Fl_f = sym.stance_force(q, dq, ddq_f) - Ft_f
        # heel strike with both feet staying down (extended coordinates, then relabel)
        Me = sym.extended_mass_matrix(q)
        J_st = sym.stance_foot_jacobian(q)  # the foot that stays down (becomes trailing)
        J_sw = J_st + ca.horzcat(ca.DM.zeros(2, 2), JE)  # the landing foot
        J = ca.vertcat(J_sw, J_st)
        dqe = sym.extended_velocity(q, dq)
        big = ca.blockcat([[Me, -J.T], [J, ca.DM.zeros(4, 4)]])
        imp = ca.solve(big, ca.vertcat(ca.mtimes(Me, dqe), ca.DM.zeros(4)))
        relabel = ca.DM(biped.relabel_matrix)

        F = ca.Function
        self.trailing_foot = F("trailing_foot", [q], [E], ["q"], ["E"])
        self.trailing_jacobian = F("trailing_jacobian", [q], [JE], ["q"], ["J_E"])
        self.trailing_drift = F("trailing_drift", [q, dq], [drift], ["q", "dq"], ["drift"])
        self.residual = F(
            "ds_residual", [q, dq, ddq, u, Ft], [residual], ["q", "dq", "ddq", "u", "F_t"], ["r"]
        )
        self.forces = F(
            "ds_forces",
            [q, dq, ddq, Ft],
            [Fl, Ft],
            ["q", "dq", "ddq", "F_t"],
            ["F_leading", "F_trailing"],
        )
        self.forward = F(
            "ds_forward",
            [q, dq, u],
            [ddq_f, Fl_f, Ft_f],
            ["q", "dq", "u"],
            ["ddq", "F_leading", "F_trailing"],
        )
        self.impact = F(
            "ds_impact",
            [q, dq],
            [ca.mtimes(relabel, q), ca.mtimes(relabel, imp[2:7]), imp[7:9], imp[9:11]],
            ["q", "dq"],
            ["q_plus", "dq_plus", "impulse_leading", "impulse_trailing"],
        )


class DoubleSupportModel:
    """The double-support domain computed with Pinocchio (the check of
    :class:`DoubleSupportCasadi` and the open-loop verification of a multi-domain gait).

    Pinned coordinates with the leading foot as the stance foot (``biped.stance_leg``).
    Rocker feet pivot about their heel or toe beyond the sole
    (:func:`~pedexo.dynamics.rocker.sole_offset`); with ``pivots`` False the arcs go on past
    it (the geometry an optimizer that holds the contacts on the soles designs with).
    """

    def __init__(self, biped: BipedModel, *, pivots: bool = True) -> None:
        self.biped = biped
        self.model = biped.model
        self.data = biped.model.createData()
        self.index = np.asarray(biped.pin_index)
        self.lead = biped.stance_foot_frame
        self.trail = biped.swing_foot_frame
        self.B_e = biped.B_e
        self.radius = float(biped.foot_radius)
        self.pivots = bool(pivots)
        self._arc = biped.sole_pitch_range if pivots else (-np.inf, np.inf)
        self._feet = (
            (self.lead, biped.stance_pitch_gradient),
            (self.trail, biped.swing_pitch_gradient),
        )
        self._lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED

    def _pin(self, x: np.ndarray) -> np.ndarray:
        out = np.empty(7)
        out[self.index] = x
        return out

    def _terms(self, q: np.ndarray, dq: np.ndarray):
        """(M_e, h_e, J (4 × 7) [leading; trailing] x-z rows, J̇ q̇_e (4)), our order."""
        qe, dqe = self.biped.extended_state(q, dq)
        m, d = self.model, self.data
        qp, vp = self._pin(qe), self._pin(dqe)
        Me = pin.crba(m, d, qp)[np.ix_(self.index, self.index)]
        he = pin.nonLinearEffects(m, d, qp, vp)[self.index]
        pin.forwardKinematics(m, d, qp, vp, np.zeros(7))
        pin.computeJointJacobians(m, d, qp)
        rows, drift = [], []
        q = np.asarray(q, float)
        for frame, gradient in self._feet:
            J = pin.getFrameJacobian(m, d, frame, self._lwa)[[0, 2]][:, self.index]
            # a rocker's contact constraint C − o(φ) (pedexo.dynamics.rocker.sole_offset):
            # its drift a_C − o''(φ) φ̇², rolling (C_x − R φ, C_z) without the o'' term
            a = pin.getFrameClassicalAcceleration(m, d, frame, self._lwa).linear
            offset = sole_offset(float(gradient @ q), self.radius, self._arc)
            rows.append(contact_point_jacobian(J, offset[1], gradient))
            drift.append(contact_acceleration(a, 0.0, float(np.dot(gradient, dq)), offset))
        return Me, he, np.vstack(rows), np.concatenate(drift), qe, dqe

    def torque_response(self, q, dq, u) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The double-support solution and its derivative in the torques: (sol (11), S (11 × 4),
        q_e (7), q̇_e (7)) with sol = (q̈_e (7) [m/s², rad/s²], F_l (2), F_t (2) [N]) under the
        torques u (4) [N·m] and S = ∂sol/∂u (the solution is affine in u); q_e, q̇_e the
        extended state (hip x, z, then q)."""
        Me, he, J, drift, qe, dqe = self._terms(np.asarray(q, float), np.asarray(dq, float))
        K = np.block([[Me, -J.T], [J, np.zeros((4, 4))]])
        rhs = np.zeros((11, 5))
        rhs[:7, 0] = self.B_e @ np.asarray(u, float) - he
        rhs[7:, 0] = -drift
        rhs[:7, 1:] = self.B_e
        out = np.linalg.solve(K, rhs)
        return out[:, 0], out[:, 1:], qe, dqe

    def forward(self, q, dq, u) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q̈ (5), F_l (2), F_t (2)) of the double-support domain under torques u (4)."""
        Me, he, J, drift, _, _ = self._terms(np.asarray(q, float), np.asarray(dq, float))
        K = np.block([[Me, -J.T], [J, np.zeros((4, 4))]])
        rhs = np.concatenate([self.B_e @ np.asarray(u, float) - he, -drift])
        sol = np.linalg.solve(K, rhs)
        return sol[2:7], sol[7:9], sol[9:11]

    def load_split(
        self, q: np.ndarray, dq: np.ndarray, u: np.ndarray, friction: float | None = None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(u', F_l (2), F_t (2) [N]): torques u' = u + α n that move the biped in double
        support exactly as u does, with the horizontal ground force shared between the feet as
        below, and the feet's forces under u'.

        Four actuators on three degrees of freedom leave one torque direction n (4,) that moves
        nothing: it only squeezes or spreads the feet, an internal force along the line between
        the contact points, horizontal on level ground. The normal forces and the total
        horizontal force H = F_l,x + F_t,x are fixed by the motion; α sets how H is shared.

        * ``friction`` None: ``F_t,x = H F_t,z / (F_l,z + F_t,z)``, both feet at the same
          friction ratio |H| / (F_l,z + F_t,z), the smallest that any split can give the more
          used of the two cones.
        * ``friction`` μ: the smallest |α| that puts both feet inside the cone |F_x| ≤ μ F_z
          (α = 0 when u already does); where no split can (|H| > μ (F_l,z + F_t,z)), the
          equal ratios above.

        Either way a trailing foot's tangential force falls to zero with its normal force. With
        no normal force on either foot, u is returned unchanged.
        """
        u = np.asarray(u, float)
        sol, S, _, _ = self.torque_response(q, dq, u)
        return self.split(u, sol, S, friction)

    def split(
        self, u: np.ndarray, sol: np.ndarray, S: np.ndarray, friction: float | None = None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`load_split` of the :meth:`torque_response` ``(sol, S)`` at u."""
        n = np.linalg.svd(S[:7])[2][-1]  # the torques that move nothing
        response = S @ n
        (Flx, Flz), (Ftx, Ftz) = sol[7:9], sol[9:11]
        normal, d = Flz + Ftz, float(response[9])
        if normal <= 0 or abs(d) < 1e-9:
            return u, sol[7:9], sol[9:11]
        alpha = ((Flx + Ftx) * Ftz / normal - Ftx) / d
        if friction is not None:
            # the shift f = α d of F_t,x (and −f of F_l,x) that keeps both inside their cones
            low = max(-friction * Ftz - Ftx, Flx - friction * Flz)
            high = min(friction * Ftz - Ftx, Flx + friction * Flz)
            if low <= high:
                alpha = min(max(0.0, low), high) / d
        sol = sol + alpha * response
        return u + alpha * n, sol[7:9], sol[9:11]

    def trailing_foot(self, q) -> np.ndarray:
        """E(q) (2) [m]: the trailing foot relative to the leading one."""
        return self.biped.swing_foot(q)

    def free_accelerations(self, q, dq, u) -> dict[str, np.ndarray]:
        """The feet's accelerations (x, z) [m/s²] with one contact removed, under the same
        state and torques: ``"leading"`` (its contact removed, the trailing one kept),
        ``"trailing"`` (the converse) and ``"both"`` removed. A z component ≤ 0 is the foot
        pressing into the ground without its contact: no alternative contact mode."""
        Me, he, J, drift, _, _ = self._terms(np.asarray(q, float), np.asarray(dq, float))
        tau = self.B_e @ np.asarray(u, float) - he
        out = {}
        for name, keep, watch in (
            ("leading", slice(2, 4), slice(0, 2)),
            ("trailing", slice(0, 2), slice(2, 4)),
        ):
            Jk = J[keep]
            K = np.block([[Me, -Jk.T], [Jk, np.zeros((2, 2))]])
            ddqe = np.linalg.solve(K, np.concatenate([tau, -drift[keep]]))[:7]
            out[name] = J[watch] @ ddqe + drift[watch]
        ddqe = np.linalg.solve(Me, tau)
        out["both"] = J @ ddqe + drift
        return out

    def impact(self, q, dq) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Heel strike with both feet staying down: (q⁺, dq⁺) relabelled, Λ_l, Λ_t (2) [N·s] on
        the landing and the trailing foot. ``q, dq``: single support, stance = the foot that
        stays down. Point feet by ``pin.impulseDynamics`` with two 3-D point contacts; rocker
        feet by the KKT system of both arcs' material contact points (Pinocchio's point
        contacts would hold the arc's centre, not its lowest point)."""
        q, dq = np.asarray(q, float), np.asarray(dq, float)
        if self.radius:
            return self._rocker_impact(q, dq)
        qe, dqe = self.biped.extended_state(q, dq)
        m = self.model
        d = m.createData()
        # in single support: swing lands, stance stays
        models, datas = point_contacts(m, d, (self.trail, self.lead))
        v = pin.impulseDynamics(
            m,
            d,
            self._pin(qe),
            self._pin(dqe),
            models,
            datas,
            0.0,
            pin.ProximalSettings(1e-14, 1e-10, 50),
        )
        dqe_plus = np.asarray(v)[self.index]
        lam_l = datas[0].contact_force.linear[[0, 2]].copy()
        lam_t = datas[1].contact_force.linear[[0, 2]].copy()
        return self.biped.relabel(q), self.biped.relabel(dqe_plus[2:]), lam_l, lam_t

    def _rocker_impact(self, q: np.ndarray, dq: np.ndarray):
        Me, _, J, _, _, dqe = self._terms(q, dq)
        # rows of _terms: the stance foot (stays down), then the swing foot (lands)
        dqe_plus, impulse = inelastic_impact(Me, J, dqe)
        return self.biped.relabel(q), self.biped.relabel(dqe_plus[2:]), impulse[2:], impulse[:2]
