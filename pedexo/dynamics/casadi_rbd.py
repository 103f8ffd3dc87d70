"""Rigid-body dynamics of a Pinocchio model as CasADi expressions (exact derivatives).

The ``pin`` wheel has no ``pinocchio.casadi``, so this module rebuilds the dynamics the
gait optimizer needs from the Pinocchio model's own data (joint types and placements,
parents, inertias, frames, gravity) with spatial algebra in the Pinocchio convention:
motion vectors are ``[linear; angular]``, force vectors ``[force; torque]``, body
quantities are expressed in the body (joint) frame, the placement of body ``i`` in its
parent is ``jointPlacements[i] * M_joint(q_i)``, and gravity enters as the base
acceleration ``-g``.

Everything is written once with ``casadi.SX`` symbols and wrapped into ``casadi.Function``
objects, so the results can be differentiated exactly (first and second derivatives for
IPOPT) and evaluated fast.

Supported joints: ``JointModelRX/RY/RZ``, ``JointModelPX/PY/PZ``,
``JointModelRevoluteUnaligned``, ``JointModelPrismaticUnaligned`` and
``JointModelComposite`` of those (e.g. the sagittal planar floating base PX-PZ-RY).
A composite joint is unrolled into a chain of one-degree-of-freedom joints joined by
massless bodies, which gives exactly the same dynamics as Pinocchio's composite joint
(:mod:`pedexo.dynamics.rbd_tree`).

The model's numbers are copied when a :class:`CasadiDynamics` is built: later changes to
the Pinocchio model are not seen. With ``parametric=True`` they are not baked in: every
function takes a last input ``p``, the model's nonzero placement translations, inertial
parameters and frame translations (:class:`~pedexo.dynamics.rbd_tree.TreeParameters`), and
:meth:`CasadiDynamics.parameter_values` gives ``p`` of any model of the same structure.
"""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np
import pinocchio as pin

from ..errors import InvalidInputError
from .rbd_tree import Body, Frame, TreeParameters, frames, unroll

__all__ = ["CasadiDynamics"]

# Names accepted by CasadiDynamics.function() (besides "frame_*:<frame name>").
_FUNCTION_ALIASES = {
    "rnea": "rnea",
    "M": "M",
    "mass_matrix": "M",
    "nle": "nle",
    "nonlinear_effects": "nle",
    "g": "g",
    "gravity": "g",
    "com": "com",
    "center_of_mass": "com",
    "kinetic_energy": "kinetic_energy",
    "potential_energy": "potential_energy",
}
_FRAME_FUNCTIONS = ("frame_position", "frame_rotation", "frame_velocity")


def _skew(x: Any) -> Any:
    """Skew-symmetric matrix [x]× of a 3-vector (numpy or CasADi)."""
    return ca.vertcat(
        ca.horzcat(0, -x[2], x[1]),
        ca.horzcat(x[2], 0, -x[0]),
        ca.horzcat(-x[1], x[0], 0),
    )


def _const(x: Any) -> Any:
    """A number as a ``casadi.DM``; a symbol (a parameter, :mod:`.rbd_tree`) as it is."""
    if isinstance(x, (ca.SX, ca.MX)):
        return x
    return ca.DM(np.asarray(x, dtype=float))


