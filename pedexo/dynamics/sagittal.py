"""The URDF of the child + exoskeleton as a sagittal planar Pinocchio model: the fixed-base tree
under a root of three 1-DoF joints (x, z, pitch about +y), the extended model (11) of
:class:`~pedexo.dynamics.BipedModel`."""

from __future__ import annotations

import pinocchio as pin

from ..conventions import ROOT_JOINTS

__all__ = ["sagittal_model"]


def sagittal_model(urdf: str) -> pin.Model:
    """The URDF under a sagittal planar root: translations x, z and pitch about +y.

    The root is three 1-DoF joints (``root_x``, ``root_z``, ``root_pitch``) with the URDF's
    fixed-base tree appended, not one ``JointModelComposite``: Pinocchio 4.1.0 computes the
    Coriolis matrix and the RNEA/ABA/impulse derivatives of a composite joint wrongly.
    """
    fixed = pin.buildModelFromXML(urdf)
    base = pin.Model()
    joint = 0
    for name, joint_model in zip(
        ROOT_JOINTS, (pin.JointModelPX(), pin.JointModelPZ(), pin.JointModelRY())
    ):
        joint = base.addJoint(joint, joint_model, pin.SE3.Identity(), name)
    frame = base.addFrame(pin.Frame("root", joint, 0, pin.SE3.Identity(), pin.FrameType.OP_FRAME))
    model = pin.appendModel(base, fixed, frame, pin.SE3.Identity())
    model.name = fixed.name
    return model
