"""Compiled kernels of the design map (:func:`flexsim.analysis.design.maps.design_map`): one position's
whole gain grid per call, without the interpreter; and, at the end, the joint design's slew
voltage (:func:`slew_peaks`).

For each gain point, modes 1..K are first found by Newton's method on
``g_k = (lambda^2 + omega_k^2) f(lambda)`` (the secular function of
:func:`flexsim.analysis.design.maps.secular_coefficients` without its pole at ``i omega_k``) from the
roots just found at the neighbouring gain point, continued from the zero-gain corner (``i
omega_k`` exactly) along k_A and, at k_A = 0, along k_L. Each position is solved on its own.
The roots are taken without the global matching only where every one converged, is clearly
complex, lies inside the reduced model's band and is most like its own mode with overlap
>= ACCEPT_OVERLAP (the acceptance test of the NumPy map this kernel replaced, computed as it
was).

Elsewhere every one of the 2m + 1 roots of the characteristic polynomial is found, and the K
modes are matched to them as :func:`flexsim.analysis.design.maps.track` does. Where no root but the
residual's is near the real axis (mixed modes, e.g. modes 8-10 with the patch at the hub), by
Newton once per undamped pair (modes K+1..m from the neighbouring gain point) and on the real
residual root, the set certified by convergence, distinctness and the first power sum
(:func:`_pairs`). Otherwise (overdamped splits, no convergence) by the Aberth-Ehrlich
iteration, the Newton correction of each root taken from the secular form (with the pole nearest
that root removed, as above, so no cancellation). That root set is accepted only if every root
converged, real roots are real to round-off (then polished on the real axis, so ``imag == 0``
exactly as LAPACK reports them) and complex ones come in conjugate pairs, the 2m + 1 roots are
distinct, and their sum equals ``-1/eps`` (the first power sum, from the polynomial's two
leading coefficients). A point that fails is marked for the batched LAPACK path
(:func:`flexsim.analysis.design.maps.tracked_modes`): 16 of the default map's 979 296 points
(``DesignMap.eig_fraction`` reports the share).

Overlaps are computed in single precision with the operations of
:func:`flexsim.analysis.design.maps._overlaps_single` in the same order, so the ranking that picks the
candidates is the same as the NumPy path's.

The kernels are module-level ``@numba.njit(cache=True)`` functions, as in :mod:`flexsim._jit`,
so Numba's on-disk cache hits in the next process.
"""

from __future__ import annotations

import numba
import numpy as np

# Status per grid point, written by map_position.
NEWTON = 0      # the K Newton roots, vouched for by the overlap test
PAIRS = 1       # every root by Newton, one per undamped pair (all complex), then greedy tracking
ABERTH = 2      # every root by Aberth-Ehrlich, then greedy overlap tracking
LAPACK = 3      # left to the caller's batched eigvals (numpy.linalg)

