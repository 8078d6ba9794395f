"""Slew simulations on both models: energy balance, step convergence, MuJoCo vs FE, saturation,
divergence handling, prescribed mode, CLI outputs, determinism. Short slews keep this fast; the
full default-slew numbers are in docs/simulation.md (scripts/studies/simulation.py)."""

import json

import numpy as np
import pytest

from controllers import PztFeedback, Signals
from flexsim import config
from flexsim.cli import main
from flexsim.run.simulate import simulate

SHORT = ["maneuver.rise_time_s=3.0", "sim.duration_s=6.0"]


def short_cfg(*extra, file=None):
    return config.load(file, SHORT + list(extra))


@pytest.fixture(scope="module")
def composite_runs():
    cfg = short_cfg()
    return {m: simulate(cfg, "composite", m) for m in ("mujoco", "fe")}


def _energy_residual(res):
    """|V(T) - V(0) - int V' dt| relative to int |V'| dt (trapezoidal on the samples)."""
    lhs = res.lyapunov_j[-1] - res.lyapunov_j[0]
    rhs = np.trapezoid(res.lyapunov_rate_w, res.t_s)
    return abs(lhs - rhs) / np.trapezoid(np.abs(res.lyapunov_rate_w), res.t_s)


def test_lyapunov_balance_fe(composite_runs):
    """FE: the Lyapunov function (2.36) changes by the integral of its rate, the sum of hub
    power, PZT power and the moving-reference term. The exponential step is exact for the
    linear part and second order for the rest, and the trapezoidal quadrature of the rate is
    O((omega h)^2) ~ 1e-6 for the first modes that carry the energy: we allow 1e-5."""
    assert _energy_residual(composite_runs["fe"]) < 1e-5


def test_lyapunov_balance_mujoco(composite_runs):
    """MuJoCo: the same balance with MuJoCo's own energies. implicitfast is not symplectic;
    its energy error per unit flow is O(h omega_1) ~ 1e-3 at most here; we allow 1e-4 since the
    slow first mode dominates (measured ~5e-6)."""
    assert _energy_residual(composite_runs["mujoco"]) < 1e-4


def test_pzt_feedback_dissipates(composite_runs):
    """With these gains the composite law takes energy out: the net PZT work is negative."""
    for res in composite_runs.values():
        assert np.trapezoid(res.pzt_power_w, res.t_s) < 0


@pytest.fixture(scope="module")
def halved_runs():
    cfg = short_cfg()
    return {m: simulate(cfg, "composite", m, timestep_s=cfg.sim.timestep_s / 2)
            for m in ("mujoco", "fe")}


@pytest.mark.parametrize("model", ["fe", "mujoco"])
def test_step_converged(model, composite_runs, halved_runs):
    """Halving the step changes the post-slew RMS tip deflection by < 1 % (the issue's bar)."""
    fine, coarse = halved_runs[model], composite_runs[model]
    change = abs(fine.metrics.tip_rms_after_slew_m / coarse.metrics.tip_rms_after_slew_m - 1)
    assert change < 0.01


@pytest.mark.parametrize("model", ["fe", "mujoco"])
def test_voltages_do_not_chatter(model, composite_runs, halved_runs):
    """No numerical chattering at the default step: the PZT voltages at h and at h/2 agree at the
    common instants to 1 % of their peak (RMS), and their total variation (sum of |V_n+1 - V_n|,
    which a loop that flips sign every step inflates by orders of magnitude) to 2 %."""
    coarse, fine = composite_runs[model], halved_runs[model]
    v_h, v_h2 = coarse.voltage_v, fine.voltage_v[::2]
    assert v_h.shape == v_h2.shape
    peak = np.abs(v_h).max(axis=0)
    assert np.all(np.sqrt(np.mean((v_h - v_h2) ** 2, axis=0)) < 0.01 * peak)
    tv_h = np.abs(np.diff(v_h, axis=0)).sum(axis=0)
    tv_h2 = np.abs(np.diff(fine.voltage_v, axis=0)).sum(axis=0)
    np.testing.assert_allclose(tv_h, tv_h2, rtol=0.02)


def test_mujoco_matches_fe_hub_only():
    """Hub-only slew: RMS of the MuJoCo - FE tip difference within 5 % of the peak."""
    cfg = short_cfg()
    mj, fe = simulate(cfg, "hub", "mujoco"), simulate(cfg, "hub", "fe")
    diff = mj.tip_deflection_m - fe.tip_deflection_m
    assert np.sqrt(np.mean(diff**2)) < 0.05 * fe.metrics.tip_peak_m


def test_structural_damping_is_the_same_in_both_models():
    """With beam.structural_damping_ratio (C = beta K: hinge damping beta k_j in the chain,
    beta Omega^2 in the FE modes) the two models still agree on the hub-only slew (5 % of the
    peak, as undamped), and the damping is really there: the post-slew RMS falls."""
    cfg = short_cfg("beam.structural_damping_ratio=0.05")
    mj, fe = simulate(cfg, "hub", "mujoco"), simulate(cfg, "hub", "fe")
    diff = mj.tip_deflection_m - fe.tip_deflection_m
    assert np.sqrt(np.mean(diff**2)) < 0.05 * fe.metrics.tip_peak_m
    undamped = simulate(short_cfg(), "hub", "fe")
    assert fe.metrics.tip_rms_after_slew_m < 0.8 * undamped.metrics.tip_rms_after_slew_m


