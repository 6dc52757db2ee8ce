import numpy as np
import pytest

from ptwctl.plant import plant_family


@pytest.fixture(scope="session")
def family(sport):
    """Reduced plants of the sport set over 5-50 m/s (2.5 m/s grid)."""
    return plant_family(sport, np.arange(5.0, 50.1, 2.5))