NEWTON_ITERS = 12
NEWTON_RTOL = 1e-13
ABERTH_ITERS = 60
# Relative imaginary part below which an Aberth root is a real root with round-off (its
# iterates carry ~1e-16 |lambda|); between this and REAL_AMBIGUOUS the root lies too close to an
# overdamping split to classify without LAPACK's real Schur form, and the point goes there.
REAL_TOL = 1e-10
REAL_AMBIGUOUS = 1e-6
TINY = 1e-300   # keeps 1 / |D_k|^2 finite where the j = k term is multiplied by zero


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _div(u, v):
    """u / v, NaN where v == 0 (Numba raises there; NaN makes the root fail its checks)."""
    if v == 0:
        return complex(np.nan, np.nan)
    return u / v


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _g_from_sums(xr, xi, tr, ti, sr, si, k, w2, r, eps):
    """g_k and g_k' at x = xr + i xi from the sums over j != k: T = sum r_j / D_j (tr, ti) and
    sum r_j / D_j^2 (sr, si). The one copy of the formula both Newton kernels use."""
    x = complex(xr, xi)
    x2 = x * x
    T = complex(tr, ti)
    dT = -2.0 * x * complex(sr, si)
    Dk = x2 + w2[k]
    h = 1.0 + eps * x + x * T
    g = Dk * h + x * r[k]
    dg = 2.0 * x * h + Dk * (eps + T + x * dT) + r[k]
    return g, dg


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _newton_ratio(xr, xi, k, w2, r, eps):
    """g_k / g_k' at x = xr + i xi (complex), g_k = D_k f with D_j = x^2 + omega_j^2, and
    P / P' (P = prod_j D_j f, the characteristic polynomial over eps) from the same sums."""
    m = w2.size
    x2r = xr * xr - xi * xi
    x2i = 2.0 * xr * xi
    tr = 0.0
    ti = 0.0
    sr = 0.0            # sum_j r_j / D_j^2, j != k
    si = 0.0
    pr = 0.0            # sum_j 2 x / D_j, j != k  (P'/P - g_k'/g_k)
    pi = 0.0
    for j in range(m):
        if j == k:
            continue
        dr = x2r + w2[j]
        inv = 1.0 / (dr * dr + x2i * x2i)
        ir = dr * inv
        ii = -x2i * inv
        tr += r[j] * ir
        ti += r[j] * ii
        sr += r[j] * (ir * ir - ii * ii)
        si += r[j] * (2.0 * ir * ii)
        pr += 2.0 * (xr * ir - xi * ii)
        pi += 2.0 * (xr * ii + xi * ir)
    g, dg = _g_from_sums(xr, xi, tr, ti, sr, si, k, w2, r, eps)
    return g, dg, complex(pr, pi)


