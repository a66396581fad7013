import numpy as np
import pytest

from marine_formation.trajectories import (Circle, FigureEight, Mission, PaperPath, StraightLine,
                                           formation_offsets, make_path)

PATHS = [PaperPath(), StraightLine(speed=2.0, course=0.7, start=(5.0, -3.0)), Circle(radius=300.0, speed=1.5),
         Circle(radius=200.0, clockwise=False), FigureEight(size=400.0, speed=1.2)]


def central_difference(f, t, h):
    return (f(t + h) - f(t - h)) / (2 * h)


@pytest.mark.parametrize("path", PATHS, ids=lambda p: type(p).__name__)
def test_analytic_derivatives_match_finite_differences(path):
    t = np.linspace(1.0, 3000.0, 301)
    h = 1e-3
    ref = path.leader(t)
    assert np.allclose(central_difference(lambda s: path.leader(s).eta, t, h), ref.eta_dot, rtol=1e-5, atol=1e-7)
    assert np.allclose(central_difference(lambda s: path.leader(s).eta_dot, t, h), ref.eta_ddot, rtol=1e-5, atol=1e-9)


@pytest.mark.parametrize("path", PATHS, ids=lambda p: type(p).__name__)
def test_heading_is_the_tangent_and_continuous(path):
    t = np.linspace(0.0, 4000.0, 40001)
    ref = path.leader(t)
    tangent = np.arctan2(ref.eta_dot[:, 1], ref.eta_dot[:, 0])
    assert np.allclose(np.angle(np.exp(1j * (ref.eta[:, 2] - tangent))), 0.0, atol=1e-12)
    assert np.abs(np.diff(ref.eta[:, 2])).max() < 0.05


def test_paper_path_values():
    ref = PaperPath().leader(np.array([0.0, 600 * np.pi]))
    assert np.allclose(ref.eta[0], [0, 0, np.arctan(1000 / 600)])
    curvature_sign = np.sign(PaperPath().leader(np.array([600 * np.pi - 50, 600 * np.pi + 50])).eta_dot[:, 2])
    assert curvature_sign[0] != curvature_sign[1]


@pytest.mark.parametrize("path", PATHS, ids=lambda p: type(p).__name__)
def test_slot_derivatives_include_the_rotating_offset(path):
    mission = Mission(path, formation_offsets("wedge", 5, 80.0))
    t = np.linspace(10.0, 2000.0, 50)
    h = 1e-3
    ref = mission.reference(t)
    assert ref.eta.shape == (50, 5, 3)
    assert np.allclose(central_difference(lambda s: mission.reference(s).eta, t, h), ref.eta_dot, rtol=1e-5, atol=1e-6)
    assert np.allclose(central_difference(lambda s: mission.reference(s).eta_dot, t, h), ref.eta_ddot,
                       rtol=1e-5, atol=1e-8)
    # each slot keeps its offset from the leader, in the leader's frame
    lead = path.leader(t)
    d = ref.eta[..., :2] - lead.eta[:, None, :2]
    assert np.allclose(np.linalg.norm(d, axis=-1), np.linalg.norm(mission.offsets[:, :2], axis=-1))


def test_paper_formation_offsets_are_line_abreast():
    assert np.array_equal(formation_offsets("line_abreast", 3, 100.0), [[0, 0, 0], [0, -100, 0], [0, 100, 0]])


@pytest.mark.parametrize("shape, n", [("line_abreast", 7), ("column", 4), ("wedge", 5), ("diamond", 4),
                                      ("circle", 6)])
def test_formation_shapes_have_distinct_slots(shape, n):
    l = formation_offsets(shape, n, 50.0)
    assert l.shape == (n, 3)
    d = np.linalg.norm(l[:, None, :2] - l[None, :, :2], axis=-1) + np.eye(n) * 1e9
    assert d.min() >= 49.9


@pytest.mark.parametrize("call, message", [
    (lambda: formation_offsets("blob", 3), "unknown formation shape 'blob'"),
    (lambda: formation_offsets("diamond", 3), "diamond"),
    (lambda: Mission.make(formation=np.zeros((2, 3)), n_vessels=3), r"\(3, 3\)"),
    (lambda: make_path("spiral"), "path must be one of .* got 'spiral'"),
    (lambda: Circle(radius=-1), "radius"),
    (lambda: PaperPath(speed=0), "speed"),
])
def test_bad_geometry_is_rejected(call, message):
    with pytest.raises(ValueError, match=message):
        call()


def test_named_paths_are_froude_scaled_for_model_ships():
    lam = 70.0
    full, model = make_path("paper"), make_path("paper", 1 / lam)
    t = np.linspace(0.0, 3000.0, 7)
    # the model path at the scaled time is the full path shrunk by 1/lam; speeds shrink by 1/sqrt(lam)
    assert np.allclose(model.leader(t / np.sqrt(lam)).eta[:, :2], full.leader(t).eta[:, :2] / lam)
    assert np.allclose(model.leader(t / np.sqrt(lam)).eta[:, 2], full.leader(t).eta[:, 2])
    assert model.speed == pytest.approx(1 / np.sqrt(lam))
    assert make_path(Circle(radius=3.0), 1 / lam).radius == 3.0  # an instance is used as given
