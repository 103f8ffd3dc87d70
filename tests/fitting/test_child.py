"""The child: Table 1 census means and Winter's segments against Table 2 of the paper."""

from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st

import pedexo

# Table 2 of the paper: 8-year-old child, (length [m], mass [kg], CoM [m], inertia [kg m^2]).
TABLE2 = {
    "hat": (0.621, 21.42, 0.389, 2.0318),
    "thigh": (0.324, 3.16, 0.140, 0.0345),
    "shank": (0.377, 1.93, 0.228, 0.0473),
}
# Table 1: age -> (mass [kg], height [m]).
TABLE1 = {6: (23.9, 1.188), 8: (31.6, 1.321), 11: (46.5, 1.493)}


@pytest.mark.parametrize("name", sorted(TABLE2))
def test_segments_reproduce_table2(child8, name):
    part = getattr(child8, name)
    for value, paper in zip((part.length, part.mass, part.com, part.inertia), TABLE2[name]):
        assert value == pytest.approx(paper, rel=5e-3)


@pytest.mark.parametrize("age", sorted(TABLE1))
def test_from_age_uses_table1_means(age):
    child = pedexo.Child.from_age(age)
    assert (child.mass, child.height) == pytest.approx(TABLE1[age], rel=1e-12)


def test_interpolation_is_linear_between_rows():
    mid = pedexo.Child.from_age(9.5)
    assert mid.height == pytest.approx((1.321 + 1.493) / 2, rel=1e-12)
    assert mid.mass == pytest.approx((31.6 + 46.5) / 2, rel=1e-12)


@given(st.floats(6.0, 11.0))
def test_census_child_is_monotonic_and_consistent(age):
    child = pedexo.Child.from_age(age)
    older = pedexo.Child.from_age(min(11.0, age + 0.5))
    assert older.height >= child.height and older.mass >= child.mass
    total = child.hat.mass + 2 * (child.thigh.mass + child.shank.mass)
    assert total == pytest.approx(child.mass, rel=1e-12)  # Winter's fractions sum to 1
    assert child.leg_length == pytest.approx(0.530 * child.height, rel=1e-12)


def test_measured_dimensions_override_estimates():
    child = pedexo.Child(height=1.30, mass=29.0, thigh_length=0.33, hip_width=0.21)
    assert child.thigh.length == 0.33 and child.hip_width == 0.21
    assert child.shank_length == pytest.approx(0.285 * 1.30)
    assert child.thigh.com == pytest.approx(0.433 * 0.33)
    assert set(child.measured) == {"thigh_length", "hip_width"}
    assert not child.from_census


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"height": 1.3, "mass": -3.0}, "mass"),
        ({"height": 0.3, "mass": 30.0}, "height"),
        ({"height": 1.3, "mass": 30.0, "age": 3}, "age"),
        ({"height": 1.3, "mass": 30.0, "thigh_length": 0.05}, "child's thigh length"),
        ({"height": 1.3, "mass": 30.0, "hip_width": 0.5}, "child's hip width"),
        ({"height": 1.3, "mass": float("nan")}, "mass"),
    ],
)
def test_bad_children_raise_out_of_range(kwargs, name):
    with pytest.raises(pedexo.OutOfRangeError) as info:
        pedexo.Child(**kwargs)
    assert info.value.name == name
    assert name in str(info.value) and "allowed range" in str(info.value)


@pytest.mark.parametrize("age", [3, 5.99, 11.5, 40])
def test_from_age_outside_target_population(age):
    with pytest.raises(pedexo.OutOfRangeError, match=r"age = .* \[6, 11\] yr"):
        pedexo.Child.from_age(age)


@pytest.mark.parametrize("value", ["abc", None, True])
def test_non_numbers_raise_invalid_input(value):
    with pytest.raises(pedexo.InvalidInputError, match="age"):
        pedexo.Child.from_age(value)


@pytest.mark.parametrize("value", [float("nan"), float("inf")])
def test_a_number_that_is_not_finite_is_out_of_the_age_range(value):
    with pytest.raises(pedexo.OutOfRangeError, match=r"age = (nan|inf) yr .* \[6, 11\] yr"):
        pedexo.Child.from_age(value)
    with pytest.raises(pedexo.OutOfRangeError, match=r"\[6, 11\] yr"):
        pedexo.Child(height=1.3, mass=30.0, age=value)
