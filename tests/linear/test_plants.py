"""flexsim.linear's plants: poles against the models' own eigenvalues, the FE frequency response
against a direct harmonic solve of the FE equations, the .npz round trip and the CLI."""

import json
from dataclasses import replace

import numpy as np
import pytest

from controllers import PztFeedback
from flexsim import chain, config, fe
from flexsim.cli import main
from flexsim.fe.slewing import slewing_eigenvalues
from flexsim.linear import load, plant
from flexsim.linear.plants import mujoco_model

N_MODES = 6


def _first(lam, n=N_MODES):
    lam = np.asarray(lam, complex)
    lam = lam[lam.imag > 0]
    return lam[np.argsort(lam.imag)][:n]


@pytest.mark.parametrize("controller", [None, "A", "composite"])
def test_fe_plant_poles_are_the_slewing_eigenvalues(controller):
    cfg = config.load(None, ["beam.structural_damping_ratio=0.01"])
    law = PztFeedback.from_config(cfg, controller or "hub")
    want = _first(slewing_eigenvalues(cfg, law))
    got = _first(plant(cfg, "fe", controller).poles())
    assert np.all(np.abs(got - want) <= 1e-3 * np.abs(want))
    assert np.all(want.real < 0)


@pytest.mark.parametrize("controller", [None, "A"])
def test_mujoco_plant_poles_are_the_chain_fd_eigenvalues(controller):
    """The continuous plant against the eigenvalues log(mu)/h of MuJoCo's one step
    (mjd_transitionFD, the A law as the run wires it: an actuator velocity term), at a step
    where the integrator's own shift of mode 6 ((h omega)^2/24) is below 1e-5."""
    cfg = config.load(None, ["sim.timestep_s=0.00025"])
    model, info, sig = mujoco_model(cfg)
    if controller:
        law = PztFeedback.from_config(cfg, controller)
        for i, aid in enumerate(sig.pzt_actuator_ids):
            model.actuator_biasprm[aid, 2] = -law.k_A[i] / info.moment_constant_nm_per_v
    want = chain.damped_eigenvalues(model, N_MODES)
    got = _first(plant(cfg, "mujoco", controller).poles())
    assert np.all(np.abs(got - want) <= 1e-3 * np.abs(want))
    if controller is None:   # the tuned chain is the FE model's link: its first modes within 0.1 %
        fe_poles = _first(plant(cfg, "fe").poles())
        assert np.all(np.abs(got.imag / fe_poles.imag - 1) < 1e-3)


def _harmonic(cfg, model, law, w):
    """Tip deflection per hub reference and per patch volt at w (rad/s), from the FE equations
    on every DOF: M d'' + A theta'' + C d' + K d = c b^T V, A^T d'' + J theta'' + k_v theta'
    + k_p theta = k_p theta_d, with C = beta K + the law's feedback damping."""
    n, p = model.n_dof, model.b.shape[0]
    C = fe.structural_damping_beta(cfg) * model.K + model.feedback_damping(law.k_L, law.k_A)
    J = np.array([[model.hub_inertia_kg_m2 + model.D]])
    M = np.block([[model.M, model.A[:, None]], [model.A[None], J]])
    K = np.zeros((n + 1, n + 1))
    K[:n, :n], K[n, n] = model.K, cfg.hub.kp_nm_per_rad
    D = np.zeros((n + 1, n + 1))
    D[:n, :n], D[n, n] = C, cfg.hub.kv_nms_per_rad
    F = np.zeros((n + 1, 1 + p))
    F[n, 0] = cfg.hub.kp_nm_per_rad
    F[:n, 1:] = model.c_nm_per_v * model.b.T
    Q = np.linalg.solve(-w**2 * M + 1j * w * D + K, F)
    return Q[model.tip_w]


@pytest.mark.parametrize("controller", [None, "composite"])
def test_fe_frequency_response_is_the_harmonic_solve_of_the_fe_equations(controller):
    """With every mode kept (fe_modes >= DOFs) the modal plant is the FE model itself: its
    response equals the direct solve at 20 frequencies across the first modes to 1e-8."""
    cfg = config.load(None, ["sim.fe_elements=12", "sim.fe_modes=200",
                             "beam.structural_damping_ratio=0.005"])
    model = fe.assemble(cfg)
    law = PztFeedback.from_config(cfg, controller or "hub")
    G = plant(cfg, "fe", controller)
    assert G.nstates == 2 * (model.n_dof + 1)
    w = np.geomspace(0.5, 2000.0, 20)
    got = G(1j * w)[0]                       # output 0: tip deflection; (inputs, freqs)
    want = np.stack([_harmonic(cfg, model, law, x) for x in w], axis=1)
    assert np.max(np.abs(got - want) / np.abs(want)) < 1e-8


def test_named_signals_and_npz_round_trip(tmp_path):
    cfg = config.load()
    G = plant(cfg, "fe")
    assert G.input_labels == ["hub_ref_rad", "v_pzt1", "v_pzt2", "v_pzt3"]
    assert G.output_labels[:2] == ["tip_deflection_m", "hub_angle_rad"]
    assert G.output_labels[2:] == [f"{s}_pzt{i}" for s in "al" for i in (1, 2, 3)]
    Gp = plant(replace(cfg, maneuver=replace(cfg.maneuver, mode="prescribed")), "fe")
    assert Gp.input_labels[0] == "hub_torque_nm"
    assert np.allclose(Gp.B[:, 0] * cfg.hub.kp_nm_per_rad, G.B[:, 0])
    from flexsim.linear import save

    H = load(save(tmp_path / "g", G))
    assert H.state_labels == G.state_labels and H.output_labels == G.output_labels
    assert np.array_equal(H.A, G.A) and np.array_equal(H.B, G.B)


def test_linearize_cli_writes_a_plant_load_reads(tmp_path, capsys):
    out = tmp_path / "p.npz"
    assert main(["linearize", "--model", "mujoco", "--controller", "composite",
                 "--out", str(out), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    G = load(out)
    assert data["n_states"] == G.nstates == 42 and data["stable"]
    assert data["inputs"] == list(G.input_labels)
    assert len(data["modes"]) == N_MODES and 0 < data["modes"][0]["damping_ratio"] < 1
