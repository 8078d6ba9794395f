"""Eigen analysis: natural frequencies and mode-tracked damped eigenvalues (Chapter 3, App. A).

NumPy/SciPy only. ``M d'' + C d' + K d = 0`` with ``d = D_k exp((a_k + i b_k) t)`` (3.2).

- :func:`natural_frequencies` solves the symmetric generalised problem ``K phi = omega^2 M phi``.
- :func:`damped_modes` linearises to first order (App. A, Eqs. A.3-A.4 with k = 2: the pencil
  ``K1 = [[I, 0], [0, M]]``, ``K2 = [[0, I], [-K, -C]]`` of :func:`state_matrices`), solved in
  the undamped modal basis for accuracy, and matches each eigenvalue to the undamped mode it
  grew from by eigenvector overlap, never by sorting magnitudes, so "mode k" is the same mode
  whatever the gains.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg
from scipy.optimize import linear_sum_assignment


def natural_frequencies(M: np.ndarray, K: np.ndarray, n_modes: int | None = None):
    """Undamped natural frequencies (rad/s, ascending) and mass-normalised mode shapes.

    Returns ``omega`` (k,) and ``phi`` (ndof, k) with ``phi.T @ M @ phi = I``.

    A fine mesh makes K ill-conditioned (omega_max^2 / omega_1^2 ~ 1e9 at 80 elements), which
    costs ``K phi = omega^2 M phi`` about 1e-6 relative accuracy on mode 1. Where K is positive
    definite the flexibility form ``M phi = mu K phi``, ``mu = 1/omega^2``, is solved instead: its
    largest eigenvalues, the low modes, come out to round-off. A singular K (a free rigid mode)
    falls back to the stiffness form.
    """
    ndof = M.shape[0]
    n = ndof if n_modes is None else min(n_modes, ndof)
    try:
        mu, phi = scipy.linalg.eigh(M, K, subset_by_index=[ndof - n, ndof - 1])
    except np.linalg.LinAlgError:
        w2, phi = scipy.linalg.eigh(K, M, subset_by_index=[0, n - 1])
        return np.sqrt(np.clip(w2, 0.0, None)), phi
    mu, phi = mu[::-1], phi[:, ::-1]
    # diag(phi^T M phi) as column sums of phi * (M phi): a matrix product, where the 3-operand
    # einsum looped over (i, j, k) unoptimised (2.6 ms for 65 modes of 162 DOFs against 0.12)
    phi = phi / np.sqrt(np.sum(phi * (M @ phi), axis=0))
    return 1.0 / np.sqrt(mu), phi


def state_matrices(M: np.ndarray, C: np.ndarray, K: np.ndarray):
    """First-order pencil ``(K1, K2)`` of App. A for ``M d'' + C d' + K d = 0``."""
    n = M.shape[0]
    I, Z = np.eye(n), np.zeros((n, n))
    return np.block([[I, Z], [Z, M]]), np.block([[Z, I], [-K, -C]])


@dataclass(frozen=True)
class DampedModes:
    """Damped eigenvalues ``a + i b`` of modes 1..k, matched to the undamped modes ``omega``.

    ``overdamped[k]`` is True where mode k's pair has split into two real roots; ``a[k]`` is then
    the slower of them (the one that governs the decay) and ``b[k] = 0``. ``overlap[k]`` is the
    fraction of the matched eigenvector's kinetic norm that lies in undamped mode k (1 = pure).
    """

    a: np.ndarray
    b: np.ndarray
    omega: np.ndarray
    overdamped: np.ndarray
    overlap: np.ndarray

    @property
    def eigenvalues(self) -> np.ndarray:
        return self.a + 1j * self.b


