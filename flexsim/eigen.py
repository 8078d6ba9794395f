"""Eigen analysis: natural frequencies and mode-tracked damped eigenvalues (Chapter 3, App. A).

NumPy/SciPy only. ``M d'' + C d' + K d = 0`` with ``d = D_k exp((a_k + i b_k) t)`` (3.2).

- :func:`natural_frequencies` solves the symmetric generalised problem ``K phi = omega^2 M phi``.
- :func:`damped_modes` linearises to first order (App. A, Eqs. A.3-A.4 with k = 2):
  ``K1 = [[I, 0], [0, M]]``, ``K2 = [[0, I], [-K, -C]]``, ``(K1 lambda - K2) z = 0``, and matches
  each eigenvalue to the undamped mode it grew from by eigenvector overlap, never by sorting
  magnitudes, so "mode k" is the same mode whatever the gains.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg
from scipy.optimize import linear_sum_assignment


def natural_frequencies(M: np.ndarray, K: np.ndarray, n_modes: int | None = None):
    """Undamped natural frequencies (rad/s, ascending) and mass-normalised mode shapes.

    Returns ``omega`` (k,) and ``phi`` (ndof, k) with ``phi.T @ M @ phi = I``.
    """
    n = M.shape[0] if n_modes is None else min(n_modes, M.shape[0])
    w2, phi = scipy.linalg.eigh(K, M, subset_by_index=[0, n - 1])
    return np.sqrt(np.clip(w2, 0.0, None)), phi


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

    The overlap of a complex displacement eigenvector ``v`` with mass-normalised mode ``phi_k`` is
    ``|phi_k^T M v|^2 / (v^H M v)``; the assignment maximises the total overlap (Hungarian
    method). Candidates are one root of each complex-conjugate pair (b > 0) and every real root.
    ``omega``, ``phi`` may be passed to reuse an undamped solution of the same (M, K).
    """
    if omega is None or phi is None:
        omega, phi = natural_frequencies(M, K)
    n = M.shape[0]
    K1, K2 = state_matrices(M, C, K)
    lam, z = scipy.linalg.eig(K2, K1)
    finite = np.isfinite(lam)
    lam, z = lam[finite], z[:, finite]
    v = z[:n]
    scale = np.max(np.abs(lam)) if lam.size else 1.0
    is_real = np.abs(lam.imag) <= imag_tol * max(scale, 1.0)
    keep = is_real | (lam.imag > 0)
    lam, v, is_real = lam[keep], v[:, keep], is_real[keep]
    proj = phi.T @ M @ v                                        # (modes, candidates)
    norm = np.real(np.einsum("ic,ij,jc->c", v.conj(), M, v))
    overlap = np.abs(proj) ** 2 / np.maximum(norm, 1e-300)
    k = min(n_modes, phi.shape[1])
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
