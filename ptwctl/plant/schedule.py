"""A speed-scheduled family of reduced plants: a speed grid, interpolation, discretisation.

The reduced plant's states are physical (``"residualize"``), so its matrices
vary smoothly with speed and are interpolated entry by entry (linearly)
between neighbouring grid speeds.  Balanced coordinates are not comparable
across speeds and cannot be interpolated.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import control
import numpy as np

from ..errors import ParameterError
from .model import Model
from .linearize import system_name
from .reduce import reduced_plant

__all__ = ["PlantFamily", "plant_family"]


@dataclass
class PlantFamily:
    """Reduced plants on a speed grid.

    Attributes
    ----------
    speeds : ndarray, shape (K,)
        Grid speeds (m/s), increasing.
    plants : list of control.StateSpace
        The reduced plant at each grid speed (same signals).
    """

    speeds: np.ndarray
    plants: list
    _cache: dict = field(default_factory=dict, repr=False)

    @property
    def state_names(self) -> list[str]:
        """State labels (shared by every plant)."""
        return list(self.plants[0].state_labels)

    @property
    def input_names(self) -> list[str]:
        """Input labels."""
        return list(self.plants[0].input_labels)

    @property
    def output_names(self) -> list[str]:
        """Output labels."""
        return list(self.plants[0].output_labels)

    def at(self, speed: float) -> control.StateSpace:
        """The plant at ``speed``, linearly interpolated between the neighbouring grid plants."""
        if not self.speeds[0] <= speed <= self.speeds[-1]:
            raise ParameterError(f"speed {speed} m/s: outside the family's grid "
                                 f"[{self.speeds[0]:g}, {self.speeds[-1]:g}] m/s; widen the grid")
        k = int(np.clip(np.searchsorted(self.speeds, speed) - 1, 0, len(self.speeds) - 2))
        weight = (speed - self.speeds[k]) / (self.speeds[k + 1] - self.speeds[k])
        low, high = self.plants[k], self.plants[k + 1]
        matrices = [(1 - weight) * np.asarray(getattr(low, m)) + weight * np.asarray(getattr(high, m))
                    for m in ("A", "B", "C", "D")]
        system = control.ss(*matrices, states=self.state_names, inputs=self.input_names, outputs=self.output_names,
                            name=system_name("reduced", speed))
        system.speed = float(speed)
        return system

    def discrete(self, speed: float, sample_time: float) -> control.StateSpace:
        """The zero-order-hold discretisation of :meth:`at` with ``sample_time`` (s)."""
        if not sample_time > 0:
            raise ParameterError(f"sample_time = {sample_time!r}: must be a positive number of seconds")
        system = control.c2d(self.at(speed), sample_time, method="zoh")
        system.speed = float(speed)
        return system


def plant_family(model: Model, speeds, **options) -> PlantFamily:
    """Reduced plants of ``model`` at each of ``speeds`` (m/s, increasing).

    Parameters
    ----------
    model : Model
    speeds : array_like
        At least two increasing, positive speeds.
    **options
        Passed to :func:`ptwctl.plant.reduce.reduced_plant` (``method`` must be
        ``"residualize"`` or ``"none"`` for interpolation).
    """
    speeds = np.asarray(speeds, float)
    if speeds.size < 2 or np.any(np.diff(speeds) <= 0) or speeds[0] <= 0:
        raise ParameterError(f"speeds {speeds.tolist()}: give at least two increasing, positive speeds")
    if options.get("method", "residualize") == "balanced":
        raise ParameterError("method = 'balanced': balanced coordinates differ from speed to speed and cannot be "
                             "interpolated; use 'residualize'")
    return PlantFamily(speeds, [reduced_plant(model, float(v), **options) for v in speeds])
