"""The baseline scripts run end to end on tiny budgets, and say something true."""

import numpy as np

from baselines import evaluate_controllers


def test_controllers_are_ranked_by_physical_metrics_on_paired_episodes():
    res = evaluate_controllers.run(episodes=1, env_kwargs={"max_episode_steps": 1500}, verbose=False)
    eso, no_eso = res["eso_dsc"][0], res["dsc_no_eso"][0]
    assert eso["formation_rms_settled"] < no_eso["formation_rms_settled"]  # the observer's point
    assert eso["return"] > no_eso["return"]
    # the expert acting on the force-mode env and the residual env with a = 0 are one simulation
    zero = res["residual, a = 0"][0]
    assert abs(eso["return"] - zero["return"]) < 1e-6 * abs(eso["return"])
    assert abs(eso["formation_rms_settled"] - zero["formation_rms_settled"]) < 1e-6


def test_confidence_interval_of_a_known_sample():
    mean, half = evaluate_controllers.confidence_interval([1.0, 2.0, 3.0, 4.0, 5.0])
    # t(0.975, 4) = 2.7764; s = sqrt(2.5)
    assert mean == 3.0 and abs(half - 2.7764451 * np.sqrt(2.5) / np.sqrt(5)) < 1e-6
