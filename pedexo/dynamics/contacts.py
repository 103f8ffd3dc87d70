"""Pinocchio point contacts of a foot, set up once for constrained and impulse dynamics."""

from __future__ import annotations

from collections.abc import Sequence

import pinocchio as pin

__all__ = ["point_contacts"]


def point_contacts(
    model: pin.Model, data: pin.Data, frames: Sequence[int]
) -> tuple[pin.StdVec_RigidConstraintModel, pin.StdVec_RigidConstraintData]:
    """3-D point contacts at ``model``'s frames ``frames`` (LOCAL_WORLD_ALIGNED) and their
    data, initialized on ``data`` for ``pin.constraintDynamics`` and ``pin.impulseDynamics``
    (a point foot on the ground: the stance foot, a landing foot)."""
    contacts = pin.StdVec_RigidConstraintModel()
    contact_datas = pin.StdVec_RigidConstraintData()
    for frame_id in frames:
        frame = model.frames[frame_id]
        contact = pin.RigidConstraintModel(
            pin.ContactType.CONTACT_3D,
            model,
            frame.parentJoint,
            frame.placement,
            pin.ReferenceFrame.LOCAL_WORLD_ALIGNED,
        )
        contacts.append(contact)
        contact_datas.append(contact.createData())
    pin.initConstraintDynamics(model, data, contacts, contact_datas)
    return contacts, contact_datas
