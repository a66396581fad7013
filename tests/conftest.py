import numpy as np
import pytest

from marine_formation.params import cybership2, fss_supply_vessel, northern_clipper

MODELS = {"northern_clipper": northern_clipper, "fss_supply": fss_supply_vessel, "cybership2": cybership2}


@pytest.fixture(params=sorted(MODELS))
def model(request):
    return MODELS[request.param]()


@pytest.fixture
def rng():
    return np.random.default_rng(12345)


import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))  # test-only plugins (benchmark_plugin) import by module name
