"""Derived quantities against their sources."""

import pytest

from ptwctl.params import derived_quantities, load_parameters
from tests.tolerances import BENCHMARK_GEOMETRY_ATOL, PUBLISHED_GEOMETRY_ATOL, PUBLISHED_LOAD_ATOL


def test_benchmark_geometry_is_exact():
    derived = derived_quantities(load_parameters("benchmark-bicycle"))
    assert derived["trail"] == pytest.approx(0.08, abs=BENCHMARK_GEOMETRY_ATOL)
    assert derived["wheelbase"] == pytest.approx(1.02, abs=BENCHMARK_GEOMETRY_ATOL)
    assert derived["total_mass"] == pytest.approx(94.0, abs=BENCHMARK_GEOMETRY_ATOL)


# Published values: parameter_sets.md §1.5, §1.9 (SL2001) and §2.4, §2.5 (SEL04).
@pytest.mark.parametrize("name, key, published, tolerance", [
    ("sport", "wheelbase", 1.41, PUBLISHED_GEOMETRY_ATOL),
    ("sport", "trail", 0.0965, PUBLISHED_GEOMETRY_ATOL),
    ("sport", "normal_trail", 0.0881, PUBLISHED_GEOMETRY_ATOL),
    ("sport", "fork_offset", 0.026553, PUBLISHED_GEOMETRY_ATOL),
    ("sport", "total_mass", 250.65, 0.005),
    ("sport", "static_load_front", 1153.0, PUBLISHED_LOAD_ATOL),
    ("sport", "static_load_rear", 1305.0, PUBLISHED_LOAD_ATOL),
    ("sl2001", "wheelbase", 1.539, PUBLISHED_GEOMETRY_ATOL),
    ("sl2001", "trail", 0.1065, PUBLISHED_GEOMETRY_ATOL),
    ("sl2001", "normal_trail", 0.0924, PUBLISHED_GEOMETRY_ATOL),
    ("sl2001", "fork_offset", 0.0656, PUBLISHED_GEOMETRY_ATOL),
    ("sl2001", "total_mass", 310.3, 0.005),
    ("sl2001", "static_load_front", 1348.0, PUBLISHED_LOAD_ATOL),
    ("sl2001", "static_load_rear", 1696.0, PUBLISHED_LOAD_ATOL),
])
def test_motorcycles_match_their_sources(name, key, published, tolerance):
    assert derived_quantities(load_parameters(name))[key] == pytest.approx(published, abs=tolerance)


@pytest.mark.parametrize("name, x, z", [("sport", 0.661, 0.545), ("sl2001", 0.681, 0.611)])
def test_centre_of_mass(name, x, z):
    com = derived_quantities(load_parameters(name))["centre_of_mass"]
    assert com == pytest.approx([x, z], abs=5e-4)  # printed to 1 mm


def test_sport_rider_vehicle_mass_ratio():
    # Appl. Sci. 2020, 10(13), 4509: 0.25-0.35 for motorcycles (plant_anchors.md §3.1)
    ratio = derived_quantities(load_parameters("sport"))["rider_vehicle_mass_ratio"]
    assert 0.25 <= ratio <= 0.35


def test_static_loads_sum_to_weight():
    params = load_parameters("sport")
    derived = derived_quantities(params)
    weight = derived["total_mass"] * params["environment"]["gravity"]
    assert derived["static_load_front"] + derived["static_load_rear"] == pytest.approx(weight, rel=1e-12)
