"""Tuning the chain's hinge stiffnesses so its first K natural frequencies equal the FE model's.

NumPy/SciPy only. The chain is linearised at rest with the hub locked. Hinge j sits at x_j;
segment i (mass m_i, COM ``(X_i, Y_i)`` in the hub frame, inertia Izz_i about its COM) turns with
``omega_i = sum_{j <= i} q_j'``, so the kinetic energy ``1/2 q'^T M q'`` has

    M_jk = sum_{i >= max(j, k)} [ Izz_i + m_i ((X_i - x_j)(X_i - x_k) + Y_i^2) ]

and the potential ``1/2 q^T diag(k) q``. (``flexsim.chain.linear`` checks this M against MuJoCo's
``mj_fullM``.)

Method. With mass-normalised modes ``phi`` of ``diag(k) phi = omega^2 M phi``,
``d(omega_n^2)/d k_j = phi_jn^2``, so ``d log omega_n / d log k_j = k_j phi_jn^2 / (2 omega_n^2)``.
Gauss-Newton in ``z = log k`` for the K equations ``log(omega_n / omega_n^FE) = 0`` with the
minimum-norm step (pseudo-inverse) returns the stiffness set *closest to the bar chain* in
log-stiffness that matches the K frequencies: the physics of the bar chain is kept and only
the discretisation error of the first K modes is removed. Segment inertias are left as built
(from the real section); docs/chain.md shows what stiffness alone buys.
"""

from __future__ import annotations

import numpy as np

import functools
from dataclasses import dataclass

from .. import fe
from ..config import ConfigError
from ..link import Link
from .geometry import SegmentInertia, segment_inertia, segment_nodes
from .stiffness import bar_chain_stiffness, patch_hinges, patch_weights


def chain_mass_matrix(nodes: np.ndarray, inertia) -> np.ndarray:
    """(N, N) mass matrix of the chain at rest, hub locked (see the module docstring).

    ``nodes``: (N+1,) node positions (m); ``inertia``: :class:`flexsim.chain.geometry.SegmentInertia`.
    """
    x = nodes[:-1]                               # hinge positions
    X = x + inertia.com_m[:, 0]                  # COM x of each segment (hub frame)
    Y = inertia.com_m[:, 1]
    m, izz = inertia.mass_kg, inertia.inertia_kg_m2[:, 2]
    n = len(x)
    M = np.zeros((n, n))
    for i in range(n):  # segment i moves with hinges 0..i
        r = X[i] - x[: i + 1]
        M[: i + 1, : i + 1] += izz[i] + m[i] * (np.outer(r, r) + Y[i] ** 2)
    return M


def chain_modes(M: np.ndarray, k: np.ndarray, n_modes: int):
    """Frequencies (rad/s, ascending) and mass-normalised shapes (N, n_modes) of
    ``diag(k) phi = omega^2 M phi``, in flexibility form (accurate for the low modes): the largest
    eigenvalues ``1/omega^2`` of ``K^-1/2 M K^-1/2``."""
    s = 1.0 / np.sqrt(k)
    lam, v = np.linalg.eigh(s[:, None] * M * s[None, :])
    lam, v = lam[::-1][:n_modes], v[:, ::-1][:, :n_modes]
    return 1.0 / np.sqrt(lam), s[:, None] * v / np.sqrt(lam)[None, :]


def fe_targets(link: Link, max_element_m: float, n_modes: int) -> np.ndarray:
    """The FE model's first ``n_modes`` natural frequencies (rad/s), elements of at most
    ``max_element_m``: :func:`flexsim.fe.clamped_frequencies` (flexibility form, cached). The
    stiffness form (``eigh(K, M)``) would carry a relative error of about ``eps cond(K)`` ~ 1e-6
    on the first mode here (cond(K) ~ 3e9 at 80 elements), most of a 1e-6 tuning tolerance."""
    return fe.clamped_frequencies(link, n_modes, max_element_m)


ACCEPT_RESIDUAL = 1e-8  # largest accepted |omega/omega_FE - 1| when Gauss-Newton stalls


