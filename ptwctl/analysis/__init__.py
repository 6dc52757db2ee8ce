"""Modal and frequency analysis of the linearised plant, and their figures."""

from .frequency import FrequencyResponse, Margins, frequency_response, stability_margins
from .modes import ModalSweep, critical_speeds, eigen_sweep, name_mode, track_modes
from .plots import plot_bode, plot_eigenvalues, plot_mode_shape, plot_root_locus

__all__ = [
    "ModalSweep", "eigen_sweep", "track_modes", "name_mode", "critical_speeds",
    "FrequencyResponse", "Margins", "frequency_response", "stability_margins",
    "plot_eigenvalues", "plot_root_locus", "plot_bode", "plot_mode_shape",
]
