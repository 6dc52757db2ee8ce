"""Vehicle and rider parameter sets: TOML data with sources, loading, validation, derived values."""

from .benchmark import MEIJAARD2007_TABLE1, from_meijaard2007, to_meijaard2007
from .derived import RigidBody, combined, derived_quantities, design_bodies, steering_geometry
from .echo import echo_json, echo_toml
from .loader import builtin_sets, load_parameters, parse_parameters
from .parameter_set import ParameterSet
from .schema import LINEAR_TYRE_KEYS, MAGIC_FORMULA_KEYS, SCHEMA

__all__ = [
    "ParameterSet", "load_parameters", "parse_parameters", "builtin_sets",
    "derived_quantities", "design_bodies", "combined", "steering_geometry", "RigidBody",
    "MEIJAARD2007_TABLE1", "from_meijaard2007", "to_meijaard2007",
    "echo_toml", "echo_json", "SCHEMA", "MAGIC_FORMULA_KEYS", "LINEAR_TYRE_KEYS",
]