class _Kinematics:
    """Symbolic forward kinematics and velocities of every unrolled body (SX)."""

    def __init__(self, bodies: list[Body], q: Any, v: Any | None, a: Any | None, a0: Any):
        n = len(bodies)
        self.R: list[Any] = [None] * n  # liMi rotation (body in parent)
        self.p: list[Any] = [None] * n  # liMi translation
        self.oR: list[Any] = [None] * n  # oMi rotation (body in world)
        self.op: list[Any] = [None] * n  # oMi translation
        self.vl: list[Any] = [None] * n  # body velocity, linear / angular (body frame)
        self.vw: list[Any] = [None] * n
        self.al: list[Any] = [None] * n  # body acceleration incl. -g (body frame)
        self.aw: list[Any] = [None] * n
        zero = ca.SX.zeros(3, 1)
        for i, b in enumerate(bodies):
            qi = q[b.index]
            RJ, pJ = _joint_transform(b, qi)
            RP = _const(b.rotation)
            self.R[i] = ca.mtimes(RP, RJ)
            self.p[i] = _const(b.translation) + ca.mtimes(RP, pJ)
            if b.parent < 0:
                self.oR[i], self.op[i] = self.R[i], self.p[i]
            else:
                Rp, pp = self.oR[b.parent], self.op[b.parent]
                self.oR[i] = ca.mtimes(Rp, self.R[i])
                self.op[i] = pp + ca.mtimes(Rp, self.p[i])
            if v is None:
                continue
            ax = _const(b.axis)
            sl, sw = (zero, ax) if b.revolute else (ax, zero)
            if b.parent < 0:
                vl, vw = zero, zero
            else:
                vl, vw = _act_inv_motion(self.R[i], self.p[i], self.vl[b.parent], self.vw[b.parent])
            vi = v[b.index]
            self.vl[i] = vl + sl * vi
            self.vw[i] = vw + sw * vi
            if a is None:
                continue
            if b.parent < 0:
                al, aw = _act_inv_motion(self.R[i], self.p[i], a0[0], a0[1])
            else:
                al, aw = _act_inv_motion(self.R[i], self.p[i], self.al[b.parent], self.aw[b.parent])
            # a_i = X a_parent + S qdd + v_i x (S qd)
            cl, cw = _cross_motion(self.vl[i], self.vw[i], sl * vi, sw * vi)
            ai = a[b.index]
            self.al[i] = al + sl * ai + cl
            self.aw[i] = aw + sw * ai + cw


def _joint_transform(b: Body, qi: Any) -> tuple[Any, Any]:
    """Rotation and translation of a 1-DoF joint at coordinate ``qi``."""
    zero = ca.SX.zeros(3, 1)
    if not b.revolute:
        return ca.SX.eye(3), _const(b.axis) * qi
    c, s = ca.cos(qi), ca.sin(qi)
    k = _basis_index(b.axis)
    if k == 0:
        R = ca.vertcat(ca.horzcat(1, 0, 0), ca.horzcat(0, c, -s), ca.horzcat(0, s, c))
    elif k == 1:
        R = ca.vertcat(ca.horzcat(c, 0, s), ca.horzcat(0, 1, 0), ca.horzcat(-s, 0, c))
    elif k == 2:
        R = ca.vertcat(ca.horzcat(c, -s, 0), ca.horzcat(s, c, 0), ca.horzcat(0, 0, 1))
    else:  # Rodrigues, as Pinocchio's toRotationMatrix
        u = b.axis
        R = c * ca.SX.eye(3) + s * _skew(_const(u)) + (1 - c) * _const(np.outer(u, u))
    return R, zero


def _basis_index(axis: np.ndarray) -> int:
    """k if ``axis`` is exactly the k-th unit vector, else -1."""
    for k in range(3):
        e = np.zeros(3)
        e[k] = 1.0
        if np.array_equal(axis, e):
            return k
    return -1


def _act_inv_motion(R: Any, p: Any, vl: Any, vw: Any) -> tuple[Any, Any]:
    """Motion in the parent frame -> child frame (Pinocchio ``SE3.actInv``)."""
    Rt = R.T
    return ca.mtimes(Rt, vl - ca.cross(p, vw)), ca.mtimes(Rt, vw)


def _act_force(R: Any, p: Any, f: Any, n: Any) -> tuple[Any, Any]:
    """Force in the child frame -> parent frame (Pinocchio ``SE3.act``)."""
    fp = ca.mtimes(R, f)
    return fp, ca.mtimes(R, n) + ca.cross(p, fp)


def _cross_motion(vl: Any, vw: Any, ml: Any, mw: Any) -> tuple[Any, Any]:
    """Spatial motion cross product v × m."""
    return ca.cross(vw, ml) + ca.cross(vl, mw), ca.cross(vw, mw)


