"""Every study of scripts/studies/ runs with ``quick=True`` and computes what its page states.

The model is scikit-fem's tests/test_examples.py: the code behind the documentation cannot rot,
because a test runs it and asserts on the numbers it returns (here the results object, not the
page). Quick runs are short slews and coarse grids, so the assertions are the page's qualitative
claims (orderings, stability verdicts, bars), not its digits; the digits are checked by each
study's ``--check`` against docs/ (tests/chain/test_chain_mjcf.py runs the chain's).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
from threadpoolctl import threadpool_limits

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "scripts"))

from studies import _common, chain, design, experiment, kane_spinup, saturation, simulation  # noqa: E402,E501
from studies import chain_spin, validation  # noqa: E402


def _quick(study, tmp_path):
    """``study.run(quick=True)`` on one BLAS thread (small LAPACK problems: threads only cost
    on a loaded machine), then ``write`` into ``tmp_path``; the published page must not move."""
    pages = {p: p.read_text() for p in _common.DOCS.glob("*.md")}
    readme = (ROOT / "README.md").read_text()
    with threadpool_limits(1):
        r = study.run(quick=True, fig_dir=tmp_path / "figures")
    written = study.write(r, tmp_path)
    assert all(Path(p).exists() for p in written)
    assert {p: p.read_text() for p in pages} == pages and (ROOT / "README.md").read_text() == readme
    return r, written


def _blocks_filled(page: Path, blocks: dict[str, str]):
    text = page.read_text()
    for name, body in blocks.items():
        assert f"<!-- BEGIN {name} -->\n{body}\n<!-- END {name} -->" in text, name


@pytest.mark.slow
def test_simulation_study_orders_the_controllers_as_the_page_states(tmp_path):
    r, written = _quick(simulation, tmp_path)
    assert r.quick and r.figure.stat().st_size > 0
    for model in ("fe", "mujoco"):
        red = r.reductions[model]
        assert red["composite"] > red["A"] > red["L"], (model, red)  # composite best, A over L
    assert r.hub_model_difference < 0.05  # the page's 5 % bar, MuJoCo vs FE hub only
    for (case, model), res in r.cases.items():
        assert res.stable == (case != "L_3patch"), (case, model)  # L on three patches unstable
        if res.stable:
            assert np.isfinite(res.metrics.tip_rms_after_slew_m)
    d = r.decay_1
    assert d["composite"] < d["A"] < d["hub"] < 0 and d["L"] < d["hub_ltype"] < 0
    assert r.eigen[("three patches (defaults)", "L")][1] > 0  # positive real parts: unstable
    assert r.taus[(None, "hub")] > 10 * r.taus[(None, "composite")]
    assert r.convergence is None and r.bench is None
    _blocks_filled(written[0], simulation.blocks(r))


@pytest.mark.slow
def test_experiment_study_finds_what_the_page_states(tmp_path):
    r, written = _quick(experiment, tmp_path)
    assert len(r.runs) == 12 and all(np.isfinite(x.metrics.tip_peak_m) for x in r.runs.values())
    assert r.runs[("hub", 1.0, "experiment")].stable and r.runs[("hub", 1.0, "ideal")].stable
    hub = r.recon["hub"]
    assert 0 < hub["zones_max"] < hub["total_max"] < 0.03 * r.cfg.beam.length_m  # under 3 %
    # The sampled composite loop: unstable on the undamped link, stable with the identified
    # structural damping; the hub PD sampled at the loop rate unstable on the hub alone.
    assert r.chain_rows[-1][1].spectral_radius > 1 and r.damped.stable
    assert r.hub["hub alone"][1] > 1
    assert all(v > 1 for v in r.scale_rows["composite"])
    assert r.stable_rows["composite"][0] == 0  # no stable gain without damping
    assert all(p.stat().st_size > 0 for p in r.figures)
    _blocks_filled(written[0], experiment.blocks(r))


@pytest.mark.slow
def test_design_study_finds_what_the_page_states(tmp_path):
    r, written = _quick(design, tmp_path)
    dm = r.dm
    assert dm.positions_m.size == 10 and dm.k_L.size == 21
    assert r.strict.feasible.sum() <= dm.feasible.sum()
    assert not dm.pure_A_unstable.any()  # Finding 2: A-type alone never destabilises
    assert r.any_rise.mean() > 0.9  # Finding 1: nonzero gains raise some mode's frequency
    # Table 4.2's layout is stable but chatters beyond the tolerance; the search's design is stable.
    assert r.table_4_2.stable and not r.table_4_2.chatter_free and r.joint.stable
    assert r.entry["evaluations"] > 0
    assert r.growing.full_grows  # the full check catches what the reduced model misses
    assert len(r.table_4_3) == 9 and all(np.isfinite(row["converged"]["a1"])
                                         for row in r.table_4_3)
    assert all(p.stat().st_size > 0 for p in [*r.map_figures, *r.thesis_figures, r.fig_3_9,
                                              r.joint_figure])
    _blocks_filled(written[0], design.blocks(r))


@pytest.mark.slow
def test_chain_study_shows_the_tuning_and_the_step_limit(tmp_path):
    r, written = _quick(chain, tmp_path)
    fe_w = r.fe_omega
    for n in (10, 20):
        err = {t: np.abs(r.chain_omega[("midpoints", n, t)][:3] / fe_w[:3] - 1) for t in (0, 1)}
        assert err[True].max() < err[False].max()  # tuning brings modes 1-3 closer to FE
    rel = {k: v.rms_rel for k, v in r.release.items()}
    assert rel["tuned"] < rel["untuned"] < 0.05
    rows = {(run_, integ, h): worst for run_, integ, h, worst, _, _ in r.integrator_rows}
    free = "undamped, free hub"
    assert 1e-3 < 2 / r.omega_max < 1.2e-3  # the default step is inside the explicit limit
    assert rows[(free, "implicitfast", 1e-3)] < 10 * r.energy_bound  # bounded, no drift
    assert rows[(free, "implicitfast", 1.2e-3)] is None  # past the limit: unstable
    assert r.release_figure.stat().st_size > 0
    _blocks_filled(written[0], chain.blocks(r))
    _blocks_filled(written[1], {"chain-table": chain.blocks(r)["chain-table"]})


def test_kane_spinup_table_is_the_preset_and_spins_up_to_ws(tmp_path):
    r, written = _quick(kane_spinup, tmp_path)
    assert written[0].read_text() == kane_spinup.PRESET.read_text()  # the preset is current
    rate = np.gradient(r.theta_rad, r.t_s)
    assert rate[0] == pytest.approx(0, abs=1e-6)  # starts at rest (one-sided difference)
    assert np.allclose(rate[r.t_s > r.ts_s + 1], r.ws_rad_s)
    assert np.all(np.diff(rate) >= -1e-9)  # the hub only speeds up


def test_quick_never_writes_over_the_published_docs(capsys):
    with pytest.raises(SystemExit) as e:
        kane_spinup.main(["--quick", "--out", str(_common.DOCS)])
    assert e.value.code == 2 and "never writes over the published docs" in capsys.readouterr().err


@pytest.mark.slow
def test_saturation_study_shows_the_dissipative_bound_and_the_refinement(tmp_path):
    r, written = _quick(saturation, tmp_path)
    _blocks_filled(written[0], saturation.blocks(r))
    diss = [row for row in r.rows + r.fe_modes if row.law == "dissipative"]
    assert diss and all(row.max_power_w <= 1e-9 for row in diss)  # never puts energy in
    ref = [x for x in r.refinement if x.diff_ref == 0.0]
    assert len(ref) == 1 and ref[0].model == "mujoco"  # the finest MuJoCo run is the reference
    assert all(np.isfinite(x.diff_ref) for x in r.refinement)
    # the strategy study: every law on both models at every point, and its map
    assert {(p.model, p.law) for p in r.strategy} == {
        (m, law) for m in ("mujoco", "fe") for law in saturation.STRATEGY_LAWS}
    assert written[1].exists() and written[1].suffix == ".png"
    # MuJoCo's dissipative law, exact for the step, never shows the Nyquist-rate relay cycle,
    # and the dissipative law is stable at every point of the map on both models (a point
    # still at the limit at the end is decaying there, not held)
    assert not any(p.unresolved for p in r.strategy
                   if p.model == "mujoco" and p.law == "dissipative")
    assert all(p.verdict in ("stable", "decaying") for p in r.strategy if p.law == "dissipative")
    # the mechanism: on the 1 s slew both models' clipped patch 1 moves slowly (mode 1), and
    # takes energy out over the clipped steps (clipped at the step's start, MuJoCo's cycled at
    # its step's Nyquist frequency, putting energy in)
    for m in (next(m for m in r.mechanism if m.model == k) for k in ("mujoco", "fe")):
        assert m.clipped[0] > 0 and m.freq_hz[0] < 10.0
        assert -m.work_out_j > 10.0 * m.work_in_j


@pytest.mark.slow
def test_control_study_quick_finds_what_its_page_states():
    """scripts/control_study.py --quick (issue 14): on the damped link every law, LQR and LQG
    included, is stable on both models; LQR's first design point has the composite law's peak
    voltage on the FE run (within 2 %); the 100 Hz loop has no gain margin on the undamped link
    and a gain margin above 1 on the experiment's damped one."""
    import control_study

    with threadpool_limits(1):
        st = control_study.run(quick=True)
        rows, _, _ = control_study.margin_study(quick=True)
    damped = list(control_study.LINKS)[1]
    for case in control_study.CASES:
        for model in ("fe", "mujoco"):
            assert st.runs[(damped, case, model)].stable, (case, model)
    peak = {c: max(st.runs[(damped, c, "fe")].metrics.max_voltage_v) for c in ("composite", "lqr")}
    assert peak["lqr"] == pytest.approx(peak["composite"], rel=0.02)
    for (link, zeta, ctl), m in rows.items():
        if zeta == 0:
            assert m.gain_margin == 0, (link, ctl)
        else:
            assert m.gain_margin is None or m.gain_margin > 1.0, (link, ctl)


