"""Policy files from others never run code unless the user trusts them (SB3 zips, export: programs), and
export: programs stay inside their folder."""

import base64
import json
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "baselines"))

import train  # noqa: E402

from marine_formation.benchmark import BenchmarkConfig  # noqa: E402
from marine_formation.policies import TRUST_FLAG, load_sb3 as _load_sb3, resolve  # noqa: E402
from marine_formation.zoo import POLICY_ROOT  # noqa: E402

SHIPPED = sorted(POLICY_ROOT.glob("*/best_model.zip"))


class _Payload:
    """Unpickling this creates ``path``: the harmless stand-in for code run by a policy file."""

    def __init__(self, path):
        self.path = str(path)

    def __reduce__(self):
        return (open, (self.path, "w"))


def _with_payload(model_zip: Path, out: Path, marker: Path) -> Path:
    import cloudpickle

    with zipfile.ZipFile(model_zip) as z:
        entries = {name: z.read(name) for name in z.namelist()}
    data = json.loads(entries["data"])
    blob = base64.b64encode(cloudpickle.dumps(_Payload(marker))).decode()
    data["ep_info_buffer"] = {":type:": "<class 'collections.deque'>", ":serialized:": blob}
    data["observation_space"][":serialized:"] = blob
    entries["data"] = json.dumps(data).encode()
    with zipfile.ZipFile(out, "w") as z:
        for name, body in entries.items():
            z.writestr(name, body)
    return out


@pytest.fixture(scope="module")
def tiny_model(tmp_path_factory):
    out = tmp_path_factory.mktemp("tiny")
    train.train(train.parse(["--mode", "force", "--timesteps", "0", "--episode-seconds", "10", "--eval-seeds", "1",
                             "--fleets", "1", "--out", str(out), "--quiet"]))
    return out / "model.zip"


def test_a_payload_in_an_sb3_zip_does_not_run_unless_trusted(tiny_model, tmp_path):
    marker = tmp_path / "ran"
    evil = _with_payload(tiny_model, tmp_path / "evil.zip", marker)
    model = _load_sb3(evil)
    assert not marker.exists()
    obs = np.zeros((2, model.observation_space.shape[0]), dtype=np.float32)
    assert model.predict(obs, deterministic=True)[0].shape == (2, 3)
    BenchmarkConfig(("nominal",), (f"sb3:{evil}",), seeds=1, seconds=5.0)  # the benchmark's path too
    assert not marker.exists()
    with pytest.raises(ValueError):  # SB3's own load unpickles it (then fails on the space): the payload is real
        _load_sb3(evil, trust=True)
    assert marker.exists()


@pytest.mark.parametrize("path", SHIPPED, ids=[p.parent.name for p in SHIPPED])
def test_the_safe_load_acts_as_sb3s_own_load(path):
    safe, trusted = _load_sb3(path), _load_sb3(path, trust=True)
    assert type(safe) is type(trusted) and safe.observation_space == trusted.observation_space
    obs = np.random.default_rng(0).uniform(-1, 1, (16, safe.observation_space.shape[0])).astype(np.float32)
    assert np.array_equal(safe.predict(obs, deterministic=True)[0], trusted.predict(obs, deterministic=True)[0])


def test_custom_objects_in_policy_kwargs_need_trust(tiny_model, tmp_path):
    with zipfile.ZipFile(tiny_model) as z:
        entries = {name: z.read(name) for name in z.namelist()}
    data = json.loads(entries["data"])
    data["policy_kwargs"] = {":type:": "<class 'dict'>", ":serialized:": "AAAA"}
    entries["data"] = json.dumps(data).encode()
    with zipfile.ZipFile(tmp_path / "custom.zip", "w") as z:
        for name, body in entries.items():
            z.writestr(name, body)
    with pytest.raises(ValueError, match=TRUST_FLAG):
        _load_sb3(tmp_path / "custom.zip")


def _export_folder(tmp_path, program: str) -> Path:
    folder = tmp_path / "export"
    folder.mkdir()
    (folder / "policy.json").write_text(json.dumps({"env": {"action_mode": "force"}, "obs_dim": 15,
                                                     "agents": {f"vessel_{i}": program for i in range(3)}}))
    return folder


def test_export_programs_need_trust_and_stay_inside_their_folder(tmp_path):
    folder = _export_folder(tmp_path, "../../../../etc/hostname")
    with pytest.raises(ValueError, match=TRUST_FLAG):
        resolve(f"export:{folder}")
    with pytest.raises(ValueError, match="directly inside"):
        resolve(f"export:{folder}", trust=True)
