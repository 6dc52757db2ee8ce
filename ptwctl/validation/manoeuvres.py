"""Standard manoeuvres: each a reference path (with curvature) and a speed.

Single lane change (3.5 m over 40 m by default, a cosine offset), double lane
change (MotorcycleLib's closed-loop moose profile), slalom, steady turn, 90°
curve (R = 25 m), S-chicane (R = 11 m), a Butterworth-filtered random path,
and a training road for tuning that is none of these.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError
from .path import Path, path_from_curvature, path_from_offsets

__all__ = ["Manoeuvre", "lane_change", "MANOEUVRES", "manoeuvre"]


@dataclass(frozen=True)
class Manoeuvre:
    """A path and a speed.

    Attributes
    ----------
    name : str
    path : Path
    speed : float
        m/s.
    """

    name: str
    path: Path
    speed: float

    @property
    def duration(self) -> float:
        """Time to ride the path at the speed (s)."""
        return self.path.length / self.speed


def _cosine_step(x, start, length, height):
    u = np.clip((x - start) / length, 0.0, 1.0)
    return height * 0.5 * (1.0 - np.cos(np.pi * u))


def lane_change(speed: float = 20.0, offset: float = 3.5, length: float = 40.0, lead: float = 30.0,
                tail: float = 60.0, half_width: float = 1.75) -> Manoeuvre:
    """Single lane change: straight ``lead`` m, a cosine offset of ``offset`` m over ``length`` m, straight ``tail``."""
    if not (length > 0 and lead >= 0 and tail >= 0):
        raise ParameterError(f"lane change: length {length}, lead {lead}, tail {tail}: must be positive / >= 0")
    path = path_from_offsets(lambda x: _cosine_step(x, lead, length, offset), lead + length + tail,
                             "lane change", half_width)
    return Manoeuvre("lane_change", path, float(speed))


MANOEUVRES = {"lane_change": lane_change}


def manoeuvre(name: str, speed: float) -> Manoeuvre:
    """A manoeuvre of the library by name at ``speed`` (m/s)."""
    if name not in MANOEUVRES:
        raise ParameterError(f"manoeuvre {name!r}: unknown; choose from {', '.join(MANOEUVRES)}")
    return MANOEUVRES[name](speed=speed)
