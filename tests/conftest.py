"""Shared fixtures: children, their URDFs and Pinocchio models (built once per session)."""

from __future__ import annotations

import functools
import subprocess
import sys

import pytest

import pedexo


def fresh_python(code: str) -> str:
    """The standard output of ``code`` run in a fresh interpreter (nothing imported yet)."""
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return run.stdout.strip()


@functools.cache
def urdf_for(age: float, exo: bool = True, snap: bool = True) -> str:
    child = pedexo.Child.from_age(age)
    return pedexo.build_urdf(child, pedexo.fit_exoskeleton(child, snap_to_hole=snap), exo=exo)


def planar_model(urdf: str):
    """The URDF under the sagittal planar root (x, z, pitch), as pedexo builds it."""
    from pedexo.dynamics.sagittal import sagittal_model

    return sagittal_model(urdf)


@functools.cache
def default_gait(age: float = 8):
    """The default optimized gait of the average child of ``age`` (built once per session)."""
    from pedexo.dynamics.biped import BipedModel
    from pedexo.gait import optimize_gait

    child = pedexo.Child.from_age(age)
    fit = pedexo.fit_exoskeleton(child)
    return optimize_gait(BipedModel.from_child(child, fit), child, fit=fit)


@functools.cache
def paper_gait(age: float = 8):
    """The paper-mode gait (``GaitOptions.paper()``) of the average child of ``age`` (built
    once per session)."""
    from pedexo.dynamics.biped import BipedModel
    from pedexo.gait import GaitOptions, optimize_gait

    child = pedexo.Child.from_age(age)
    fit = pedexo.fit_exoskeleton(child)
    model = BipedModel.from_child(child, fit)
    return optimize_gait(model, child, fit=fit, options=GaitOptions.paper())


@functools.cache
def device_gait(age: float = 8):
    """The device mode's gait (rocker feet, ``GaitOptions.device()``) of the average
    child of ``age`` (built once per session)."""
    from pedexo.dynamics.biped import BipedModel
    from pedexo.gait import GaitOptions, optimize_gait

    child = pedexo.Child.from_age(age)
    fit = pedexo.fit_exoskeleton(child)
    model = BipedModel.from_child(child, fit, foot="rocker")
    return optimize_gait(model, child, fit=fit, options=GaitOptions.device())


@functools.cache
def two_domain_gait(age: float = 8):
    """The two-domain gait (double support after the heel strike) of rocker feet under the
    device-mode options, with its model (built once per session): the default arc, both
    contacts held on the arcs of their soles (``sole_contact``: the trailing foot rolls onto
    its toe and leaves from it, no heel rise), as ``docs/double_support_results.txt`` studies
    it."""
    from pedexo.dynamics.biped import BipedModel
    from pedexo.gait import GaitOptions
    from pedexo.gait.double_support import DoubleSupportOptions, optimize_multidomain_gait

    child = pedexo.Child.from_age(age)
    fit = pedexo.fit_exoskeleton(child)
    model = BipedModel.from_child(child, fit, foot="rocker")
    options = DoubleSupportOptions(gait=GaitOptions.device(sole_contact=True))
    return model, optimize_multidomain_gait(model, child, fit=fit, options=options)


@pytest.fixture(scope="session")
def child8() -> pedexo.Child:
    return pedexo.Child.from_age(8)