def test_models_agree_on_composite_voltages(composite_runs):
    """Peak voltages of the composite law agree within 5 % between the FE model and the chain
    with patch edges at segment midpoints (chain.layout = "midpoints", whose PZT damping matches
    the converged FE model: docs/chain.md; measured 1.3 %). The default "nodes" layout damps
    modes 2-3 too much and is off by ~8 % on patch 1 here, so it is not the reference."""
    cfg = short_cfg('chain.layout="midpoints"')
    mj = simulate(cfg, "composite", "mujoco")
    fe = composite_runs["fe"]
    np.testing.assert_allclose(mj.metrics.max_voltage_v, fe.metrics.max_voltage_v, rtol=0.05)


@pytest.mark.parametrize("model", ["mujoco", "fe"])
def test_logged_voltage_is_the_saturated_law(model):
    """A-type law with a 0.3 V limit: the logged voltage is the voltage that acted, the law
    applied to the logged A signal, saturated, to rounding, but at the steps that enter the
    limit: the clip is backward Euler (a channel is held over a step whose law at its end, the
    next logged state's, is beyond the limit), so there the logged voltage is the limit while
    the law at the step's start is still inside. It does saturate."""
    cfg = short_cfg("pzt.max_voltage_v=0.3")
    res = simulate(cfg, "A", model)
    law = PztFeedback.from_config(cfg, "A")
    expected = np.array([law.output(Signals(a_rad_s=a, l_m_s=np.zeros_like(a)))
                         for a in res.a_signal_rad_s])
    raw = -law.k_A * res.a_signal_rad_s
    entering = ~np.isclose(res.voltage_v, expected, atol=1e-9, rtol=0.0)
    k, i = np.nonzero(entering)
    assert 0 < len(k) < 0.01 * entering.size
    v = res.voltage_v[k, i]
    np.testing.assert_allclose(np.abs(v), 0.3, rtol=1e-12)
    assert np.all(np.sign(v) * raw[k + 1, i] >= 0.3)     # the law at the step's end: beyond
    assert max(res.metrics.saturated_fraction) > 0.01
    assert np.abs(res.voltage_v).max() <= 0.3 + 1e-12


def test_diverging_run_stops_and_keeps_its_log():
    """L-type on the three-patch layout destabilises modes 3+ (it has no Lyapunov guarantee):
    without the amplifier limit (which holds it in a growing cycle at the limit: NOT stable,
    but bounded for the window) the FE run diverges, stops with a clear message and keeps what
    it logged; JSON stays valid."""
    cfg = config.load(None, ["sim.duration_s=20.0", "pzt.max_voltage_v=1e6"])
    res = simulate(cfg, "L", "fe")
    assert not res.stable
    assert "diverged" in res.message
    assert 0 < res.t_s[-1] < 20.0
    assert len(res.t_s) == len(res.tip_deflection_m) == len(res.voltage_v)
    json.dumps(res.to_json(), allow_nan=False)


def test_prescribed_mode_models_agree():
    """Prescribed hub motion: the hub follows the profile exactly on both models, the tip
    traces agree within 5 % RMS of the peak and the hub torques within 2 % RMS of their peak."""
    cfg = short_cfg("maneuver.mode=prescribed")
    mj, fe = simulate(cfg, "hub", "mujoco"), simulate(cfg, "hub", "fe")
    for r in (mj, fe):
        np.testing.assert_allclose(r.hub_angle_rad, r.hub_ref_rad, atol=1e-12)
    d = mj.tip_deflection_m - fe.tip_deflection_m
    assert np.sqrt(np.mean(d**2)) < 0.05 * fe.metrics.tip_peak_m
    du = mj.hub_torque_nm - fe.hub_torque_nm
    assert np.sqrt(np.mean(du**2)) < 0.02 * np.abs(fe.hub_torque_nm).max()


def test_mujoco_runs_are_bit_identical():
    cfg = config.load(None, ["maneuver.rise_time_s=1.0", "sim.duration_s=1.5"])
    a, b = simulate(cfg, "composite", "mujoco"), simulate(cfg, "composite", "mujoco")
    assert np.array_equal(a.tip_deflection_m, b.tip_deflection_m)
    assert np.array_equal(a.voltage_v, b.voltage_v)


def test_cli_json_and_csv(tmp_path, capsys):
    path = tmp_path / "run.csv"
    rc = main(["simulate", "--model", "fe", "--controller", "A", "--json", "--csv", str(path),
               "--set", "sim.duration_s=1.0", "--set", "maneuver.rise_time_s=0.5"])
    assert rc == 0
    out = json.loads(capsys.readouterr().out)
    for key in ("controller", "model", "timestep_s", "duration_s", "tip_peak_m",
                "tip_rms_after_slew_m", "settling_time_s", "max_voltage_v", "stable"):
        assert key in out
    assert out["controller"] == "A" and out["model"] == "fe" and out["stable"] is True
    assert len(out["max_voltage_v"]) == 3
    lines = path.read_text().splitlines()
    header = lines[0].split(",")
    for col in ("t_s", "hub_angle_rad", "tip_deflection_m", "voltage_pzt1_v", "voltage_pzt2_v",
                "voltage_pzt3_v"):
        assert col in header
    assert len(lines) == 1 + round(1.0 / config.defaults().sim.timestep_s) + 1