@numba.njit(cache=True, nogil=True, fastmath=True, error_model="numpy")
def _g(xr, xi, k, w2, r, eps):
    """g_k and g_k' at x = xr + i xi (the sums of _newton_ratio without P'/P's). Branch-free
    over j (the j = k term is multiplied by zero, its reciprocal kept finite by ``TINY``) and
    compiled with fastmath so the sums vectorise: the root moves by round-off only."""
    m = w2.size
    x2r = xr * xr - xi * xi
    x2i = 2.0 * xr * xi
    tr = 0.0
    ti = 0.0
    sr = 0.0
    si = 0.0
    for j in range(m):
        rj = 0.0 if j == k else r[j]
        dr = x2r + w2[j]
        inv = 1.0 / (dr * dr + x2i * x2i + TINY)
        ir = dr * inv
        ii = -x2i * inv
        tr += rj * ir
        ti += rj * ii
        sr += rj * (ir * ir - ii * ii)
        si += rj * (2.0 * ir * ii)
    return _g_from_sums(xr, xi, tr, ti, sr, si, k, w2, r, eps)


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _newton(x, k, w2, r, eps):
    """Newton on g_k from x: (root, converged). Converged: the last step was below
    NEWTON_RTOL |x|, or the last two steps show quadratic convergence (a contraction by 1e3 or
    more) and predict from it (s_(i+1) ~ s_i^3 / s_(i-1)^2) a next step below a tenth of that:
    this saves the step that would only confirm."""
    prev = np.inf
    for _ in range(NEWTON_ITERS):
        g, dg = _g(x.real, x.imag, k, w2, r, eps)
        step = _div(g, dg)
        x = x - step
        s = abs(step)
        tol = NEWTON_RTOL * max(abs(x), 1.0)
        if s <= tol:
            return x, True
        if prev < np.inf and s <= 1e-3 * prev and s * s * s <= 0.1 * tol * prev * prev:
            return x, True
        prev = s
    return x, False


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _overlaps(lam, g2, w2, mu, q):
    """Single-precision overlaps of root ``lam`` with modes 1..m into ``q`` (m,), as
    maps._overlaps_single (the same operations in the same order, numpy's pairwise sum of the
    m terms included)."""
    m = w2.size
    l2r = lam.real * lam.real - lam.imag * lam.imag
    l2i = lam.real * lam.imag + lam.imag * lam.real
    im2 = np.float32(l2i * l2i)
    for j in range(m):
        re = np.float32(l2r + w2[j])
        den = re * re + im2
        if den < np.float32(1e-30):
            den = np.float32(1e-30)
        q[j] = g2[j] / den
    # numpy's pairwise sum for n < 8 is a plain loop; for 8 <= n <= 128, eight accumulators
    # combined as ((r0+r1)+(r2+r3))+((r4+r5)+(r6+r7)), then the remainder one by one.
    if m < 8:
        s = np.float32(0.0)
        for j in range(m):
            s += q[j]
    else:
        a0, a1, a2, a3 = q[0], q[1], q[2], q[3]
        a4, a5, a6, a7 = q[4], q[5], q[6], q[7]
        j = 8
        while j + 8 <= m:
            a0 += q[j]
            a1 += q[j + 1]
            a2 += q[j + 2]
            a3 += q[j + 3]
            a4 += q[j + 4]
            a5 += q[j + 5]
            a6 += q[j + 6]
            a7 += q[j + 7]
            j += 8
        s = ((a0 + a1) + (a2 + a3)) + ((a4 + a5) + (a6 + a7))
        while j < m:
            s += q[j]
            j += 1
    norm = s + mu
    for j in range(m):
        q[j] = q[j] / norm


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _aberth(z, w2, r, eps, omega):
    """All 2m + 1 roots by Aberth-Ehrlich from the guesses in ``z`` (updated in place); True if
    the set passes the checks of the module docstring (real roots then have imag == 0)."""
    n = z.size
    m = w2.size
    conv = np.zeros(n, dtype=np.bool_)
    for _ in range(ABERTH_ITERS):
        alldone = True
        for i in range(n):
            zi = z[i]
            # the pole nearest this root is removed from the secular function
            k = 0
            best = np.inf
            for j in range(m):
                d = abs(zi * zi + w2[j])
                if d < best:
                    best = d
                    k = j
            g, dg, p = _newton_ratio(zi.real, zi.imag, k, w2, r, eps)
            den = dg + g * p
            if den == 0:
                return False
            N = _div(g, den)                     # P / P'
            s = 0j
            for l in range(n):
                if l != i:
                    s += _div(1.0 + 0j, zi - z[l])
            w = _div(N, 1.0 - N * s)
            z[i] = zi - w
            conv[i] = abs(w) <= NEWTON_RTOL * max(abs(z[i]), 1.0)
            if not conv[i]:
                alldone = False
        if alldone:
            break
    total = 0j
    scale = 0.0
    for i in range(n):
        if not conv[i] or not np.isfinite(z[i].real) or not np.isfinite(z[i].imag):
            return False
        total += z[i]
        scale += abs(z[i])
    # first power sum: sum of the roots of eps lambda^(2m+1) + lambda^(2m) + ... is -1/eps
    if abs(total + 1.0 / eps) > 1e-9 * scale:
        return False
    # real roots exactly real (polished on the real axis), the others in conjugate pairs
    for i in range(n):
        rel = abs(z[i].imag) / abs(z[i])
        if rel <= REAL_TOL:
            x = complex(z[i].real, 0.0)
            k = 0
            best = np.inf
            for j in range(m):
                d = abs(x.real * x.real + w2[j])
                if d < best:
                    best = d
                    k = j
            for _ in range(3):
                g, dg = _g(x.real, 0.0, k, w2, r, eps)
                x = complex(x.real - _div(g, dg).real, 0.0)
            z[i] = x
        elif rel <= REAL_AMBIGUOUS:
            return False
    for i in range(n):
        if z[i].imag == 0.0:
            continue
        found = 0
        for l in range(n):
            if l != i and abs(z[l] - z[i].conjugate()) <= 1e-8 * abs(z[i]):
                found += 1
        if found != 1:
            return False
    for i in range(n):
        for l in range(i + 1, n):
            if abs(z[i] - z[l]) <= 1e-8 * max(abs(z[i]), abs(z[l])):
                return False
    return True


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _pairs(lam, conv, K, nb, zu, have, omega, w2, r, eps, z):
    """Every root without Aberth where no root is near the real axis but the residual's: modes
    1..K from the Newton attempt (``lam``, ``conv``), modes K+1..m and the residual's real root
    by Newton from the neighbouring point's roots (``zu[nb]`` if ``have[nb]``) or the undamped
    poles and -1/eps. Writes the m upper roots and the real one into ``z`` (m + 1,) and returns
    True if all converged, the m are clearly complex and distinct, and the first power sum
    ``2 sum Re z_j + z_m = -1/eps`` holds: then, the polynomial being real of degree 2m + 1,
    these and their conjugates are all its roots."""
    m = w2.size
    nbok = nb >= 0 and have[nb]
    for j in range(m):
        if j < K:
            x = lam[j]
            if not conv[j]:
                return False
        else:
            x0 = zu[nb, j] if nbok else complex(0.0, omega[j])
            x, done = _newton(x0, j, w2, r, eps)
            if not done:
                return False
            if x.imag < 0:
                x = x.conjugate()
        if not x.imag > REAL_AMBIGUOUS * abs(x):
            return False
        z[j] = x
    x0 = zu[nb, m].real if nbok else -1.0 / eps
    x, done = _newton(complex(x0, 0.0), m - 1, w2, r, eps)
    if not done:
        return False
    z[m] = x
    total = x.real + 1.0 / eps
    scale = abs(x.real)
    for j in range(m):
        total += 2.0 * z[j].real
        scale += 2.0 * abs(z[j])
        for l in range(j + 1, m):
            if abs(z[j] - z[l]) <= 1e-8 * max(abs(z[j]), abs(z[l])):
                return False
    return abs(total) <= 1e-9 * scale


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _track(z, K, g2, w2, mu, cut, a, b, over, ovl, q, work, own):
    """maps.track for one point: greedy overlap matching of modes 1..K to the candidates among
    the roots ``z`` (one of each complex pair, b > 0, and every real root, |z| < cut), the
    overdamped twin rule, NaN where no candidate is left. Writes a, b, over, ovl (K,)."""
    n = z.size
    for c in range(n):
        _overlaps(z[c], g2, w2, mu, q)
        okc = (z[c].imag == 0.0 or z[c].imag > 0.0) and abs(z[c]) < cut
        bestv = -np.inf
        owner = 0
        for r in range(K):
            if q[r] > bestv:          # argmax over the K modes (first maximum)
                bestv = q[r]
                owner = r
            work[r, c] = np.float64(q[r]) if okc else -np.inf
        own[c] = owner
    cols = np.full(K, -1, dtype=np.int64)
    used = np.zeros(n, dtype=np.bool_)
    for _ in range(K):
        bestv = -np.inf
        br = -1
        bc = -1
        for r in range(K):
            for c in range(n):
                if work[r, c] > bestv:
                    bestv = work[r, c]
                    br = r
                    bc = c
        if br < 0:
            break
        cols[br] = bc
        ovl[br] = bestv
        used[bc] = True
        for c in range(n):
            work[br, c] = -np.inf
        for r in range(K):
            work[r, bc] = -np.inf
    for r in range(K):
        c = cols[r]
        if c < 0:
            a[r] = np.nan
            b[r] = np.nan
            over[r] = False
            ovl[r] = 0.0
            continue
        isr = z[c].imag == 0.0
        a[r] = z[c].real
        b[r] = 0.0 if isr else abs(z[c].imag)
        over[r] = isr
        if isr:
            # the twin real root (unassigned, real, in the band, most like this mode)
            for c2 in range(n):
                if (not used[c2] and z[c2].imag == 0.0 and abs(z[c2]) < cut and own[c2] == r
                        and z[c2].real > a[r]):
                    a[r] = z[c2].real