@pytest.mark.slow
def test_validation_study_finds_what_its_page_states(tmp_path):
    """scripts/studies/validation.py --quick (issue 11): the Kane peak on both models within 2 %
    of the published -0.574 m near 6.8 s and of each other; FE within 0.2 % of the published
    spinning frequencies; the chain within 0.5 % of FE at every gamma = 1..10; the figures
    written."""
    r, written = _quick(validation, tmp_path)
    m = {k: validation.spinup_metrics(v) for k, v in r.runs.items()}
    for x in m.values():
        assert x["peak_m"] == pytest.approx(validation.PEAK_M, rel=0.02)
        assert x["t_peak_s"] == pytest.approx(validation.PEAK_T_S, abs=0.2)
    assert m["fe"]["peak_m"] == pytest.approx(m["mujoco"]["peak_m"], rel=0.02)
    assert np.abs(r.table.fe_error_percent).max() < 0.2
    assert np.abs(r.table.chain_vs_fe_percent).max() < 0.5
    assert r.fine is None and all(p.stat().st_size > 0 for p in r.figures)
    _blocks_filled(written[0], validation.blocks(r))


@pytest.mark.slow
def test_chain_spin_study_finds_what_its_page_states(tmp_path):
    """scripts/studies/chain_spin.py --quick (docs/validation.md, the chain's error budget): with
    the root hinge at the clamp the tuned chain misses 0.5 % at gamma = 10 and point masses do not
    mend the bar chain; the root hinge at its stretch's centre errs the other way; where
    root_hinge puts it (between the two) mode 1's spin stiffening is FE's and modes 1-2 are
    within 0.5 % at every gamma."""
    r, written = _quick(chain_spin, tmp_path)
    v = {x.label: x for x in r.variants}
    assert r.quick and {x.bodies for x in r.variants} == {20}
    before, now = v["tuned, root hinge at the clamp (before)"], v[
        "tuned, root hinge by root_hinge (now)"]
    assert before.error_percent[-1, 0] < -0.5 and before.slope_error_percent < -1.0
    assert v["bar chain, root at the clamp, Izz x 0 (point masses)"].error_percent[-1, 0] < -0.5
    assert v["tuned, root hinge at x_1/4"].error_percent[-1, 0] > 0.5
    assert 0.0 < now.root_frac < 0.25 and abs(now.slope_error_percent) < 1e-4
    assert np.abs(now.error_percent).max() < 0.5
    _blocks_filled(written[0], chain_spin.blocks(r))
