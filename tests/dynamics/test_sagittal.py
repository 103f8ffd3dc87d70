"""The URDF as a sagittal planar Pinocchio model (pedexo/dynamics/sagittal.py): a URDF that
urdfdom refuses gets one error that carries urdfdom's own reason, and nothing on stderr."""

from __future__ import annotations

import sys

import pytest

import pedexo
from pedexo.dynamics import sagittal_model

REVOLUTE_WITHOUT_LIMITS = """<robot name="broken">
  <link name="a"/>
  <link name="b"/>
  <joint name="zz" type="revolute">
    <parent link="a"/><child link="b"/><axis xyz="0 1 0"/>
  </joint>
</robot>"""


def test_a_refused_urdf_says_why_in_one_error(capfd):
    with pytest.raises((RuntimeError, ValueError)) as caught:
        sagittal_model(REVOLUTE_WITHOUT_LIMITS)
    message = str(caught.value)
    assert "Joint [zz] is of type REVOLUTE but it does not specify limits" in message
    assert "\n" not in message
    out, err = capfd.readouterr()
    assert out == "" and err == ""


def test_a_valid_urdf_still_parses_and_stderr_is_kept(capfd):
    child = pedexo.Child.from_age(8)
    model = sagittal_model(pedexo.build_urdf(child))
    assert model.nq == 7
    print("after", file=sys.stderr)  # fd 2 is the terminal's again
    assert capfd.readouterr().err == "after\n"