@numba.njit(cache=True, nogil=True, error_model="numpy")
def map_position(omega, B, L, c, rl, rb, mu, cut, accept, kl, ka, K, a, b, over, ovl, status):
    """One position's map over the gain grid ``kl`` x ``ka`` (raveled with k_A fastest).

    ``omega``, ``B``, ``L`` (m,) of the reduced model, ``c`` N m/V, ``rl``, ``rb`` its residual
    flexibilities and ``mu`` its residual mass norm (floats), ``cut`` = omega_(m+1),
    ``accept`` the overlap a Newton root needs in its own mode.
    Writes ``a``, ``b``, ``over``, ``ovl`` (N, K) and ``status`` (N,): NEWTON, ABERTH or LAPACK
    (the caller solves those points and overwrites their rows)."""
    m = omega.size
    GA = ka.size
    w2 = omega * omega
    g2 = np.empty(m, dtype=np.float32)
    for j in range(m):
        g2[j] = np.float32((c * B[j]) ** 2)
    mu32 = np.float32(mu)
    acc32 = np.float32(accept)     # numpy compares the float32 overlaps with float32(accept)
    r = np.empty(m)
    lam = np.empty(m, dtype=np.complex128)
    conv = np.zeros(m, dtype=np.bool_)
    zu = np.empty((kl.size * GA, m + 1), dtype=np.complex128)   # every root (PAIRS points)
    have = np.zeros(kl.size * GA, dtype=np.bool_)
    z2 = np.empty(m + 1, dtype=np.complex128)
    q = np.empty(m, dtype=np.float32)
    n_all = 2 * m + 1
    z = np.empty(n_all, dtype=np.complex128)
    work = np.empty((K, n_all))
    own = np.empty(n_all, dtype=np.int64)
    zlast = np.empty(n_all, dtype=np.complex128)
    last = -1                   # the last point solved by Aberth (its roots are in zlast)
    for n in range(kl.size * GA):
        iL = n // GA
        iA = n - iL * GA
        kL = kl[iL]
        kA = ka[iA]
        if kL == 0.0 and kA == 0.0:
            for k in range(K):
                a[n, k] = 0.0
                b[n, k] = omega[k]
                over[n, k] = False
                ovl[n, k] = 1.0
            status[n] = NEWTON
            continue
        for j in range(m):
            r[j] = (c * B[j]) * (kL * L[j] + kA * B[j])
        eps = c * (kL * rl + kA * rb)
        # the guess: the neighbouring gain point just solved (k_A - 1 step, or k_L - 1 step at
        # k_A = 0), extrapolated linearly along k_A where the two points before are Newton's
        nb = n - 1 if iA > 0 else n - GA
        line = iA >= 2 and status[n - 1] == NEWTON and status[n - 2] == NEWTON
        ok = True
        for k in range(K):
            if nb < 0 or status[nb] == LAPACK:
                x0 = complex(0.0, omega[k])
            elif line:
                x0 = complex(2.0 * a[nb, k] - a[nb - 1, k], 2.0 * b[nb, k] - b[nb - 1, k])
            else:
                x0 = complex(a[nb, k], b[nb, k])
            if not (np.isfinite(x0.real) and np.isfinite(x0.imag)):
                x0 = complex(0.0, omega[k])
            x, done = _newton(x0, k, w2, r, eps)
            if x.imag < 0:
                x = x.conjugate()
            lam[k] = x
            conv[k] = done
            if not (done and x.imag > 1e-6 * abs(x) and abs(x) < cut):
                ok = False
        if ok:
            for k in range(K):
                _overlaps(lam[k], g2, w2, mu32, q)
                best = -np.inf
                arg = 0
                for j in range(m):
                    if q[j] > best:
                        best = q[j]
                        arg = j
                if arg != k or q[k] < acc32:
                    ok = False
                    break
                ovl[n, k] = np.float64(q[k])
        if ok:
            for k in range(K):
                a[n, k] = lam[k].real
                b[n, k] = lam[k].imag
                over[n, k] = False
            status[n] = NEWTON
            continue
        # every root. Guesses: the roots of the neighbouring gain point if it was solved this
        # way, else the Newton attempt (or the undamped poles) and their conjugates, the
        # undamped poles above mode K and the residual's relaxation -1/eps; nudged so the set
        # is not conjugate-symmetric (a symmetric set cannot split a pair onto the real axis)
        if eps == 0.0:
            status[n] = LAPACK
            continue
        if _pairs(lam, conv, K, nb, zu, have, omega, w2, r, eps, z2):
            zu[n, :] = z2
            have[n] = True
            _track(z2, K, g2, w2, mu32, cut, a[n], b[n], over[n], ovl[n], q, work, own)
            status[n] = PAIRS
            continue
        if last == nb and nb >= 0:
            for i in range(n_all):
                z[i] = zlast[i] * complex(1.0, 1e-7)
        else:
            for j in range(m):
                if j < K:
                    x0 = lam[j]
                    if not (np.isfinite(x0.real) and np.isfinite(x0.imag)) or abs(x0) >= cut:
                        x0 = complex(0.0, omega[j])
                else:
                    x0 = complex(0.0, omega[j])
                s = abs(x0)
                z[2 * j] = complex(x0.real + 1e-3 * s, abs(x0.imag) + 2e-3 * s)
                z[2 * j + 1] = complex(x0.real - 2e-3 * s, -abs(x0.imag) - 1e-3 * s)
            z[2 * m] = -1.0 / eps
        if not _aberth(z, w2, r, eps, omega):
            status[n] = LAPACK
            continue
        _track(z, K, g2, w2, mu32, cut, a[n], b[n], over[n], ovl[n], q, work, own)
        status[n] = ABERTH
        zlast[:] = z
        last = n


