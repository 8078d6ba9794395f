"""Beyond the thesis: positions and gains of several patches chosen together.

The thesis places three patches one at a time, each for one mode, from single-patch maps. Here
the three are designed jointly on the clamped, hub-locked link (Eq. 2.52) with all patches
loading it: maximise the slowest decay rate of modes 1-3, ``max(a_1, a_2, a_3)`` made as negative
as possible, subject to

- stability (3.3) of modes 1..n_modes: ``a_k < -ROUNDOFF``;
- no chatter (3.4): ``b_k < (1 + chatter_tol) omega_k`` for modes 1..n_modes;
- the voltage limit: the peak of ``|V_i(t)|`` over the default slew <= ``pzt.max_voltage_v``.

Peak voltage estimate (:func:`slew_peak_voltage`): the linearised link in the hub frame with the
hub following the configured profile exactly, ``M d'' + C d' + K d = -A theta_d''(t)`` (2.32
without the theta'^2 terms, which are ~1e-3 of omega_1^2 for this slew), in the reduced model of
:mod:`flexsim.analysis.design.maps`, integrated exactly per closed-loop eigenmode with the acceleration
held over 2 ms steps. ``V_i = -(k_L,i l_i + k_A,i b_i)^T d'`` (2.47). The hub PD's tracking
error and the static residual's response to the hub load are neglected (both feed only slow terms).

The search is Nelder-Mead on the nine numbers (three starts in m, rounded to 1 mm, six gains scaled by
``gain_max``), from the configuration's own layout (Table 4.2 by default) and from the best
single-patch designs of modes 1-3 found on the map; infeasible points get a penalty that grows
with the violation so the simplex is led back. The reduced model sees modes up to omega_(m+1)
only, so candidates that improve on the best checked design are also checked on every mode of
the FE model (~50 ms), and a growing one is penalised like any other violation.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize
from scipy.signal import lfilter
from threadpoolctl import threadpool_limits

from ... import fe
from ...config import Config, Patch
from ...run import maneuver
from . import maps

VOLTAGE_STEP_S = 2e-3
POSITION_STEP_M = 1e-3
# Round-off floor of the full check's real parts: with k_L = 0, where the exact answer is <= 0,
# values up to +7.5e-12 1/s were seen (Table 4.2 layout and gains; state matrix norm ~6e8); 1e-8.
FULL_NOISE_1_S = 1e-8
CHECK_STEP = 0.01       # relative improvement that triggers the full checks during the search
PENDING_CHECKS = 10     # smaller improvements fully checked at the end, best first

@dataclass(frozen=True)
class JointDesign:
    """A multi-patch design and its judgement. Arrays: ``starts_m``, ``k_L`` (V s/m), ``k_A``
    (V s/rad), ``peak_voltage_v`` (p,); ``a``, ``b``, ``omega`` (n_modes,) in 1/s and rad/s."""

    starts_m: np.ndarray
    k_L: np.ndarray
    k_A: np.ndarray
    a: np.ndarray
    b: np.ndarray
    omega: np.ndarray
    peak_voltage_v: np.ndarray
    max_voltage_v: float
    chatter_tol: float
    band_max_real: float = -np.inf       # largest real part of every reduced-model eigenvalue
    full_max_real: float | None = None   # the same over every mode of the FE model
    # The full check's round-off on this layout: its largest real part with the L gains zeroed,
    # where (2.44) makes the exact answer <= 0, so any positive value there is round-off.
    full_roundoff: float | None = None
    full_max_real_freq: float | None = None   # |Im lambda| (rad/s) of that eigenvalue

    @property
    def slowest_decay(self) -> float:
        """max(a_1, a_2, a_3), 1/s: the objective (more negative is better)."""
        return float(np.max(self.a[:3]))

    @property
    def stable(self) -> bool:
        """(3.3) for the judged modes, and no eigenvalue of the reduced model inside its band
        (modes beyond n_modes included) growing: an L-type patch can destabilise mode 11."""
        return bool(np.all(self.a < -maps.ROUNDOFF_RAD_S)
                    and self.band_max_real <= maps.ROUNDOFF_RAD_S)

    @property
    def chatter_free(self) -> bool:
        return bool(np.all(self.b < (1.0 + self.chatter_tol) * self.omega))

    @property
    def full_grows(self) -> bool | None:
        """Whether the full FE model has an eigenvalue growing beyond round-off (None when not
        checked): real part above twice the k_L = 0 value and above FULL_NOISE_1_S."""
        if self.full_max_real is None:
            return None
        noise = 0.0 if self.full_roundoff is None else 2.0 * self.full_roundoff
        return self.full_max_real > max(noise, FULL_NOISE_1_S)

    @property
    def within_voltage(self) -> bool:
        return bool(np.all(self.peak_voltage_v <= self.max_voltage_v))

    @property
    def feasible(self) -> bool:
        return (self.stable and self.chatter_free and self.within_voltage
                and not self.full_grows)

    def patches(self) -> list[Patch]:
        return [Patch(start_m=float(s), k_L=float(kl), k_A=float(ka))
                for s, kl, ka in zip(self.starts_m, self.k_L, self.k_A)]

    def as_dict(self) -> dict:
        return {
            "patches": [{"start_m": float(s), "k_L": float(kl), "k_A": float(ka)}
                        for s, kl, ka in zip(self.starts_m, self.k_L, self.k_A)],
            "a": self.a.tolist(), "b": self.b.tolist(), "omega": self.omega.tolist(),
            "slowest_decay_modes_1_3": self.slowest_decay,
            "peak_voltage_v": self.peak_voltage_v.tolist(), "max_voltage_v": self.max_voltage_v,
            "stable": self.stable, "chatter_free": self.chatter_free,
            "within_voltage": self.within_voltage, "feasible": self.feasible,
            "chatter_tol": self.chatter_tol, "band_max_real": self.band_max_real,
            "full_max_real": self.full_max_real, "full_roundoff": self.full_roundoff,
            "full_max_real_freq": self.full_max_real_freq, "full_grows": self.full_grows,
        }


def slew_peak_voltage(cfg: Config, mp: maps.ModalPatches, k_L, k_A,
                      step_s: float = VOLTAGE_STEP_S) -> np.ndarray:
    """Peak |V_i| (V, shape (p,)) over ``cfg``'s slew and ``cfg.sim.duration_s``; see the module
    docstring. ``mp`` must be the reduced model (with residual) of the same patches."""
    k_L = np.asarray(k_L, float).reshape(1, -1)
    k_A = np.asarray(k_A, float).reshape(1, -1)
    m = mp.m
    if not np.any(k_L) and not np.any(k_A):
        return np.zeros(k_L.shape[1])
    A = maps.state_matrices(mp, k_L, k_A)[0]
    f = np.zeros(A.shape[0])
    f[m:2 * m] = -mp.hub
    profile = maneuver.build(cfg)
    duration = max(cfg.sim.duration_s, profile.end_s)
    t = np.arange(0.0, duration + step_s, step_s)
    u = profile.accel(t)
    lam, W = np.linalg.eig(A)
    beta = np.linalg.solve(W, f.astype(complex))
    y = np.empty((lam.size, t.size), dtype=complex)
    for j in range(lam.size):
        if abs(lam[j]) >= mp.omega_cut:
            # Outside the reduced model's band (the residual's own root, which may even be a
            # spurious positive one when E is indefinite): its response to the slow hub load is
            # quasi-static, y = -beta u / lambda.
            y[j] = -beta[j] * u / lam[j]
            continue
        e = np.exp(lam[j] * step_s)
        z = lam[j] * step_s
        gain = beta[j] * (step_s if abs(z) < 1e-8 else (e - 1.0) / lam[j])
        y[j] = lfilter([0.0, gain], [1.0, -e], u)
    s = (W[2 * m:, :] @ y).real if mp.has_residual else None
    if s is None:   # no residual: the signal is H^T q'
        H = mp.L * k_L + mp.B * k_A
        s = H.T @ (W[m:2 * m, :] @ y).real
    return np.abs(s).max(axis=1)


def _reduced(c: Config, starts_m: np.ndarray, retained: int | None, cache: dict | None):
    """The FE model of layout ``c`` and its reduced model to ``retained`` modes (every mode if
    None), from ``cache`` when it holds this layout. Neither depends on the gains (only the
    patch positions enter the mesh, mass, stiffness and selectors), so an optimiser that moves
    the gains on the same 1 mm layout reuses one assembly and one eigen-solve."""
    key = (tuple(float(s) for s in starts_m), retained)
    if cache is not None and key in cache:
        return cache[key]
    model = (cache[key[0], "model"] if cache is not None and (key[0], "model") in cache
             else fe.assemble(c))
    mp = maps.modal_patches(model, model.n_dof if retained is None else retained)
    if cache is not None:
        cache[key[0], "model"] = model
        cache[key] = (model, mp)
    return model, mp


def evaluate(cfg: Config, starts_m, k_L, k_A, n_modes: int = 10, retained: int = 12,
             chatter_tol: float = 0.0, voltage: bool = True,
             full_check: bool = False, roundoff: bool = True,
             cache: dict | None = None) -> JointDesign:
    """Judge one multi-patch design on ``cfg``'s link (mesh conforming to every patch).

    The peak voltage is infinite when the reduced model has a growing eigenvalue (the slew
    response grows without bound). ``full_check``: also the largest real part over every
    eigenvalue of the full FE model (``full_max_real``, the check of the reduction, which sees
    the modes above its band) and, if ``roundoff``, the same with k_L = 0 (``full_roundoff``:
    exact answer <= 0, so it measures the round-off). ``cache``: a dict (kept by the caller)
    in which the FE and reduced models are kept per layout (see :func:`_reduced`)."""
    starts_m = np.asarray(starts_m, float)
    k_L, k_A = np.asarray(k_L, float), np.asarray(k_A, float)
    c = cfg.with_patches([Patch(start_m=float(s), k_L=float(kl), k_A=float(ka))
                          for s, kl, ka in zip(starts_m, k_L, k_A)])
    model, mp = _reduced(c, starts_m, retained, cache)
    t = maps.tracked_modes(mp, k_L[None], k_A[None], n_modes)
    lam = np.linalg.eigvals(maps.state_matrices(mp, k_L[None], k_A[None])[0])
    band = float(lam.real[np.abs(lam) < mp.omega_cut].max())
    stable_band = band <= maps.ROUNDOFF_RAD_S
    peak = (slew_peak_voltage(c, mp, k_L, k_A) if voltage and stable_band
            else np.full(starts_m.size, np.inf if voltage else np.nan))
    full = noise = freq = None
    if full_check:
        full_mp = _reduced(c, starts_m, None, cache)[1]
        lf = _full_eigenvalues(full_mp, k_L, k_A)
        top = lf[np.argmax(lf.real)]
        full, freq = float(top.real), float(abs(top.imag))
        if roundoff:
            noise = float(_full_eigenvalues(full_mp, np.zeros_like(k_L), k_A).real.max())
    return JointDesign(starts_m, k_L, k_A, t.a[0], t.b[0], mp.omega[:t.a.shape[1]], peak,
                       cfg.pzt.max_voltage_v, chatter_tol, band, full, noise, freq)


def _full_eigenvalues(mp: maps.ModalPatches, k_L, k_A) -> np.ndarray:
    """Every eigenvalue of the FE model (all 2n modal states, no reduction): the modal state
    matrix of :func:`maps.state_matrices` with every mode retained (``mp`` reduced to every
    mode). Scaled by omega rather than by the mass matrix, it has ~1e-10 1/s round-off where the
    first-order pencil of :func:`flexsim.fe.eigen.state_matrices` shows ~1e-4 (|lambda|max ~ 1e9
    there)."""
    A = maps.state_matrices(mp, np.asarray(k_L, float)[None], np.asarray(k_A, float)[None])[0]
    return np.linalg.eigvals(A)


def _layout_violation(cfg: Config, starts: np.ndarray) -> float:
    """Metres by which sorted starts overlap or leave the beam (0 when the layout is valid)."""
    lp, last = cfg.pzt.length_m, cfg.beam.length_m - cfg.pzt.length_m
    s = np.sort(starts)
    v = np.sum(np.maximum(0.0, -s)) + np.sum(np.maximum(0.0, s - last))
    return float(v + np.sum(np.maximum(0.0, lp - np.diff(s))))


def _penalised(d: JointDesign) -> float:
    """The objective plus a penalty that is >= 1 for an infeasible design and grows with the
    violation (1/s of instability, relative frequency rise, relative voltage excess)."""
    pen = 0.0
    if not d.stable:
        worst = max(float(np.nanmax(d.a)), d.band_max_real)
        pen += 1.0 + 10.0 * max(worst, 0.0)
    rise = float(np.nanmax(d.b / d.omega - 1.0 - d.chatter_tol))
    if not d.chatter_free:
        pen += 1.0 + 10.0 * max(rise, 0.0)
    v = d.peak_voltage_v
    if not np.isnan(v).any() and not d.within_voltage:
        pen += 1.0 + min(float(np.max(v / d.max_voltage_v - 1.0)), 10.0)
    if d.full_grows:
        pen += 1.0 + 10.0 * d.full_max_real
    return d.slowest_decay + pen


def optimise(cfg: Config, starts: list[tuple], gain_max: float = 1e4, n_modes: int = 10,
             retained: int = 12, chatter_tol: float = 0.0, max_evals: int = 300,
             progress=None) -> tuple[JointDesign, int]:
    """Best design found by Nelder-Mead from each of ``starts`` ((starts_m, k_L, k_A) triples of
    length-p sequences). Returns the best feasible design (or the least infeasible one) and the
    number of evaluations. A design counts as feasible only if, beyond the reduced model's
    checks, no eigenvalue of the full FE model grows (``full_grows`` False); that check (and the
    voltage) runs on candidates that improve on the best checked design by ``CHECK_STEP``, and at
    the end on the best ``PENDING_CHECKS`` smaller improvements. ``progress``: optional callable
    invoked once per evaluation."""
    p = len(starts[0][0])
    last = cfg.beam.length_m - cfg.pzt.length_m
    count = 0
    least, least_val = None, np.inf        # least infeasible design seen (if none is feasible)
    checked, checked_val = None, np.inf   # best design that passed every check
    pending = []                           # reduced-feasible improvements not yet fully checked

    def unpack(x):
        # Starts on a 1 mm grid: no bonding is finer, and a gap of a few micrometres between
        # patches would put a micro-element (stiffness ~ 1/l^3) in the conforming mesh.
        s = np.round(np.clip(x[:p], 0.0, last) / POSITION_STEP_M) * POSITION_STEP_M
        return (s, np.clip(x[p:2 * p], 0.0, 1.0) * gain_max,
                np.clip(x[2 * p:], 0.0, 1.0) * gain_max)

    cache = {}   # FE and reduced models per 1 mm layout: the gains move without re-assembly

    def full(args):
        return evaluate(cfg, *args, n_modes, retained, chatter_tol, full_check=True,
                        roundoff=False, cache=cache)

    def fun(x):
        nonlocal count, least, least_val, checked, checked_val
        count += 1
        if progress:
            progress()
        s, kl, ka = unpack(x)
        bad = _layout_violation(cfg, s)
        if bad > 0:
            return 10.0 + bad
        order = np.argsort(s)
        args = (s[order], kl[order], ka[order])
        d = evaluate(cfg, *args, n_modes, retained, chatter_tol, voltage=False, cache=cache)
        val = _penalised(d)
        if val < least_val:
            least, least_val = d, val
        if val < min(checked_val, 0.0):
            # Feasible by the reduced eigenvalues and better than the best checked design. The
            # dearer checks (slew voltage, every mode of the FE model: an L-type gain can make a
            # mesh-scale mode far above the reduced band grow) run when it improves on that
            # design by CHECK_STEP; smaller steps wait in ``pending`` for the end.
            if checked is None or val < checked_val - CHECK_STEP * abs(checked_val):
                d = full(args)
                val = _penalised(d)
                if d.feasible and val < checked_val:
                    checked, checked_val = d, val
            else:
                pending.append((val, args))
        return val

    with threadpool_limits(1):   # tiny LAPACK problems: see maps.design_map
        for s0, kl0, ka0 in starts:
            _search(fun, s0, kl0, ka0, p, gain_max, max_evals)
        pending.sort(key=lambda c: c[0])
        for val, args in pending[:PENDING_CHECKS]:
            if val >= checked_val:
                break
            d = full(args)
            if d.feasible:
                checked = d
                break
        best = checked if checked is not None else least
        if best is not None:
            best = evaluate(cfg, best.starts_m, best.k_L, best.k_A, n_modes, retained,
                            chatter_tol, full_check=True, cache=cache)
    return best, count


def _search(fun, s0, kl0, ka0, p: int, gain_max: float, max_evals: int) -> None:
    """One Nelder-Mead run from (s0, kl0, ka0); steps 5 cm in position, 0.1 gain_max in gains."""
    x0 = np.concatenate([np.asarray(s0, float), np.asarray(kl0, float) / gain_max,
                         np.asarray(ka0, float) / gain_max])
    simplex = np.vstack([x0] + [x0 + np.eye(x0.size)[i] * (0.05 if i < p else 0.1)
                                for i in range(x0.size)])
    minimize(fun, x0, method="Nelder-Mead",
             options={"initial_simplex": simplex, "maxfev": max_evals, "xatol": 1e-4,
                      "fatol": 1e-6})


def starts_from_map(dm: maps.DesignMap, cfg: Config, region=None) -> tuple | None:
    """Three non-overlapping single-patch optima: for modes 1, 2, 3 in turn, the position (not
    overlapping those already taken) and gains with the fastest decay of that mode in ``region``
    (P, G_L, G_A) (default the map's feasible region). None if any mode has no candidate."""
    region = dm.feasible if region is None else region
    lp = cfg.pzt.length_m
    taken, kls, kas = [], [], []
    for mode in (1, 2, 3):
        cands = []
        for i, x in enumerate(dm.positions_m):
            if any(abs(x - t) < lp for t in taken):
                continue
            b = dm.best(i, mode, region[i])
            if b is not None:
                cands.append((b["a"], x, b))
        if not cands:
            return None
        _, x, b = min(cands, key=lambda c: c[0])
        taken.append(x)
        kls.append(b["k_L"])
        kas.append(b["k_A"])
    return taken, kls, kas
