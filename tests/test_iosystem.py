"""The ESC loop as a python-control NonlinearIOSystem reproduces simulate_esc."""

from __future__ import annotations

import numpy as np

from turbine_sym import ESCSettings, simulate_esc
from turbine_sym.simulation.iosystem import esc_iosystem


def test_input_output_response_reproduces_the_cvodes_run(model, K_star):
    """Both integrate the same loop, CVODES at 1e-8 and LSODA at 1e-8 through
    python-control: measured 2.2e-7 K* apart over 4000 s on P_r with a tenfold kappa (so
    the gain moves 0.3 K*); tolerance 1e-5 K*, far below that movement."""
    settings = ESCSettings(horizon=2000.0, t_on=500.0, output_step=5.0, kappa=4e5)
    reference = simulate_esc(model, settings, K_star=K_star)
    loop = esc_iosystem(model, settings, K_star=K_star)
    assert loop.system.ninputs == 1 and loop.system.input_labels == ["V"]
    assert loop.system.output_labels == ["K", "J", "P_r", "P_g"]
    response = loop.response(reference.t)
    k_tilde = response.states[list(loop.system.state_labels).index("K_tilde")]
    assert abs(reference.K_final_over_Kstar - 0.7) > 0.05  # the gain did move
    assert np.max(np.abs(k_tilde - reference.K_tilde)) / K_star < 1e-5
    np.testing.assert_allclose(response.outputs[3], reference.P_g, rtol=1e-5)
