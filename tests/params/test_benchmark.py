"""The Meijaard 2007 conversion and its exact round trip."""

import math

import pytest
from hypothesis import given, settings, strategies as st

from ptwctl.errors import ParameterError
from ptwctl.params import (MEIJAARD2007_TABLE1, from_meijaard2007, load_parameters, parse_parameters,
                           to_meijaard2007)


def test_shipped_file_is_the_conversion_of_table1():
    shipped = load_parameters("benchmark-bicycle")
    fresh = parse_parameters(from_meijaard2007(), origin="fresh")
    assert shipped.values == fresh.values


def test_round_trip_is_exact():
    assert to_meijaard2007(load_parameters("benchmark-bicycle")) == MEIJAARD2007_TABLE1


def test_axes_change_flips_heights_and_products():
    params = load_parameters("benchmark-bicycle")
    assert params["main_frame"]["com"] == (0.3, 0.9)
    assert params["main_frame"]["inertia"][3] == -2.4
    assert params["steering_assembly"]["inertia"][3] == 0.00756
    assert params["steering"]["axis_point"] == (1.1, 0.0)
    assert params["steering"]["caster"] == math.pi / 10


decimals = st.decimals(min_value="0.01", max_value="0.2", places=3).map(float)


@settings(max_examples=50, deadline=None)
@given(trail=decimals, wheelbase=st.decimals(min_value="0.8", max_value="1.5", places=3).map(float))
def test_round_trip_exact_for_other_geometry(trail, wheelbase):
    table = dict(MEIJAARD2007_TABLE1, c=trail, w=wheelbase, xH=wheelbase - 0.12)
    assert to_meijaard2007(parse_parameters(from_meijaard2007(table))) == table


def test_motorcycle_is_not_a_benchmark():
    with pytest.raises(ParameterError, match="Whipple benchmark has no such body"):
        to_meijaard2007(load_parameters("sport"))