def tune_stiffness(link: Link, max_element_m: float, nodes: np.ndarray, inertia, k0: np.ndarray,
                   n_modes: int, frozen: np.ndarray | None = None,
                   max_iter: int = 50, tol: float = 1e-12):
    """Tuned stiffnesses (N,) N m/rad and the residual ``omega/omega_FE - 1`` (K,).

    ``n_modes``: ``chain.tune_modes``; the FE targets use elements of at most ``max_element_m``.
    At most ``N // 3`` modes are tuned (K =
    min(n_modes, N // 3)): a bar chain of N bodies represents only its lowest modes well, and
    forcing more of its modes onto the FE ones drives the stiffnesses far from the bar chain
    (at N = 10, tuning 5 modes does not converge). Raises :class:`ConfigError` if Gauss-Newton
    ends ``max_iter`` iterations above :data:`ACCEPT_RESIDUAL` (it converges quadratically, in a
    handful, to ``tol`` or to a round-off floor below ACCEPT_RESIDUAL).
    ``frozen`` (N,) bool: hinges kept at ``k0`` (the patch hinges, so that a patch's tendon
    stays +1 and its local compliance that of the FE patch; docs/chain.md).
    """
    n_modes = max(1, min(n_modes, len(k0) // 3))
    target = fe_targets(link, max_element_m, n_modes)
    M = chain_mass_matrix(nodes, inertia)
    free = np.ones(len(k0), bool) if frozen is None else ~np.asarray(frozen, bool)
    z0 = np.log(k0)
    z = z0.copy()
    for _ in range(max_iter):
        k = np.exp(z)
        omega, phi = chain_modes(M, k, n_modes)
        r = np.log(omega / target)
        if np.max(np.abs(r)) < tol:
            break
        J = (k[None, free] * phi[free].T ** 2) / (2.0 * omega[:, None] ** 2)
        # Newton step towards r = 0 that keeps z as close to z0 as the K equations allow.
        z[free] = z0[free] + np.linalg.pinv(J) @ (J @ (z[free] - z0[free]) - r)
    else:
        # Not at tol: accept a residual round-off keeps above it (12 bodies stall at ~3e-10, still
        # 1e7 times inside the 0.2% the chain must meet); fail only above ACCEPT_RESIDUAL.
        if np.max(np.abs(r)) > ACCEPT_RESIDUAL:
            raise ConfigError(
                f"chain.tune_modes = {n_modes}: stiffness tuning of {len(k0)} bodies did not "
                f"converge (residual {np.max(np.abs(r)):.3g}); tune fewer modes or use more "
                "sim.bodies")
    k = np.exp(z)
    omega, _ = chain_modes(M, k, n_modes)
    return k, omega / target - 1.0


@dataclass(frozen=True)
class ChainParams:
    """Everything the MJCF is built from; ``tuned`` says whether the stiffnesses were tuned,
    ``tune_residual`` is the relative frequency error of the tuned modes vs FE (empty if not)."""

    nodes_m: np.ndarray          # (N+1,)
    inertia: SegmentInertia
    stiffness_nm_per_rad: np.ndarray  # (N,)
    patch_weights: np.ndarray    # (p, N)
    tuned: bool
    tune_residual: np.ndarray    # (K,) omega_chain / omega_FE - 1 of the tuned modes

    @property
    def n_bodies(self) -> int:
        return len(self.nodes_m) - 1


def chain_params(cfg, tuned: bool | None = None, tune_modes: int | None = None,
                 layout: str | None = None) -> ChainParams:
    """Bar-chain parameters of ``cfg``'s link, with the stiffnesses tuned to the FE model
    (:func:`tune_stiffness`; ``tune_modes`` defaults to ``chain.tune_modes``) when ``tuned``
    (None: ``chain.tuned``). ``layout`` (None: ``chain.layout``): see
    :func:`flexsim.chain.geometry.segment_nodes`.

    Cached on what the parameters depend on: the :class:`flexsim.link.Link`, ``sim.bodies``,
    ``sim.fe_elements`` and these options; never on the gains, the hub PD, the step or the
    maneuver (a gain change does not re-tune the chain). The arrays are shared: do not edit."""
    c = cfg.chain
    return _chain_params(Link.of(cfg), cfg.sim.bodies, cfg.beam.length_m / cfg.sim.fe_elements,
                         c.layout if layout is None else layout,
                         c.tuned if tuned is None else bool(tuned),
                         c.tune_modes if tune_modes is None else int(tune_modes))


@functools.lru_cache(maxsize=32)
def _chain_params(link: Link, bodies: int, max_element_m: float, layout: str, tuned: bool,
                  tune_modes: int) -> ChainParams:
    nodes = segment_nodes(link, bodies, layout)
    inertia = segment_inertia(link, nodes)
    k = bar_chain_stiffness(link, nodes)
    residual = np.zeros(0)
    if tuned:
        k, residual = tune_stiffness(link, max_element_m, nodes, inertia, k, tune_modes,
                                     frozen=patch_hinges(link, nodes))
    return ChainParams(nodes, inertia, k, patch_weights(link, nodes, k), tuned, residual)
