"""Cross-checks of the MuJoCo chain against the FE model (frequency and time domain).

- :func:`mass_matrix_frequencies`: natural frequencies at rest, hub locked, from MuJoCo's mass
  matrix (``mj_fullM``) and the joint stiffnesses (``jnt_stiffness``).
- :func:`fd_frequencies`: the same, independently, from the finite-difference linearisation of
  one step (``mjd_transitionFD``): the discrete-time eigenvalues ``mu`` give
  ``omega = |log mu| / h``.
- :func:`release_test`: release from the FE static shape under a tip load and compare the FE and
  MuJoCo tip traces.
"""

from __future__ import annotations

import os

import numpy as np

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco  # noqa: E402

from .chain_tuning import chain_modes  # noqa: E402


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
