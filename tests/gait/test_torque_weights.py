"""GaitOptions.torque_weights: the per-joint weights w_i of the torque term ρ T Σ_i w_i |u_i|²."""

from __future__ import annotations

import numpy as np
import pytest

import pedexo
from pedexo.gait import normative_torque_weights, optimize_gait

from ..conftest import default_gait


def _optimize(**options):
    child = pedexo.Child.from_age(8)
    fit = pedexo.fit_exoskeleton(child)
    return optimize_gait(pedexo.BipedModel.from_child(child, fit), child, fit=fit, **options)


def test_equal_weights_rescale_the_regularization():
    """ρ Σ_i c |u_i|² = (c ρ) Σ_i |u_i|²: weights (2, 2, 2, 2) at ρ / 2 pose the default
    problem, so they give the default gait (to the solver's tolerance)."""
    reference = default_gait(8)
    rho = reference.options["torque_regularization"]
    gait = _optimize(torque_weights=(2.0, 2.0, 2.0, 2.0), torque_regularization=rho / 2)
    assert gait.step_period == pytest.approx(reference.step_period, abs=1e-6)
    np.testing.assert_allclose(gait.q, reference.q, atol=1e-5)
    np.testing.assert_allclose(gait.u, reference.u, atol=1e-2)


def test_a_heavier_weight_moves_torque_off_that_joint():
    """Weighing the stance knee ten times the others lowers its RMS and peak torque."""
    reference = default_gait(8)
    gait = _optimize(torque_weights=(1.0, 10.0, 1.0, 1.0))
    assert gait.rms_torques()[1] < 0.7 * reference.rms_torques()[1]
    assert gait.peak_torques()[1] < 0.7 * reference.peak_torques()[1]
    assert gait.contact_valid()


def test_normative_weights_are_the_inverse_squared_normative_peaks():
    """The issue's normative peaks at free speed [N·m/kg]: stance hip 0.725, stance knee 0.367,
    swing hip 0.625, swing knee 0.260."""
    peaks = np.array([0.725, 0.367, 0.625, 0.260])
    # three digits: |Δp| ≤ 5e-4 on 0.260 is 3.8e-3 on 1/p²
    np.testing.assert_allclose(normative_torque_weights(), 1.0 / peaks**2, rtol=4e-3)
    assert normative_torque_weights("Fast") != normative_torque_weights("Free")