def _cross_force(vl: Any, vw: Any, f: Any, n: Any) -> tuple[Any, Any]:
    """Spatial force cross product v ×* f."""
    return ca.cross(vw, f), ca.cross(vw, n) + ca.cross(vl, f)


def _inertia_times(m: Any, h: Any, Ibar: Any, vl: Any, vw: Any) -> tuple[Any, Any]:
    """Spatial inertia (mass, first moment, inertia about the origin) times a motion."""
    return m * vl - ca.cross(h, vw), ca.mtimes(Ibar, vw) + ca.cross(h, vl)


class CasadiDynamics:
    """Rigid-body dynamics of a Pinocchio model as CasADi functions with exact derivatives.

    Each method accepts ``casadi.SX`` or ``casadi.MX`` expressions (the result is of the
    same kind) or numbers (numpy arrays, lists, ``casadi.DM``; the result is a
    ``casadi.DM``). The methods call ready-made ``casadi.Function`` objects, which
    :meth:`function` returns for direct use.

    Attributes:
        model: the Pinocchio model the dynamics were built from.
        nq, nv: sizes of the configuration and velocity vectors (equal).
        frame_names: names of the model's frames, in Pinocchio's order.
    """

    def __init__(self, model: pin.Model, *, parametric: bool = False) -> None:
        self.model = model
        self.nq: int = int(model.nq)
        self.nv: int = int(model.nv)
        if self.nq != self.nv:
            raise InvalidInputError(
                "model", f"nq = {self.nq}, nv = {self.nv}", "a model with nq == nv"
            )
        bodies, self._joint_body = unroll(model)
        frame_map = frames(model, self._joint_body)
        g = model.gravity
        self._a0 = (
            -_const(np.asarray(g.linear).reshape(3)),
            -_const(np.asarray(g.angular).reshape(3)),
        )
        self._gravity = np.asarray(g.linear, dtype=float).reshape(3).copy()
        self.frame_names: list[str] = [f.name for f in model.frames]
        self.parametric = bool(parametric)
        self.tree_parameters = TreeParameters(bodies, frame_map, self._gravity)
        self._masses = [float(b.mass) for b in bodies]  # numbers, also when parametric
        self.parameters: ca.SX = ca.SX.sym("p", len(self.tree_parameters) if parametric else 0)
        if parametric:
            bodies, frame_map = self.tree_parameters.symbolic(bodies, frame_map, self.parameters)
        self._bodies: list[Body] = bodies
        self._frames: dict[str, Frame] = frame_map
        self._q = ca.SX.sym("q", self.nq)
        self._v = ca.SX.sym("v", self.nv)
        self._a = ca.SX.sym("a", self.nv)
        self._functions: dict[str, ca.Function] = {}

    @property
    def structure(self) -> tuple:
        """Hashable key of the model's structure (see :class:`TreeParameters`): the
        parametric functions serve every model with this key."""
        return self.tree_parameters.structure

    def parameter_values(self, model: pin.Model | None = None) -> np.ndarray:
        """The parameter vector ``p`` (n,) of ``model`` (default: the model built from).

        Raises:
            InvalidInputError: ``model`` has another structure (joints, axes, rotations,
                frames, or a zero where this model has a nonzero number, or vice versa).
        """
        model = self.model if model is None else model
        bodies, joint_body = unroll(model)
        frame_map = frames(model, joint_body)
        gravity = np.asarray(model.gravity.linear, dtype=float).reshape(3)
        other = TreeParameters(bodies, frame_map, gravity)
        if other.structure != self.structure:
            raise InvalidInputError(
                "model", "another kinematic structure", "the structure the dynamics were built for"
            )
        return self.tree_parameters.values(bodies, frame_map)

    # -- public API --------------------------------------------------------------------------

    def rnea(self, q: Any, v: Any, a: Any, p: Any = None) -> Any:
        """Joint forces τ = M(q) a + C(q, v) v + g(q) [N, N·m], like ``pin.rnea``.

        Args:
            q: configuration [m, rad], v: velocity [m/s, rad/s], a: acceleration
                [m/s², rad/s²]; p: the parameters (parametric dynamics only).
        """
        return self._call("rnea", p, q, v, a)

    def mass_matrix(self, q: Any, p: Any = None) -> Any:
        """Full symmetric joint-space mass matrix M(q) [kg, kg·m, kg·m²] (``pin.crba``
        symmetrized)."""
        return self._call("M", p, q)

    def nonlinear_effects(self, q: Any, v: Any, p: Any = None) -> Any:
        """Coriolis, centrifugal and gravity forces C(q, v) v + g(q) [N, N·m], like
        ``pin.nonLinearEffects``."""
        return self._call("nle", p, q, v)

    def gravity(self, q: Any, p: Any = None) -> Any:
        """Generalized gravity g(q) [N, N·m], like ``pin.computeGeneralizedGravity``."""
        return self._call("g", p, q)

    def frame_position(self, q: Any, frame_name: str, p: Any = None) -> Any:
        """Position [m] of a frame's origin in the world (``data.oMf[id].translation``)."""
        return self._call(f"frame_position:{frame_name}", p, q)

    def frame_rotation(self, q: Any, frame_name: str, p: Any = None) -> Any:
        """Orientation of a frame in the world, a 3×3 rotation matrix
        (``data.oMf[id].rotation``)."""
        return self._call(f"frame_rotation:{frame_name}", p, q)

    def frame_velocity(self, q: Any, v: Any, frame_name: str, p: Any = None) -> Any:
        """Linear velocity [m/s] of a frame's origin in world axes (the time derivative of
        :meth:`frame_position`; ``pin.getFrameVelocity(..., LOCAL_WORLD_ALIGNED).linear``)."""
        return self._call(f"frame_velocity:{frame_name}", p, q, v)

    def center_of_mass(self, q: Any, p: Any = None) -> Any:
        """Position [m] of the centre of mass in the world, like ``pin.centerOfMass``."""
        return self._call("com", p, q)

    def kinetic_energy(self, q: Any, v: Any, p: Any = None) -> Any:
        """Kinetic energy [J], like ``pin.computeKineticEnergy``."""
        return self._call("kinetic_energy", p, q, v)

    def potential_energy(self, q: Any, p: Any = None) -> Any:
        """Gravitational potential energy [J], like ``pin.computePotentialEnergy``."""
        return self._call("potential_energy", p, q)

    def function(self, name: str) -> ca.Function:
        """A ready-made ``casadi.Function`` (built once, then cached).

        Args:
            name: ``"rnea"`` (q, v, a → tau), ``"M"`` or ``"mass_matrix"`` (q → M),
                ``"nle"`` (q, v → nle), ``"g"`` or ``"gravity"`` (q → g), ``"com"``
                (q → com), ``"kinetic_energy"`` (q, v → T), ``"potential_energy"``
                (q → V), ``"frame_position:<frame>"`` (q → p), ``"frame_rotation:<frame>"``
                (q → R), ``"frame_velocity:<frame>"`` (q, v → linear velocity). A
                parametric function takes the parameters ``p`` as a last input.
        """
        key = self._canonical(name)
        if key in self._functions:
            return self._functions[key]
        q, v, a = self._q, self._v, self._a
        zeros = ca.SX.zeros(self.nv, 1)
        if key == "rnea":
            ins, outs = [q, v, a], [self._rnea_expr(q, v, a)]
            names = (["q", "v", "a"], ["tau"])
        elif key == "M":
            ins, outs, names = [q], [self._crba_expr(q)], (["q"], ["M"])
        elif key == "nle":
            ins, outs = [q, v], [self._rnea_expr(q, v, zeros)]
            names = (["q", "v"], ["nle"])
        elif key == "g":
            ins, outs, names = [q], [self._rnea_expr(q, zeros, zeros)], (["q"], ["g"])
        elif key == "com":
            ins, outs, names = [q], [self._com_expr(q)], (["q"], ["com"])
        elif key == "kinetic_energy":
            ins, outs = [q, v], [self._kinetic_expr(q, v)]
            names = (["q", "v"], ["kinetic_energy"])
        elif key == "potential_energy":
            ins, outs = [q], [self._potential_expr(q)]
            names = (["q"], ["potential_energy"])
        else:
            kind, frame = key.split(":", 1)
            if kind == "frame_velocity":
                ins, outs = [q, v], [self._frame_velocity_expr(q, v, frame)]
                names = (["q", "v"], ["v_frame"])
            else:
                pos, rot = self._frame_placement_expr(q, frame)
                if kind == "frame_position":
                    ins, outs, names = [q], [pos], (["q"], ["p_frame"])
                else:
                    ins, outs, names = [q], [rot], (["q"], ["R_frame"])
        fname = key.replace(":", "_")
        if self.parametric:
            ins, names = [*ins, self.parameters], ([*names[0], "p"], names[1])
        fun = ca.Function(fname, ins, outs, names[0], names[1])
        self._functions[key] = fun
        return fun

    # -- internals ---------------------------------------------------------------------------

    def _call(self, name: str, p: Any, *args: Any) -> Any:
        if self.parametric:
            if p is None:
                raise InvalidInputError("p", None, "the parameters of parametric dynamics")
            return self.function(name)(*args, p)
        return self.function(name)(*args)

    def _canonical(self, name: str) -> str:
        if name in _FUNCTION_ALIASES:
            return _FUNCTION_ALIASES[name]
        kind, sep, frame = name.partition(":")
        if sep and kind in _FRAME_FUNCTIONS:
            self._frame(frame)
            return name
        raise InvalidInputError(
            "function name",
            name,
            f"one of {sorted(_FUNCTION_ALIASES)} or '<kind>:<frame name>' with kind in "
            f"{list(_FRAME_FUNCTIONS)}",
        )

    def _frame(self, frame_name: str) -> tuple[int, np.ndarray, Any]:
        try:
            f = self._frames[frame_name]
            return f.body, f.rotation, f.translation
        except KeyError:
            raise InvalidInputError(
                "frame_name", frame_name, f"one of the model's frames {self.frame_names}"
            ) from None

    def _rnea_expr(self, q: Any, v: Any, a: Any) -> Any:
        kin = _Kinematics(self._bodies, q, v, a, self._a0)
        n = len(self._bodies)
        fl: list[Any] = [None] * n
        fn: list[Any] = [None] * n
        for i, b in enumerate(self._bodies):
            m, h, Ib = b.mass, _const(b.first_moment), _const(b.inertia)
            f1, n1 = _inertia_times(m, h, Ib, kin.al[i], kin.aw[i])
            hl, hw = _inertia_times(m, h, Ib, kin.vl[i], kin.vw[i])
            f2, n2 = _cross_force(kin.vl[i], kin.vw[i], hl, hw)
            fl[i], fn[i] = f1 + f2, n1 + n2
        tau: list[Any] = [None] * self.nv
        for i in reversed(range(n)):
            b = self._bodies[i]
            tau[b.index] = ca.dot(_const(b.axis), fn[i] if b.revolute else fl[i])
            if b.parent >= 0:
                pf, pn = _act_force(kin.R[i], kin.p[i], fl[i], fn[i])
                fl[b.parent] = fl[b.parent] + pf
                fn[b.parent] = fn[b.parent] + pn
        return ca.vertcat(*tau)

    def _crba_expr(self, q: Any) -> Any:
        """Composite-rigid-body algorithm (smaller than differentiating RNEA, see tests)."""
        kin = _Kinematics(self._bodies, q, None, None, self._a0)
        n = len(self._bodies)
        mc: list[Any] = [b.mass for b in self._bodies]
        hc: list[Any] = [_const(b.first_moment) for b in self._bodies]
        Ic: list[Any] = [_const(b.inertia) for b in self._bodies]
        M = ca.SX.zeros(self.nv, self.nv)
        for i in reversed(range(n)):
            b = self._bodies[i]
            ax = _const(b.axis)
            zero = ca.DM.zeros(3, 1)
            sl, sw = (zero, ax) if b.revolute else (ax, zero)
            f, t = _inertia_times(mc[i], hc[i], Ic[i], sl, sw)
            M[b.index, b.index] = ca.dot(ax, t if b.revolute else f)
            j = i
            while self._bodies[j].parent >= 0:
                f, t = _act_force(kin.R[j], kin.p[j], f, t)
                j = self._bodies[j].parent
                bj = self._bodies[j]
                axj = _const(bj.axis)
                mij = ca.dot(axj, t if bj.revolute else f)
                M[b.index, bj.index] = mij
                M[bj.index, b.index] = mij
            if b.parent >= 0:
                m2, h2, I2 = _transform_inertia(kin.R[i], kin.p[i], mc[i], hc[i], Ic[i])
                k = b.parent
                mc[k], hc[k], Ic[k] = mc[k] + m2, hc[k] + h2, Ic[k] + I2
        return M

    def _frame_placement_expr(self, q: Any, frame_name: str) -> tuple[Any, Any]:
        body, Rf, pf = self._frame(frame_name)
        if body < 0:
            return ca.SX(_const(pf)), ca.SX(_const(Rf))
        kin = _Kinematics(self._bodies, q, None, None, self._a0)
        oR, op = kin.oR[body], kin.op[body]
        return op + ca.mtimes(oR, _const(pf)), ca.mtimes(oR, _const(Rf))

    def _frame_velocity_expr(self, q: Any, v: Any, frame_name: str) -> Any:
        body, _, pf = self._frame(frame_name)
        if body < 0:
            return ca.SX.zeros(3, 1)
        kin = _Kinematics(self._bodies, q, v, None, self._a0)
        local = kin.vl[body] + ca.cross(kin.vw[body], _const(pf))
        return ca.mtimes(kin.oR[body], local)

    def _com_expr(self, q: Any) -> Any:
        if sum(self._masses) <= 0.0:
            raise InvalidInputError("model", "total mass 0 kg", "a model with positive mass")
        kin = _Kinematics(self._bodies, q, None, None, self._a0)
        acc = ca.SX.zeros(3, 1)
        for i, b in enumerate(self._bodies):
            if self._masses[i] != 0.0:
                acc = acc + b.mass * kin.op[i] + ca.mtimes(kin.oR[i], _const(b.first_moment))
        return acc / sum(b.mass for b in self._bodies)

    def _kinetic_expr(self, q: Any, v: Any) -> Any:
        kin = _Kinematics(self._bodies, q, v, None, self._a0)
        energy = ca.SX(0)
        for i, b in enumerate(self._bodies):
            hl, hw = _inertia_times(
                b.mass, _const(b.first_moment), _const(b.inertia), kin.vl[i], kin.vw[i]
            )
            energy = energy + ca.dot(kin.vl[i], hl) + ca.dot(kin.vw[i], hw)
        return 0.5 * energy

    def _potential_expr(self, q: Any) -> Any:
        kin = _Kinematics(self._bodies, q, None, None, self._a0)
        g = _const(self._gravity)
        energy = ca.SX(0)
        for i, b in enumerate(self._bodies):
            if self._masses[i] != 0.0:
                com_mass = b.mass * kin.op[i] + ca.mtimes(kin.oR[i], _const(b.first_moment))
                energy = energy - ca.dot(g, com_mass)
        return energy


def _transform_inertia(R: Any, p: Any, m: Any, h: Any, Ibar: Any) -> tuple[Any, Any, Any]:
    """Spatial inertia (mass, first moment, inertia about the origin) child -> parent frame."""
    Rh = ca.mtimes(R, h)
    Sp, SRh = _skew(p), _skew(Rh)
    I2 = ca.mtimes(ca.mtimes(R, Ibar), R.T) - ca.mtimes(SRh, Sp) - ca.mtimes(Sp, SRh)
    I2 = I2 - m * ca.mtimes(Sp, Sp)
    return m, Rh + m * p, I2
