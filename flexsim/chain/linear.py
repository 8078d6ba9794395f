"""The chain linearised at rest: natural frequencies from MuJoCo's mass matrix, from the
finite-difference linearisation of one step, and damped eigenvalues of the one-step map.

- :func:`mass_matrix_frequencies`: natural frequencies at rest, hub locked, from MuJoCo's mass
  matrix (``mj_fullM``) and the joint stiffnesses (``jnt_stiffness``).
- :func:`fd_frequencies`: the same, independently, from the finite-difference linearisation of
  one step (``mjd_transitionFD``): the discrete-time eigenvalues ``mu`` give
  ``omega = |log mu| / h``.
- :func:`damped_eigenvalues`: ``lambda = log(mu) / h`` of the one-step map, velocity terms
  included.
"""

from __future__ import annotations

import numpy as np

from .._mujoco import mujoco
from .tuning import chain_modes


def _beam_dofs(model) -> np.ndarray:
    """DOF indices of the hinges ``hinge1..hingeN`` (the hub DOF, if any, is excluded)."""
    out = []
    for j in range(model.njnt):
        if model.joint(j).name.startswith("hinge"):
            out.append(model.jnt_dofadr[j])
    return np.array(out, int)


def mass_matrix_frequencies(model, n_modes: int) -> np.ndarray:
    """First ``n_modes`` natural frequencies (rad/s) at ``qpos = 0``, hub locked (hub row and
    column dropped), from ``mj_fullM`` and ``jnt_stiffness``."""
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    full = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, full)
    dofs = _beam_dofs(model)
    M = full[np.ix_(dofs, dofs)]
    jnt = [model.dof_jntid[d] for d in dofs]
    return chain_modes(M, model.jnt_stiffness[jnt], n_modes)[0]


def fd_frequencies(model, n_modes: int, eps: float = 1e-6) -> np.ndarray:
    """First ``n_modes`` natural frequencies (rad/s) from the finite-difference linearisation of
    one step at rest (``mjd_transitionFD``, centred), independently of :func:`mass_matrix_frequencies`.

    ``model`` must have the hub locked (``build_model(..., locked_hub=True)``) and nothing
    velocity-dependent, so that one step of ``implicitfast``/``Euler`` is the symplectic Euler
    map of ``M q'' + K q = 0``, whose eigenvalues ``mu = exp(+-i theta)`` satisfy
    ``cos theta = 1 - h^2 omega^2 / 2``: ``omega = (2/h) sin(theta/2)`` inverts it exactly.
    """
    if model.opt.integrator not in (mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
                                    mujoco.mjtIntegrator.mjINT_EULER):
        raise ValueError("fd_frequencies inverts the semi-implicit Euler step: use implicitfast "
                         "or Euler")
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    nx = 2 * model.nv + model.na
    A = np.zeros((nx, nx))
    mujoco.mjd_transitionFD(model, data, eps, True, A, None, None, None)
    mu = np.linalg.eigvals(A)
    theta = np.sort(np.abs(np.angle(mu[mu.imag > 0])))
    return (2.0 / model.opt.timestep) * np.sin(theta[:n_modes] / 2.0)


def damped_eigenvalues(model, n_modes: int, eps: float = 1e-6) -> np.ndarray:
    """First ``n_modes`` oscillatory eigenvalues ``a + i b`` (1/s) of the model at rest, from the
    one-step map of ``mjd_transitionFD``: ``lambda = log(mu) / h`` (ordered by frequency b).
    Includes whatever velocity terms the model has (joint damping, actuator bias velocity)."""
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    nx = 2 * model.nv + model.na
    A = np.zeros((nx, nx))
    mujoco.mjd_transitionFD(model, data, eps, True, A, None, None, None)
    lam = np.log(np.linalg.eigvals(A).astype(complex)) / model.opt.timestep
    lam = lam[lam.imag > 0]
    return lam[np.argsort(lam.imag)][:n_modes]


def chain_frequencies(cfg, n_modes: int, tuned: bool | None = None) -> np.ndarray:
    """First ``n_modes`` natural frequencies (rad/s) of the chain at rest, hub locked, from
    MuJoCo's mass matrix (``mj_fullM``) and joint stiffness."""
    from .mjcf import build_model

    model, _ = build_model(cfg, tuned, locked_hub=True)
    return mass_matrix_frequencies(model, n_modes)