# --- The joint design's slew voltage (flexsim.analysis.design.joint.slew_peak_voltage) ---------
@numba.njit(cache=True, nogil=True, error_model="numpy")
def slew_peaks(er, ei, gr, gi, static, u, n_load, Wr, Wi, out):
    """``out[i] = max_n |static[i] u[n] + Re(W[i] . y[n])|`` for the responses of the
    closed-loop eigenmodes to the sampled load ``u`` (T,): ``y_j[n+1] = e_j y_j[n] + g_j u[n]``
    from ``y_j[0] = 0`` (the exact step with the load held; ``e = er + i ei``, ``g = gr + i gi``,
    ``W = Wr + i Wi`` (p, modes)), and ``static`` (p,) the quasi-static roots' part per unit
    load. One pass over the samples in real arithmetic, no (modes, T) array.

    ``u`` is zero from sample ``n_load`` on (the free decay after the slew). From there the
    scan ends once no later sample can reach the peaks found: every 16 samples, the bound
    ``sum_j |W_ij| |y_j|`` on all later ``|s_i|`` (times ``max(1, |e_j|)`` to the power of the
    samples left, and 1e-9 above the round-off of the sums) is compared with ``out[i]``. So the
    result is the full scan's, bit for bit."""
    nm = er.size
    p = Wr.shape[0]
    yr = np.zeros(nm)
    yi = np.zeros(nm)
    wabs = np.sqrt(Wr * Wr + Wi * Wi)
    rho = 1.0
    for j in range(nm):
        rho = max(rho, np.sqrt(er[j] * er[j] + ei[j] * ei[j]))
    grow = rho ** max(u.size - n_load, 0) * (1.0 + 1e-9)
    for i in range(p):
        out[i] = 0.0
    for n in range(u.size):
        if n >= n_load and (n - n_load) % 16 == 0:
            done = True
            for i in range(p):
                bound = 0.0
                for j in range(nm):
                    bound += wabs[i, j] * np.sqrt(yr[j] * yr[j] + yi[j] * yi[j])
                if bound * grow >= out[i]:
                    done = False
                    break
            if done:
                break
        un = u[n]
        for i in range(p):
            s = static[i] * un
            for j in range(nm):
                s += Wr[i, j] * yr[j] - Wi[i, j] * yi[j]
            if abs(s) > out[i]:
                out[i] = abs(s)
        for j in range(nm):
            r = er[j] * yr[j] - ei[j] * yi[j] + gr[j] * un
            yi[j] = ei[j] * yr[j] + er[j] * yi[j] + gi[j] * un
            yr[j] = r
