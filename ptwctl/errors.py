"""The one exception family of ptwctl.

Every message names the offending field or condition and what would fix it,
so that the command line can print it as a single line and exit with status 2.
"""

__all__ = ["PtwctlError", "ParameterError", "TrimError", "SimulationError", "DesignError"]


class PtwctlError(Exception):
    """Base class of every error that ptwctl raises on purpose."""


class ParameterError(PtwctlError, ValueError):
    """A vehicle parameter set or a user input is invalid.

    The message names the key path, the value, the rule it breaks and the fix.
    """


class TrimError(PtwctlError):
    """No equilibrium was found; the message gives the residual and the nearest point."""


class SimulationError(PtwctlError):
    """A simulation could not be set up (a diverging run is a result, not this error)."""


class DesignError(PtwctlError):
    """A controller could not be designed for the given plant and weights."""
