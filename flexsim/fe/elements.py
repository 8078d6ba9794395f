"""Hermite cubic Euler-Bernoulli beam elements: shape functions, mass and stiffness matrices,
and the Gauss rule the geometric stiffness is integrated with. NumPy only."""

from __future__ import annotations

import numpy as np


def element_mass(rho_a: np.ndarray, l: np.ndarray) -> np.ndarray:
    """Consistent Hermite mass matrices, shape (n, 4, 4), Eq. (2.27)."""
    base = np.array(
        [[156, 22, 54, -13], [22, 4, 13, -3], [54, 13, 156, -22], [-13, -3, -22, 4]], float
    )
    p = np.array([0, 1, 0, 1])  # power of l carried by each DOF (rotations carry one l)
    scale = l[:, None, None] ** (p[None, :, None] + p[None, None, :])
    return (rho_a * l / 420.0)[:, None, None] * base[None] * scale


def element_stiffness(ei: np.ndarray, l: np.ndarray) -> np.ndarray:
    """Hermite bending stiffness matrices, shape (n, 4, 4), Eq. (2.28)."""
    base = np.array([[12, 6, -12, 6], [6, 4, -6, 2], [-12, -6, 12, -6], [6, 2, -6, 4]], float)
    p = np.array([0, 1, 0, 1])
    scale = l[:, None, None] ** (p[None, :, None] + p[None, None, :])
    return (ei / l**3)[:, None, None] * base[None] * scale


def shape_functions(xi: np.ndarray, l: float | np.ndarray):
    """Hermite N, N', N'' at local coordinate ``xhat = xi * l`` (xi in [0, 1]), Eq. (2.8).

    Returns three arrays of shape ``xi.shape + (4,)``.
    """
    xi = np.asarray(xi, float)[..., None]
    l = np.asarray(l, float)[..., None] if np.ndim(l) else l
    n = np.concatenate(
        [1 - 3 * xi**2 + 2 * xi**3, l * (xi - 2 * xi**2 + xi**3), 3 * xi**2 - 2 * xi**3,
         l * (xi**3 - xi**2)], axis=-1)
    dn = np.concatenate(
        [(-6 * xi + 6 * xi**2) / l, 1 - 4 * xi + 3 * xi**2, (6 * xi - 6 * xi**2) / l,
         3 * xi**2 - 2 * xi], axis=-1)
    ddn = np.concatenate(
        [(-6 + 12 * xi) / l**2, (-4 + 6 * xi) / l, (6 - 12 * xi) / l**2, (6 * xi - 2) / l],
        axis=-1)
    return n, dn, ddn


GAUSS_X, GAUSS_W = np.polynomial.legendre.leggauss(4)  # exact to degree 7
GAUSS_XI = 0.5 * (GAUSS_X + 1.0)   # on [0, 1]
GAUSS_WI = 0.5 * GAUSS_W
