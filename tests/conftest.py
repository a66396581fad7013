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


# The longest test files first (seconds in a cold CI run: notebook 67, benchmark 44, policies 33, reliability 31,
# ladder 28, compile 25, of ~355 in all): pytest-xdist's --dist loadfile hands each worker a file at a time in
# collection order, so starting with the longest keeps the two workers' loads even (longest-first scheduling).
SLOW_FIRST = ("test_notebook.py", "test_benchmark.py", "test_policies.py", "test_reliability.py", "test_ladder.py",
              "test_compile.py")


def pytest_collection_modifyitems(items):
    rank = {name: i for i, name in enumerate(SLOW_FIRST)}
    items.sort(key=lambda item: rank.get(item.path.name, len(SLOW_FIRST)))  # stable: the rest as collected
