import numpy as np
import pytest

from marine_formation.params import VesselModel, cybership2, fss_supply_vessel, get_vessel_model, northern_clipper


def test_fss_bis_scaling_matches_the_published_formula():
    m, L, g = 6.0e6, 76.2, 9.81
    model = fss_supply_vessel()
    # M = m Ti Mbis Ti: the yaw entry carries L^2, the sway-yaw coupling L.
    assert model.M[2, 2] == pytest.approx(m * 0.1278 * L**2)
    assert model.M[1, 2] == pytest.approx(m * -0.0744 * L)
    assert model.D_linear[2, 1] == pytest.approx(m * np.sqrt(g / L) * -0.0041 * L)
    assert model.D_linear[1, 2] != model.D_linear[2, 1]  # D is not symmetric in this model


def test_cybership_inertia_is_rigid_body_plus_added_mass():
    M = cybership2().M
    assert M[0, 0] == pytest.approx(23.8 + 2.0)
    assert M[1, 1] == pytest.approx(23.8 + 10.0)
    assert M[1, 2] == pytest.approx(23.8 * 0.046)
    assert M[2, 2] == pytest.approx(1.76 + 1.0)


def test_northern_clipper_time_constants_match_the_design_brief():
    model = northern_clipper()
    tc = model.M.diagonal() / model.D_linear.diagonal()
    assert tc == pytest.approx([106, 30, 9], rel=0.05)


def test_every_preset_carries_limits_and_source(model):
    assert model.source and np.all(model.tau_max > 0) and np.all(model.disturbance_scale > 0)
    assert np.allclose(model.M @ model.M_inv, np.eye(3))
    with pytest.raises(ValueError):
        model.M[0, 0] = 1.0  # read-only


@pytest.mark.parametrize(
    "change, message",
    [
        ({"M": np.eye(2)}, "shape"),
        ({"M": [[1, 0, 0], [0, 1, 0.5], [0, 0, 1]]}, "symmetric"),
        ({"M": np.diag([1.0, -1.0, 1.0])}, "positive definite"),
        ({"M": np.diag([1.0, np.nan, 1.0])}, "finite"),
        ({"D_linear": np.zeros((3, 2))}, "shape"),
        ({"tau_max": [1.0, 0.0, 1.0]}, "tau_max"),
        ({"length": -1.0}, "length"),
    ],
)
def test_invalid_models_are_rejected_with_the_reason(change, message):
    with pytest.raises(ValueError, match=message):
        northern_clipper().replace(**change)


def test_user_defined_model_and_lookup():
    custom = VesselModel(name="box", source="test", length=10, beam=3, M=np.diag([1e4, 2e4, 3e5]),
                         D_linear=np.diag([1e2, 2e2, 3e3]), tau_max=[1e3, 1e3, 1e4], disturbance_scale=[1e2] * 3)
    assert get_vessel_model(custom) is custom
    assert get_vessel_model("cybership2").name == "cybership2"
    with pytest.raises(ValueError, match="unknown vessel model 'nope'"):
        get_vessel_model("nope")
