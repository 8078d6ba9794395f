"""Margins of the sampled experiment loop: the gain and delay margins sit on the stability
boundary of the discrete closed loop, and the undamped link has none."""

import pytest

from controllers import PztFeedback
from flexsim import config
from flexsim.analysis.margins import margins
from flexsim.analysis.sampled_stability import closed_loop
from flexsim.run.scenarios import experiment_config

N = 10   # the delay boundary is crossed above mode 6


@pytest.mark.slow
def test_margins_of_the_damped_experiment_loop_are_its_stability_boundary():
    cfg = experiment_config(config.load())
    m = margins(cfg, "composite", n_modes=N)
    law = PztFeedback.from_config(cfg, "composite")
    assert m.spectral_radius < 1 and 1 < m.gain_margin < 10
    for g, stable in ((0.99 * m.gain_margin, True), (1.01 * m.gain_margin, False)):
        assert closed_loop(cfg, g * law.k_L, g * law.k_A, N).stable is stable
    d0 = cfg.sensing.delay_s
    assert 0 < m.delay_margin_s < 0.1 and 0 < m.phase_margin_deg < 180
    for d, stable in ((0.99 * m.delay_margin_s, True), (1.01 * m.delay_margin_s, False)):
        assert closed_loop(cfg, law.k_L, law.k_A, N, delay_s=d0 + d).stable is stable


def test_the_undamped_link_has_no_margin():
    m = margins(config.load(), "A", n_modes=N)
    assert m.spectral_radius > 1 and m.gain_margin == 0.0 and m.delay_margin_s == 0.0
