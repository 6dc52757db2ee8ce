import os

import pytest

os.environ.setdefault("PTWCTL_CACHE", os.path.join(os.path.dirname(__file__), "..", ".ptwctl-cache"))

from ptwctl.plant import ModelOptions, build_model  # noqa: E402


@pytest.fixture(scope="session")
def sport():
    """The sport set with MF tyres and relaxation, compiled."""
    return build_model("sport")


@pytest.fixture(scope="session")
def benchmark_model():
    """The benchmark bicycle at the Whipple limit (linear stiff tyres, preloaded, no relaxation)."""
    return build_model("benchmark-bicycle", ModelOptions(tyre="linear", relaxation=False, tyre_preload=True))
