"""docs/extending.md as written: its Python blocks run in order (as one file, so numba caches the new stage), then
each addition plays an episode and a benchmark cell."""

import json
import os
import pickle
import re
import subprocess
import sys
import types
import warnings
from pathlib import Path

import pytest

PAGE = Path(__file__).resolve().parents[1] / "docs" / "extending.md"


# The page compiles the closed loop for its own controller: in a process of its own, with a kernel cache of its own
# (kept between runs), so that the package's cache holds no entry keyed by the page's types
CACHE = Path(__file__).resolve().parents[1] / "build" / "extending-numba-cache"
CHECKS = """
import json, sys
import numpy as np
from marine_formation.control import CONTROLLERS
from marine_formation.params import VESSEL_MODELS
from marine_formation.scenarios import SUITE
heavy, light = VESSEL_MODELS["heavy_clipper"](), VESSEL_MODELS["northern_clipper"]()
print(json.dumps({
    "controller": "slot_pd" in CONTROLLERS, "episode_ended": "formation_rms_settled" in infos["vessel_0"],
    "slot_pd_rms": infos["vessel_0"]["formation_rms_settled"], "scenario": "gusty_dgps" in SUITE,
    "heavier": bool(np.allclose(heavy.M, 1.3 * light.M)),
    "observation": [int(obs.shape[0]), int(wrapped.env.observation_space.shape[0])],
    "contains": bool(wrapped.observation_space.contains(obs)),
    "records": sorted([r["scenario"], r["controller"], r["seed"], bool(np.isfinite(r["formation_rms"]))]
                      for r in records)}))
"""


def test_the_extending_page_runs_and_each_addition_plays(tmp_path):
    blocks = re.findall(r"```python\n(.*?)```", PAGE.read_text(), re.S)
    assert len(blocks) == 6
    script = tmp_path / "extending_page.py"
    script.write_text("\n".join(blocks) + CHECKS)
    env = {**os.environ, "NUMBA_CACHE_DIR": str(CACHE)}
    out = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, env=env, timeout=600)
    assert out.returncode == 0, out.stderr[-2000:]
    got = json.loads(out.stdout.strip().splitlines()[-1])
    assert got["controller"] and got["episode_ended"] and got["slot_pd_rms"] < 20.0  # it holds the formation
    assert got["scenario"] and got["heavier"] and got["contains"]
    assert got["observation"][0] == got["observation"][1] + 1
    assert got["records"] == [["gusty_dgps", c, s, True] for c in ("eso_dsc_robust", "slot_pd") for s in (10_000, 10_001)]


def test_a_cache_index_naming_a_type_no_process_can_import_is_read_as_empty(tmp_path):
    """What the page's controller leaves in a shared cache: an index whose keys name a module other processes
    cannot import. The package's loader reads such an index as empty (and warns) rather than failing every
    kernel."""
    import numba
    from numba.core import caching

    import marine_formation  # noqa: F401  (installs the tolerant loader)

    module = types.ModuleType("vanished_user_module")
    sys.modules["vanished_user_module"] = module
    exec("class Params(tuple):\n    pass", module.__dict__)
    module.Params.__module__ = "vanished_user_module"
    index = tmp_path / "marine_formation" / "closed_loop.run_envs-1.py311.nbi"
    index.parent.mkdir()
    with open(index, "wb") as f:
        pickle.dump(numba.__version__, f)
        f.write(pickle.dumps(("stamp", {module.Params(): "entry"})))
    del sys.modules["vanished_user_module"]
    fake = types.SimpleNamespace(_index_path=str(index), _version=numba.__version__, _source_stamp="stamp")
    with pytest.warns(RuntimeWarning, match="cannot import"):
        assert caching.IndexDataCacheFile._load_index(fake) == {}
    elsewhere = types.SimpleNamespace(_index_path=str(tmp_path / "other.nbi"), _version=numba.__version__,
                                      _source_stamp="stamp")
    (tmp_path / "other.nbi").write_bytes(index.read_bytes())
    with warnings.catch_warnings(), pytest.raises(ModuleNotFoundError):  # another package's index: numba's rule
        caching.IndexDataCacheFile._load_index(elsewhere)