def test_cli_bad_controller_is_a_usage_error(capsys):
    with pytest.raises(SystemExit) as e:
        main(["simulate", "--controller", "Q"])
    assert e.value.code == 2


@pytest.mark.parametrize("path", [None, "ltype_tip"])
def test_mujoco_loop_signals_match_the_chain_sensors(path):
    """The loop's L signal (undeformed lever arms) and its planar kinematics agree with the
    chain's own sensors (ChainSignals) at a random small state: L to 1e-6 relative (the
    linearisation error is of the order of the squared hinge angles, 1e-8 here), node
    positions to rounding."""
    import mujoco

    from flexsim.run import mujoco_run as mj_sim

    cfg = config.load(path)
    model, data, sig, ex = mj_sim.prepare(cfg, PztFeedback.from_config(cfg, "composite"))
    model.opt.disableflags &= ~int(mujoco.mjtDisableBit.mjDSBL_SENSOR)  # the run skips them
    rng = np.random.default_rng(1)
    data.qvel[:] = 1e-2 * rng.normal(size=model.nv)
    data.qpos[:] = 1e-4 * rng.normal(size=model.nq)
    mujoco.mj_forward(model, data)
    np.testing.assert_allclose(ex["lmat"] @ data.qvel[sig.hinge_qvel], sig.l_signal(data),
                               rtol=1e-6)
    nodes = mj_sim.planar_nodes(ex["info"].params.nodes_m, data.qpos[sig.hinge_qpos][None])[0]
    np.testing.assert_allclose(nodes, sig.node_positions(data), atol=1e-15)


@pytest.mark.parametrize("model", ["mujoco", "fe"])
def test_cli_l_controller_without_config_runs_the_thesis_l_type_case(model, capsys):
    """`flexsim simulate --controller L` on the defaults is the L-type column of Table 4.2 (one
    patch at the tip, the preset ltype_tip): stable, one voltage, and it says so on stderr."""
    rc = main(["simulate", "--controller", "L", "--model", model, "--json",
               "--set", "sim.duration_s=10.0", "--set", "maneuver.rise_time_s=6.0"])
    cap = capsys.readouterr()
    out = json.loads(cap.out)
    assert rc == 0 and out["stable"] is True and out["controller"] == "L"
    assert len(out["max_voltage_v"]) == 1 and 0 < out["max_voltage_v"][0] < 200
    assert out["timestep_s"] == config.load("ltype_tip").sim.timestep_s
    assert "ltype_tip" in cap.err


def test_cli_l_controller_on_the_three_patches_is_reported_unstable(capsys):
    """With --config naming the three-patch layout the L law runs there, where (2.46) allows
    growth: the run is marked not stable, exit 1, with a message on stderr."""
    rc = main(["simulate", "--controller", "L", "--model", "fe", "--json",
               "--config", "three_patch", "--set", "sim.duration_s=20.0"])
    cap = capsys.readouterr()
    assert rc == 1 and json.loads(cap.out)["stable"] is False
    assert "flexsim simulate:" in cap.err


def test_slewing_eigenvalues_flag_only_the_unstable_l_law():
    """The linearised slewing system (flexsim.fe.slewing.slewing_eigenvalues, used by docs/simulation.md and
    `flexsim view`): L-type alone on the three patches grows, every other case decays."""
    from flexsim.fe.slewing import slewing_eigenvalues

    three, tip = config.defaults(), config.load("ltype_tip")
    growth = {c: slewing_eigenvalues(three, PztFeedback.from_config(three, c)).real.max()
              for c in ("hub", "L", "A", "composite")}
    assert growth["L"] > 1.0
    assert max(growth["hub"], growth["A"], growth["composite"]) < 0
    assert slewing_eigenvalues(tip, PztFeedback.from_config(tip, "L")).real.max() < 0


@pytest.mark.parametrize("override", ["sim.bodies=40", "sim.timestep_s=0.0013"])
def test_a_step_beyond_the_chain_spring_limit_is_refused_before_the_run(override, capsys):
    """MuJoCo's joint springs are explicit: h >= 2/omega_max can only blow up, so the run is
    refused up front, in one line naming the field and the largest step that holds."""
    assert main(["simulate", "--json", "--set", override]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "sim.timestep_s = " in err and "use sim.timestep_s <= " in err
    limit = float(err.split("use sim.timestep_s <= ")[1])
    cfg = config.load(None, [override, f"sim.timestep_s={limit}", "sim.duration_s=0.5",
                             "maneuver.rise_time_s=0.25"])
    assert simulate(cfg, "hub", "mujoco").stable  # the step it names runs
