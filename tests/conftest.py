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