def damped_modes(M, C, K, n_modes: int, omega=None, phi=None, imag_tol: float = 1e-9) -> DampedModes:
    """Damped eigenvalues of modes 1..n_modes, each matched to its undamped mode by overlap.

    Solved in the undamped modal basis (a similarity transform of App. A's pencil when ``phi``
    holds every mode): with ``d = phi eta`` and the scaled state ``x = [Omega eta, eta']``,
    ``x' = [[0, Omega], [-Omega, -phi^T C phi]] x``. Its norm is omega_max rather than the
    pencil's omega_max^2, so a mesh with a very short element (omega_max ~ 1e9 rad/s where a
    patch edge lies 10 um from a node) still gives the low modes to round-off, where QZ on
    ``(K1, K2)`` returned spurious positive real roots.

    The overlap of an eigenvector with undamped mode k is ``|eta_k|^2 / sum_j |eta_j|^2`` (the
    share of its kinetic norm, phi being mass-normalised); the assignment maximises the total
    overlap (Hungarian method). Candidates are one root of each complex-conjugate pair (b > 0)
    and every real root. ``omega``, ``phi`` may be passed to reuse an undamped solution of the
    same (M, K); with fewer columns than DOFs the problem is the modal-truncated one.
    """
    if omega is None or phi is None:
        omega, phi = natural_frequencies(M, K)
    omega = np.asarray(omega, float)
    m = omega.size
    scale = np.maximum(omega, 1e-9 * max(omega.max(), 1.0))  # a rigid mode has omega = 0
    c_modal = phi.T @ C @ phi
    state = np.block([[np.zeros((m, m)), np.diag(scale)],
                      [-np.diag(omega**2 / scale), -c_modal]])
    lam, z = np.linalg.eig(state)
    eta = z[:m] / scale[:, None]
    # Real: |b| within round-off of the solve (64 eps |lambda|_max, absolute) or within imag_tol
    # of the root's own size. A floor relative to |lambda|_max alone would call mode 1 (b ~ 2)
    # real next to a stiff damper's root at -1e9.
    size = np.max(np.abs(lam)) if lam.size else 1.0
    is_real = np.abs(lam.imag) <= np.maximum(64 * np.finfo(float).eps * size,
                                             imag_tol * np.abs(lam))
    keep = is_real | (lam.imag > 0)
    lam, eta, is_real = lam[keep], eta[:, keep], is_real[keep]
    power = np.abs(eta) ** 2
    overlap = power / np.maximum(power.sum(axis=0), 1e-300)
    k = min(n_modes, m)
    rows, cols = linear_sum_assignment(-overlap[:k])
    order = np.argsort(rows)
    rows, cols = rows[order], cols[order]
    a = lam.real[cols].copy()
    b = np.abs(lam.imag[cols]) * ~is_real[cols]
    over = is_real[cols].copy()
    # An overdamped mode has two real roots; report the slower one (largest a).
    unused = np.setdiff1d(np.arange(lam.size), cols)
    for r in np.nonzero(over)[0]:
        twins = [c for c in unused if is_real[c] and np.argmax(overlap[:k, c]) == r]
        if twins:
            a[r] = max(a[r], lam.real[twins].max())
    return DampedModes(a=a, b=b, omega=omega[:k], overdamped=over, overlap=overlap[rows, cols])


def spinning_frequencies(M: np.ndarray, K: np.ndarray, K_sigma: np.ndarray, spin_rate: float,
                         n_modes: int | None = None):
    """In-plane natural frequencies (rad/s) and mass-normalised shapes of the link spinning
    steadily at ``spin_rate`` rad/s with the hub rate held (``theta' = W``, ``theta'' = 0``).

    The link's equation (:mod:`flexsim.fe.model`) ``M d'' + A theta'' + [K - theta'^2 (M -
    K_sigma)] d = 0`` leaves ``K_eff = K + W^2 (K_sigma - M)``: ``K_sigma`` (per unit rate^2) the
    centrifugal stiffening, ``-W^2 M`` the in-plane softening (in the hub frame the centrifugal
    force has a component along the deflection). No gyroscopic term: the link is axially
    inextensible, so the Coriolis force of its bending acts along it. ``K_eff`` stays positive
    definite for any W (mode 1 gains ``(k_1 - 1) W^2``, ``k_1 ~ 1.19``), so the flexibility form
    of :func:`natural_frequencies` applies."""
    w2 = float(spin_rate) ** 2
    return natural_frequencies(M, K + w2 * (K_sigma - M), n_modes)
