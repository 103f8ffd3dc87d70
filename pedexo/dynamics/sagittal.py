"""The URDF of the child + exoskeleton as a sagittal planar Pinocchio model: the fixed-base tree
under a root of three 1-DoF joints (x, z, pitch about +y), the extended model (11) of
:class:`~pedexo.dynamics.BipedModel`."""

from __future__ import annotations

import os
import sys
import tempfile

import pinocchio as pin

from ..conventions import ROOT_JOINTS

__all__ = ["sagittal_model"]


def sagittal_model(urdf: str) -> pin.Model:
    """The URDF under a sagittal planar root: translations x, z and pitch about +y.

    The root is three 1-DoF joints (``root_x``, ``root_z``, ``root_pitch``) with the URDF's
    fixed-base tree appended, not one ``JointModelComposite``: Pinocchio 4.1.0 computes the
    Coriolis matrix and the RNEA/ABA/impulse derivatives of a composite joint wrongly.
    """
    fixed = _parse(urdf)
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


def _parse(urdf: str) -> pin.Model:
    """Pinocchio's model of the URDF text. urdfdom (C++) writes its reasons for refusing a URDF
    to the process's stderr and Pinocchio's error says only that the URDF is invalid; here
    those lines go into the error instead (one line for the user), and the lines of a URDF
    that parses (warnings) still go to stderr. (fd 2 is the process's: another thread's
    output in those milliseconds is held back with urdfdom's.)"""
    try:
        sys.stderr.flush()
        saved = os.dup(2)
    except (AttributeError, OSError):  # no stderr to keep clean (pythonw, 2>&-)
        return pin.buildModelFromXML(urdf)
    with tempfile.TemporaryFile() as sink:
        os.dup2(sink.fileno(), 2)
        try:
            model, error = pin.buildModelFromXML(urdf), None
        except (RuntimeError, ValueError) as exc:
            model, error = None, exc
        finally:
            os.dup2(saved, 2)
            os.close(saved)
        sink.seek(0)
        said = sink.read().decode("utf-8", "replace")
    if error is None:
        sys.stderr.write(said)
        return model
    reasons = [
        line.strip().removeprefix("Error:").strip()
        for line in said.splitlines()
        if line.strip() and not line.strip().startswith("at line")
    ]
    raise type(error)(" ".join([str(error).strip(), *(f"{r}." for r in reasons)])) from None
