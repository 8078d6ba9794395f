"""Batched, mode-tracked damped eigenvalues of the clamped link under PZT velocity feedback.

The hub is locked (clamped-free link, Eq. 2.52, the thesis's worst case): ``M d'' + C d' + K d = 0``
with the dissipative-sign feedback damping ``C = c sum_i b_i (k_L,i l_i + k_A,i b_i)^T`` of
:meth:`flexsim.fe.FEModel.feedback_damping` (patch i's voltage ``V_i = -s_i``, with the signal
``s_i = k_L,i l_i^T d' + k_A,i b_i^T d'``, Eq. 2.47).

Reduced model (what makes ~10^6 eigenproblems cheap). With ``Phi`` (n, m) the first m
mass-normalised undamped modes of the patch-loaded link (frequencies ``Omega``), write
``d = Phi q + d_res``. The retained modes obey ``q'' + Omega^2 q = -G s`` with ``G = c Phi^T B``
(m, p). The truncated modes respond quasi-statically (static correction / residual flexibility):
``d_res = -K_res c B s`` with ``K_res = K^-1 - Phi Omega^-2 Phi^T``, so the signals obey

    E s' + s = H^T q',   H = Phi^T (L diag(k_L) + B diag(k_A))  (m, p),
    E_ij = c (k_L,i l_i + k_A,i b_i)^T K_res b_j  (p, p, units of s).

The first-order state ``z = [Omega q, q', s]`` (2m + p) gives one real matrix per gain pair; its
eigenvalues ``a_k + i b_k`` (3.2) come from one batched ``numpy.linalg.eigvals`` call. Without the
residual term the 10th mode's eigenvalue is off by tens of rad/s at m = 12 (the patch's rotation
selector ``b`` excites every mode); with it the error is ~1e-3 relative (see the tests and
``docs/design.md``). Eigenvalues with ``|lambda| >= omega_(m+1)`` lie outside the reduced model's
validity and are never candidates for a tracked mode.

Mode tracking. Each eigenvalue is matched to the undamped mode it grew from by eigenvector
overlap ``|q_k|^2 / (|q|^2 + s^H Mu s)`` (``Mu`` the residual's mass norm, ``d_res`` is
mass-orthogonal to the retained modes), as :func:`flexsim.fe.eigen.damped_modes` does in the full
space. For one patch the eigenvector is known in closed form, ``q_j = -G_j s / (lambda^2 +
omega_j^2)``, so no eigenvector solve is needed. The assignment is greedy on the largest overlap
(vectorised over the grid); an overdamped mode reports its slower real root, as in ``eigen``.
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, replace
from functools import cached_property

import numpy as np
from threadpoolctl import threadpool_limits
from tqdm import tqdm

from ... import fe
from ...config import Config, Patch
from ...fe import eigen
from ...fe.modal import static_residual
from . import _newton

# Decay rates within this band of zero are round-off, not stability or instability: the state
# matrices have norms ~1e3 (omega_m ~ 700 rad/s, 1/eps up to ~500 1/s at the smallest nonzero
# gains), so LAPACK's backward error is ~1e3 * 2.2e-16 ~ 2e-13 rad/s; 1e-9 leaves 10^3-10^4 of margin
# while staying far below every physical decay rate on the maps (smallest ~1e-6 1/s).
ROUNDOFF_RAD_S = 1e-9

# A Newton root is taken as mode k without the global matching only if its eigenvector lies at
# least this much in mode k and most in it (see flexsim.design._newton: two different
# eigenvectors both >= 0.9 in one mode are nearly parallel, which happens only near a
# coalescence of roots); elsewhere every root is found and the greedy matching decides.
ACCEPT_OVERLAP = 0.9


@dataclass(frozen=True)
class ModalPatches:
    """Reduced model of the clamped link carrying p patches (see the module docstring).

    ``omega`` (m,) rad/s; ``B``, ``L`` (m, p) modal rotation / transverse selectors (rad, m per
    unit modal coordinate); ``c`` N m/V; ``Rb``, ``Rl`` (p, p) residual flexibilities
    ``b_i^T K_res b_j`` (rad/(N m)) and ``l_i^T K_res b_j`` (m/(N m)); ``Mu`` (p, p) residual mass
    norm ``c^2 (K_res b_i)^T M (K_res b_j)`` per unit signal; ``omega_cut`` = omega_(m+1) (inf when
    every mode is retained, then the residual is zero); ``hub`` (m,) the modal hub coupling
    ``Phi^T A`` (kg m per unit modal coordinate, Eq. 2.29): a hub acceleration theta'' forces the
    retained modes with ``-hub theta''``.
    """

    omega: np.ndarray
    B: np.ndarray
    L: np.ndarray
    c: float
    Rb: np.ndarray
    Rl: np.ndarray
    Mu: np.ndarray
    omega_cut: float
    hub: np.ndarray | None = None

    @property
    def m(self) -> int:
        return self.omega.size

    @property
    def p(self) -> int:
        return self.B.shape[1]

    @property
    def has_residual(self) -> bool:
        return np.isfinite(self.omega_cut)


def modal_patches(model: fe.FEModel, m: int) -> ModalPatches:
    """Reduce ``model`` (all its patches) to its first ``m`` modes plus the static residual."""
    n = model.n_dof
    m = min(m, n)
    omega_all, phi_all = eigen.natural_frequencies(model.M, model.K, min(m + 1, n))
    omega, phi = omega_all[:m], phi_all[:, :m]
    Bf, Lf = model.b.T, model.l.T                       # (n, p)
    B, L = phi.T @ Bf, phi.T @ Lf
    if m < n:
        kres_b = static_residual(model.K, phi, omega, Bf)   # K_res b_j  (n, p)
        Rb, Rl = Bf.T @ kres_b, Lf.T @ kres_b
        Mu = model.c_nm_per_v**2 * kres_b.T @ model.M @ kres_b
        cut = float(omega_all[m])
    else:
        p = Bf.shape[1]
        Rb = Rl = Mu = np.zeros((p, p))
        cut = np.inf
    return ModalPatches(omega, B, L, model.c_nm_per_v, Rb, Rl, Mu, cut, phi.T @ model.A)


def state_matrices(mp: ModalPatches, k_L: np.ndarray, k_A: np.ndarray) -> np.ndarray:
    """First-order matrices ``z' = A z`` for N gain sets, shape (N, 2m + p, 2m + p).

    ``k_L``, ``k_A``: (N, p) in V s/m and V s/rad. Without a residual (every mode retained) the
    state is ``[Omega q, q']`` (2m) and the damping ``G H^T`` enters directly. Gain sets with a
    singular ``E`` (all gains zero) must be handled by the caller.
    """
    m, p, w = mp.m, mp.p, mp.omega
    k_L, k_A = np.atleast_2d(k_L), np.atleast_2d(k_A)
    N = k_L.shape[0]
    G = mp.c * mp.B                                                # (m, p)
    H = mp.L[None] * k_L[:, None, :] + mp.B[None] * k_A[:, None, :]  # (N, m, p)
    size = 2 * m + (p if mp.has_residual else 0)
    A = np.zeros((N, size, size))
    idx = np.arange(m)
    A[:, idx, m + idx] = w
    A[:, m + idx, idx] = -w
    if not mp.has_residual:
        A[:, m:, m:] = -G[None] @ np.swapaxes(H, 1, 2)
        return A
    E = mp.c * (k_L[:, :, None] * mp.Rl[None] + k_A[:, :, None] * mp.Rb[None])  # (N, p, p)
    Einv = np.linalg.inv(E)
    A[:, m:2 * m, 2 * m:] = -G
    A[:, 2 * m:, m:2 * m] = Einv @ np.swapaxes(H, 1, 2)
    A[:, 2 * m:, 2 * m:] = -Einv
    return A


@dataclass(frozen=True)
class Tracked:
    """Mode-tracked damped eigenvalues for N gain sets: arrays (N, k).

    ``a`` decay (1/s; the slower real root if ``overdamped``), ``b`` damped frequency (rad/s, 0 if
    overdamped), ``overlap`` of the matched eigenvector with its undamped mode (1 = pure).
    """

    a: np.ndarray
    b: np.ndarray
    overdamped: np.ndarray
    overlap: np.ndarray


def _overlaps_single(mp: ModalPatches, lam: np.ndarray, k: int) -> np.ndarray:
    """(N, k, c) overlaps for one patch from the closed-form eigenvector (s = 1), real arithmetic:
    ``|q_j|^2 = G_j^2 / |lambda^2 + omega_j^2|^2``."""
    # Single precision: the overlaps only rank candidates (ties within 1e-7 do not matter), and
    # lambda^2 + omega^2 is formed in double precision first.
    g2 = ((mp.c * mp.B[:, 0]) ** 2).astype(np.float32)
    lam2 = lam * lam
    re = (lam2.real[..., None] + mp.omega**2).astype(np.float32)    # (N, c, m)
    im2 = (lam2.imag**2).astype(np.float32)[..., None]
    den = np.maximum(re * re + im2, np.float32(1e-30))
    q2 = g2 / den
    norm = q2.sum(axis=-1) + np.float32(mp.Mu[0, 0])
    return np.swapaxes(q2[..., :k] / norm[..., None], 1, 2)


def _overlaps_general(mp: ModalPatches, A: np.ndarray, k: int):
    """Eigenvalues (N, c) and overlaps (N, k, c) from explicit eigenvectors (any p)."""
    lam, z = np.linalg.eig(A)
    m = mp.m
    q = z[:, :m, :] / mp.omega[None, :, None]               # q = Omega^-1 (Omega q)
    norm = np.sum(np.abs(q) ** 2, axis=1)
    if mp.has_residual:
        s = z[:, 2 * m:, :]
        norm = norm + np.real(np.einsum("nic,ij,njc->nc", s.conj(), mp.Mu, s))
    return lam, np.abs(q[:, :k, :]) ** 2 / norm[:, None, :]


def track(mp: ModalPatches, lam: np.ndarray, overlap: np.ndarray) -> Tracked:
    """Match eigenvalues ``lam`` (N, c) to modes 1..k by overlap (N, k, c); greedy, vectorised.

    Candidates: one root of each complex pair (b > 0) and every real root, with |lambda| below
    ``omega_cut``. LAPACK returns real eigenvalues of a real matrix with an imaginary part of
    exactly zero (1x1 blocks of the real Schur form), so "real" is ``imag == 0``.
    """
    N, k, _ = overlap.shape
    is_real = lam.imag == 0.0
    ok = (is_real | (lam.imag > 0)) & (np.abs(lam) < mp.omega_cut)
    work = np.where(ok[:, None, :], overlap, -np.inf)
    rows = np.arange(N)
    cols = np.zeros((N, k), dtype=int)
    got = np.full((N, k), -np.inf)
    missing = np.ones((N, k), dtype=bool)
    for _ in range(k):
        flat = work.reshape(N, -1).argmax(axis=1)
        r, c = np.divmod(flat, work.shape[2])
        live = np.isfinite(work[rows, r, c])         # rows that still have a candidate
        n, r, c = rows[live], r[live], c[live]
        cols[n, r], got[n, r], missing[n, r] = c, work[n, r, c], False
        work[n, r, :] = -np.inf
        work[n, :, c] = -np.inf
    sel = np.take_along_axis(lam, cols, axis=1)
    over = np.take_along_axis(is_real, cols, axis=1)
    a = sel.real.copy()
    b = np.where(over, 0.0, np.abs(sel.imag))
    if over.any():
        # Overdamped: the twin real root (unassigned, real, most like this mode) may be slower.
        used = np.zeros(lam.shape, dtype=bool)
        used[rows[:, None], cols] = True
        twin = ok & is_real & ~used
        owner = overlap.argmax(axis=1)                           # (N, c)
        for r in range(k):
            cand = twin & (owner == r) & over[:, r:r + 1]
            best = np.where(cand, lam.real, -np.inf).max(axis=1)
            a[:, r] = np.maximum(a[:, r], best)
    a[missing], b[missing], got[missing] = np.nan, np.nan, 0.0   # no candidate left: not judged
    return Tracked(a=a, b=b, overdamped=over & ~missing, overlap=got)


def tracked_modes(mp: ModalPatches, k_L, k_A, n_modes: int) -> Tracked:
    """Damped eigenvalues of modes 1..n_modes for N gain sets ``k_L``, ``k_A`` (N, p).

    Gain sets that are all zero get the undamped answer ``a = 0, b = omega`` exactly.
    """
    return _tracked(mp, k_L, k_A, n_modes)[0]


def tracked_eigenvalues(mp: ModalPatches, k_L, k_A, n_modes: int) -> tuple[Tracked, np.ndarray]:
    """:func:`tracked_modes` and every eigenvalue it solved, (N, 2m + p): for gain sets with
    some gain nonzero on every patch (``E`` nonsingular), so that a caller who needs the whole
    spectrum as well (the joint design's band check) does not solve it again."""
    t, lam = _tracked(mp, k_L, k_A, n_modes)
    if lam.shape[0] != t.a.shape[0]:
        raise ValueError("tracked_eigenvalues: a gain set is all zero (E is singular)")
    return t, lam


def _tracked(mp: ModalPatches, k_L, k_A, n_modes: int) -> tuple[Tracked, np.ndarray]:
    """:func:`tracked_modes` and the eigenvalues of the gain sets not all zero."""
    k_L, k_A = np.atleast_2d(np.asarray(k_L, float)), np.atleast_2d(np.asarray(k_A, float))
    N, k = k_L.shape[0], min(n_modes, mp.m)
    zero = ~((k_L != 0) | (k_A != 0)).any(axis=1)
    a = np.zeros((N, k))
    b = np.broadcast_to(mp.omega[:k], (N, k)).copy()
    over = np.zeros((N, k), dtype=bool)
    ovl = np.ones((N, k))
    live = np.nonzero(~zero)[0]
    lam = np.empty((0, 2 * mp.m + (mp.p if mp.has_residual else 0)), complex)
    if live.size:
        A = state_matrices(mp, k_L[live], k_A[live])
        if mp.p == 1 and mp.has_residual:
            lam = np.linalg.eigvals(A)
            overlap = _overlaps_single(mp, lam, k)
        else:
            lam, overlap = _overlaps_general(mp, A, k)
        t = track(mp, lam, overlap)
        a[live], b[live], over[live], ovl[live] = t.a, t.b, t.overdamped, t.overlap
    return Tracked(a=a, b=b, overdamped=over, overlap=ovl), lam


# --- maps over positions and gain grids


def single_patch_config(cfg: Config, start_m: float) -> Config:
    """``cfg`` with one gain-free patch starting at ``start_m`` (the gains are the map's axes)."""
    return cfg.with_patches([Patch(start_m=float(start_m))])


def default_positions(cfg: Config, step_m: float = 0.01) -> np.ndarray:
    """Patch start positions from the hub to flush with the tip, every ``step_m`` (m)."""
    last = cfg.beam.length_m - cfg.pzt.length_m
    n = int(np.floor(last / step_m + 1e-9))
    return np.round(np.arange(n + 1) * step_m, 12)


@dataclass(frozen=True)
class DesignMap:
    """Feasibility maps of one patch: positions (P,), gain axes (G_L,), (G_A,); arrays
    ``a``, ``b``, ``overdamped`` of shape (P, G_L, G_A, K) indexed ``[position, i_L, i_A, mode]``;
    ``omega`` (P, K) natural frequencies of the patch-loaded link; ``overlap_min`` (P, G_L, G_A)
    the worst eigenvector purity of the tracked modes at each point. The derived masks are
    computed once per instance (``with_chatter_tol`` makes a new one)."""

    positions_m: np.ndarray
    k_L: np.ndarray
    k_A: np.ndarray
    omega: np.ndarray
    a: np.ndarray
    b: np.ndarray
    overdamped: np.ndarray
    overlap_min: np.ndarray
    retained_modes: int
    eig_fraction: float = 1.0   # share of grid points solved by batched eigvals (rest: compiled)
    chatter_tol: float = 0.0    # relative frequency rise tolerated before (3.4) calls it chatter

    @property
    def n_modes(self) -> int:
        return self.a.shape[-1]

    @cached_property
    def stable(self) -> np.ndarray:
        """(3.3): a_k < 0, beyond round-off."""
        return self.a < -ROUNDOFF_RAD_S

    @cached_property
    def unstable(self) -> np.ndarray:
        return self.a > ROUNDOFF_RAD_S

    @cached_property
    def chatter(self) -> np.ndarray:
        """(3.4) violated: ``b_k >= (1 + chatter_tol) omega_k`` (omega_k of the patch-loaded link).
        ``chatter_tol = 0`` is the thesis's criterion as printed."""
        return self.b >= (1.0 + self.chatter_tol) * self.omega[:, None, None, :]

    @cached_property
    def feasible(self) -> np.ndarray:
        """(P, G_L, G_A): every mode 1..K stable (3.3) and not chattering (3.4)."""
        return (self.stable & ~self.chatter).all(axis=-1)

    @cached_property
    def all_stable(self) -> np.ndarray:
        """(P, G_L, G_A): every mode 1..K stable (3.3), chatter not judged."""
        return self.stable.all(axis=-1)

    @cached_property
    def pure_A_unstable(self) -> np.ndarray:
        """(P,): whether any grid point with k_L = 0 has an unstable mode (never, by 2.44)."""
        col = np.nonzero(self.k_L == 0.0)[0]
        if col.size == 0:
            return np.zeros(len(self.positions_m), dtype=bool)
        return self.unstable[:, col].any(axis=(1, 2, 3))

    def best(self, position: int, mode: int, region: np.ndarray | None = None) -> dict | None:
        """Fastest decay of ``mode`` (1-based) at one position inside ``region`` (G_L, G_A)
        (default: the feasible region), or None if the region is empty."""
        feas = self.feasible[position] if region is None else region
        if not feas.any():
            return None
        a = np.where(feas, self.a[position, :, :, mode - 1], np.inf)
        iL, iA = np.unravel_index(np.argmin(a), a.shape)
        return {"mode": mode, "k_A": float(self.k_A[iA]), "k_L": float(self.k_L[iL]),
                "a": float(self.a[position, iL, iA, mode - 1]),
                "b": float(self.b[position, iL, iA, mode - 1])}

    def with_chatter_tol(self, chatter_tol: float) -> "DesignMap":
        return replace(self, chatter_tol=float(chatter_tol))


def secular_coefficients(mp: ModalPatches, k_L: np.ndarray, k_A: np.ndarray):
    """One patch: the eigenvalues are the roots of the secular function

        f(lambda) = 1 + eps lambda + lambda sum_j r_j / (lambda^2 + omega_j^2),

    ``r_j = c B_j (k_L L_j + k_A B_j)`` (1/s), ``eps = c (k_L Rl + k_A Rb)`` (s): this is
    ``det(lambda I - A)`` of :func:`state_matrices` divided by its undamped part. ``k_L``, ``k_A``
    (N,); returns ``r`` (N, m) and ``eps`` (N,)."""
    B, L = mp.B[:, 0], mp.L[:, 0]
    r = mp.c * B[None] * (k_L[:, None] * L[None] + k_A[:, None] * B[None])
    eps = mp.c * (k_L * mp.Rl[0, 0] + k_A * mp.Rb[0, 0])
    return r, eps


def _chunk_map(cfg: Config, positions, kl: np.ndarray, ka: np.ndarray, n_modes: int,
               retained: int, max_element_m: float | None, done_one):
    """Maps for consecutive positions, each solved by the compiled kernel
    :func:`flexsim.design._newton.map_position` (Newton continued over the gain grid; every
    root by Aberth-Ehrlich + the greedy overlap tracking of :func:`track` where the Newton roots
    are not vouched for) and by batched ``eigvals`` (:func:`tracked_modes`) only where the
    kernel cannot certify its root set. Returns the per-position results and the number of
    points left to ``eigvals``."""
    KL, KA = (g.reshape(-1) for g in np.meshgrid(kl, ka, indexing="ij"))
    N = KL.size
    out, fallback = [], 0
    for x in positions:
        model = fe.assemble(single_patch_config(cfg, x), max_element_m)
        mp = modal_patches(model, retained)
        k = min(n_modes, mp.m)
        if not mp.has_residual:   # every mode retained (tiny meshes): the batched path
            t = tracked_modes(mp, KL[:, None], KA[:, None], n_modes)
            fallback += N
        else:
            a, b = np.empty((N, k)), np.empty((N, k))
            over = np.empty((N, k), dtype=bool)
            ovl = np.empty((N, k))
            status = np.empty(N, dtype=np.int8)
            _newton.map_position(mp.omega, np.ascontiguousarray(mp.B[:, 0]),
                                 np.ascontiguousarray(mp.L[:, 0]), float(mp.c),
                                 float(mp.Rl[0, 0]), float(mp.Rb[0, 0]), float(mp.Mu[0, 0]),
                                 float(mp.omega_cut), ACCEPT_OVERLAP, kl, ka, k,
                                 a, b, over, ovl, status)
            bad = np.nonzero(status == _newton.LAPACK)[0]
            fallback += bad.size
            if bad.size:
                tb = tracked_modes(mp, KL[bad, None], KA[bad, None], n_modes)
                a[bad], b[bad], over[bad], ovl[bad] = tb.a, tb.b, tb.overdamped, tb.overlap
            t = Tracked(a=a, b=b, overdamped=over, overlap=ovl)
        out.append((mp.omega[:k], t))
        done_one()
    return out, fallback


def design_map(cfg: Config, positions_m=None, gain_max: float = 1e4, grid: int = 101,
               n_modes: int = 10, retained: int = 12, max_element_m: float | None = None,
               workers: int = 2, progress: bool = True, chatter_tol: float = 0.0) -> DesignMap:
    """Sweep one patch over ``positions_m`` (start edges, m) and gains over [0, gain_max]^2.

    ``retained`` undamped modes (plus the static residual) represent each patch-loaded link;
    ``n_modes`` of them are tracked and judged. The positions are split into ``workers``
    consecutive runs solved on threads (the compiled kernel, LAPACK and NumPy release the GIL;
    each position is solved on its own, so the split does not change the result); see
    :func:`_chunk_map`. Progress bar on stderr.
    """
    if retained < n_modes:
        raise ValueError(f"retained = {retained}: must be >= n_modes = {n_modes}")
    pos = default_positions(cfg) if positions_m is None else np.asarray(positions_m, float)
    kl = np.linspace(0.0, gain_max, grid)
    ka = np.linspace(0.0, gain_max, grid)
    P = len(pos)
    shape = (P, grid, grid, n_modes)
    a, b = np.empty(shape), np.empty(shape)
    over = np.empty(shape, dtype=bool)
    ovl = np.empty(shape[:-1])
    omega = np.empty((P, n_modes))
    bar = tqdm(total=P, desc="design map", unit="position", disable=not progress, leave=False)
    chunks = [c for c in np.array_split(np.arange(P), max(1, min(workers, P))) if c.size]

    def job(idx):
        return idx, _chunk_map(cfg, pos[idx], kl, ka, n_modes, retained, max_element_m,
                               lambda: bar.update())

    fallback = 0
    # One BLAS thread per worker: these are tiny problems, and OpenBLAS threads spinning on them
    # (measured: eigh of a 162x162 matrix 0.4 s instead of 10 ms under load) cost more than they give.
    try:   # closed also when interrupted, so the command's one line starts a line of its own
        with threadpool_limits(1), ThreadPoolExecutor(max_workers=len(chunks)) as ex:
            for idx, (results, fb) in ex.map(job, chunks):
                fallback += fb
                for i, (w, t) in zip(idx, results):
                    omega[i] = w
                    a[i] = t.a.reshape(grid, grid, -1)
                    b[i] = t.b.reshape(grid, grid, -1)
                    over[i] = t.overdamped.reshape(grid, grid, -1)
                    ovl[i] = t.overlap.min(axis=1).reshape(grid, grid)
    finally:
        bar.close()
    return DesignMap(pos, kl, ka, omega, a, b, over, ovl, retained, fallback / (P * grid * grid),
                     chatter_tol)
