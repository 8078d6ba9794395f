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
only, so candidates that improve on the best checked design are also checked on a model of
``SCREEN_MODES`` modes (the screen: it sees the mesh-scale mode an L-type gain makes grow), and
a growing one is penalised like any other violation; the design returned is judged on every
mode of the FE model, and if it grows there the search is run again with that full check in
place of the screen. The search from the configured layout needs no map, so ``flexsim design``
runs it in a forked process while the map is computed (:func:`search_first`); the searches
then go on from its state, with the same result as one after the other here.
"""

from __future__ import annotations

import multiprocessing
import signal
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, replace

import numpy as np
from scipy.optimize import minimize
from threadpoolctl import threadpool_limits

from ... import fe
from ...config import Config, Patch
from ...run import maneuver
from . import _newton, maps

VOLTAGE_STEP_S = 2e-3
POSITION_STEP_M = 1e-3
# Round-off floor of the full check's real parts: with k_L = 0, where the exact answer is <= 0,
# values up to +7.5e-12 1/s were seen (Table 4.2 layout and gains; state matrix norm ~6e8); 1e-8.
FULL_NOISE_1_S = 1e-8
CHECK_STEP = 0.01       # relative improvement that triggers the full checks during the search
PENDING_CHECKS = 10     # smaller improvements fully checked at the end, best first
# The search's checks look at this many modes (plus the static residual), not at every mode of
# the FE model: an eigen solve of 131 states instead of 2 n_dof = 328. What they must see is
# the mesh-scale mode an L-type gain makes grow: on the default link, mode 49 of 164
# (1.33e4 rad/s) in 90 of the 97 full checks of the default search; omega_64 = 2.0e4 rad/s.
SCREEN_MODES = 64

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
    # Outside the reduced model's band (the residual's own root, which may even be a spurious
    # positive one when E is indefinite) the response to the slow hub load is quasi-static,
    # y = -beta u / lambda; inside it, the exact step of each eigenmode with u held.
    quasi = np.abs(lam) >= mp.omega_cut
    e = np.exp(np.where(quasi, 0.0, lam) * step_s)   # (unused, and may overflow, where quasi)
    tiny = np.abs(lam * step_s) < 1e-8
    safe = np.where(quasi | tiny, 1.0, lam)
    g = np.where(quasi, -beta / np.where(quasi, lam, 1.0),
                 np.where(tiny, beta * step_s, beta * (e - 1.0) / safe))
    if mp.has_residual:
        out = W[2 * m:, :]
    else:   # no residual: the signal is H^T q'
        out = (mp.L * k_L + mp.B * k_A).T @ W[m:2 * m, :]
    # A real A has its complex roots in exact conjugate pairs (LAPACK), with conjugate
    # eigenvectors, and the pair's two responses are conjugate: step one root of each in-band
    # pair (b > 0) and count it twice, and the real roots once.
    dyn = ~quasi & (lam.imag >= 0.0)
    w = out[:, dyn] * np.where(lam.imag[dyn] > 0.0, 2.0, 1.0)
    static = (out[:, quasi] @ g[quasi]).real
    loaded = np.nonzero(u)[0]
    n_load = int(loaded[-1]) + 1 if loaded.size else 0   # the free decay after the slew from here
    peak = np.empty(out.shape[0])
    c = np.ascontiguousarray
    _newton.slew_peaks(c(e[dyn].real), c(e[dyn].imag), c(g[dyn].real), c(g[dyn].imag), static,
                       u, n_load, c(w.real), c(w.imag), peak)
    return peak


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
             cache: dict | None = None, full_modes: int | None = None) -> JointDesign:
    """Judge one multi-patch design on ``cfg``'s link (mesh conforming to every patch).

    The peak voltage is infinite when the reduced model has a growing eigenvalue (the slew
    response grows without bound). ``full_check``: also the largest real part over every
    eigenvalue of the full FE model (``full_max_real``, the check of the reduction, which sees
    the modes above its band) and, if ``roundoff``, the same with k_L = 0 (``full_roundoff``:
    exact answer <= 0, so it measures the round-off). ``cache``: a dict (kept by the caller)
    in which the FE and reduced models are kept per layout (see :func:`_reduced`).
    ``full_modes``: the search's screen instead of the full check (see :func:`optimise`): the
    largest real part over the band of the model reduced to ``full_modes`` modes (plus the
    residual) in ``full_max_real``."""
    return with_checks(*_judged(cfg, starts_m, k_L, k_A, n_modes, retained, chatter_tol, cache),
                       voltage, full_check, roundoff, cache, full_modes)


def _judged(cfg: Config, starts_m, k_L, k_A, n_modes: int, retained: int, chatter_tol: float,
            cache: dict | None) -> tuple[JointDesign, Config, maps.ModalPatches]:
    """:func:`evaluate` without its voltage and full checks (``peak_voltage_v`` NaN), the
    configuration of the design's layout and its reduced model."""
    starts_m = np.asarray(starts_m, float)
    k_L, k_A = np.asarray(k_L, float), np.asarray(k_A, float)
    c = cfg.with_patches([Patch(start_m=float(s), k_L=float(kl), k_A=float(ka))
                          for s, kl, ka in zip(starts_m, k_L, k_A)])
    mp = _reduced(c, starts_m, retained, cache)[1]
    t, lam = maps.tracked_eigenvalues(mp, k_L[None], k_A[None], n_modes)
    band = float(lam[0].real[np.abs(lam[0]) < mp.omega_cut].max())
    d = JointDesign(starts_m, k_L, k_A, t.a[0], t.b[0], mp.omega[:t.a.shape[1]],
                    np.full(starts_m.size, np.nan), cfg.pzt.max_voltage_v, chatter_tol, band)
    return d, c, mp


def with_checks(d: JointDesign, c: Config, mp: maps.ModalPatches, voltage: bool = True,
                full_check: bool = False, roundoff: bool = True, cache: dict | None = None,
                full_modes: int | None = None) -> JointDesign:
    """``d`` (judged on the reduced model ``mp``, its layout's configuration ``c``: what
    :func:`_judged` returns) with the voltage and full checks of :func:`evaluate` added: the
    search runs them on a design it has already judged, without judging it again."""
    k_L, k_A = d.k_L, d.k_A
    stable_band = d.band_max_real <= maps.ROUNDOFF_RAD_S
    if voltage:
        peak = (slew_peak_voltage(c, mp, k_L, k_A) if stable_band
                else np.full(d.starts_m.size, np.inf))
        d = replace(d, peak_voltage_v=peak)
    if full_check:
        full_mp = _reduced(c, d.starts_m, full_modes, cache)[1]
        lf = _full_eigenvalues(full_mp, k_L, k_A)
        if full_mp.has_residual:   # the screen: its band only (the residual's roots lie above)
            lf = lf[np.abs(lf) < full_mp.omega_cut]
        top = lf[np.argmax(lf.real)]
        noise = (float(_full_eigenvalues(full_mp, np.zeros_like(k_L), k_A).real.max())
                 if roundoff else None)
        d = replace(d, full_max_real=float(top.real), full_roundoff=noise,
                    full_max_real_freq=float(abs(top.imag)))
    return d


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
             progress=None, screen: int | None = SCREEN_MODES,
             first: Search | None = None) -> tuple[JointDesign, int]:
    """Best design found by Nelder-Mead from each of ``starts`` ((starts_m, k_L, k_A) triples of
    length-p sequences). Returns the best feasible design (or the least infeasible one) and the
    number of evaluations. A design counts as feasible only if, beyond the reduced model's
    checks, no eigenvalue of the full FE model grows (``full_grows`` False); that check (and the
    voltage) runs on candidates that improve on the best checked design by ``CHECK_STEP``, and at
    the end on the best ``PENDING_CHECKS`` smaller improvements. ``progress``: optional callable
    invoked once per evaluation.

    ``screen``: during the search those checks look at the model reduced to ``screen`` modes
    (plus the residual) instead of every mode of the FE model (``None``); the design returned is
    always judged on every mode, and should it fail there the search is run again with the full
    check, so the screen changes the cost, never what counts as feasible.

    ``first``: the finished search from ``starts[0]`` (:func:`search_first`, run while the map
    was computed); the searches go on from its state exactly as if run here."""
    settings = (cfg, gain_max, n_modes, retained, chatter_tol, max_evals, screen)
    if first is not None and (first.cfg, first.gain_max, first.n_modes, first.retained,
                              first.chatter_tol, first.max_evals, first.screen) != settings:
        raise ValueError("first: a search started with other settings than these")
    state = first if first is not None else Search(*settings)
    state.progress = progress
    with threadpool_limits(1):   # tiny LAPACK problems: see maps.design_map
        for start in starts[state.done:]:
            state.run(start)
        best = state.finish()
    if screen is not None and state.checked is not None and not best.feasible:
        # A mode above the screen's band grows: search again, checking every mode.
        again, n = optimise(cfg, starts, gain_max, n_modes, retained, chatter_tol, max_evals,
                            progress, screen=None)
        return again, state.count + n
    return best, state.count


class Search:
    """The state the Nelder-Mead runs of :func:`optimise` share, one start after another: the
    evaluations counted, the least infeasible design seen, the best design that passed every
    check and the smaller improvements waiting for theirs. Picklable without its layout cache
    (which only saves work), so a start can be searched in another process."""

    def __init__(self, cfg: Config, gain_max: float, n_modes: int, retained: int,
                 chatter_tol: float, max_evals: int, screen: int | None):
        self.cfg, self.gain_max, self.n_modes, self.retained = cfg, gain_max, n_modes, retained
        self.chatter_tol, self.max_evals, self.screen = chatter_tol, max_evals, screen
        self.progress = None
        self.done = 0                          # starts searched
        self.count = 0
        self.least, self.least_val = None, np.inf        # least infeasible design seen
        self.checked, self.checked_val = None, np.inf    # best design that passed every check
        self.pending = []        # reduced-feasible improvements not yet fully checked
        self.cache = {}   # FE and reduced models per 1 mm layout: the gains move without re-assembly

    def __getstate__(self):
        return {**self.__dict__, "cache": {}, "progress": None}

    def run(self, start) -> None:
        s0, kl0, ka0 = start
        _search(self.fun, s0, kl0, ka0, len(s0), self.gain_max, self.max_evals)
        self.done += 1

    def unpack(self, x):
        # Starts on a 1 mm grid: no bonding is finer, and a gap of a few micrometres between
        # patches would put a micro-element (stiffness ~ 1/l^3) in the conforming mesh.
        p = x.size // 3
        last = self.cfg.beam.length_m - self.cfg.pzt.length_m
        s = np.round(np.clip(x[:p], 0.0, last) / POSITION_STEP_M) * POSITION_STEP_M
        return (s, np.clip(x[p:2 * p], 0.0, 1.0) * self.gain_max,
                np.clip(x[2 * p:], 0.0, 1.0) * self.gain_max)

    def evaluate(self, args, **kw) -> JointDesign:
        return evaluate(self.cfg, *args, self.n_modes, self.retained, self.chatter_tol,
                        cache=self.cache, **kw)

    def full(self, args, judged: tuple | None = None) -> JointDesign:
        """The voltage and full (or screened) checks of the design ``args``, on top of its
        reduced-model judgement ``judged`` (:func:`_judged`) where the caller has it."""
        if judged is None:
            judged = _judged(self.cfg, *args, self.n_modes, self.retained, self.chatter_tol,
                             self.cache)
        return with_checks(*judged, full_check=True, roundoff=False, cache=self.cache,
                           full_modes=self.screen)

    def fun(self, x) -> float:
        self.count += 1
        if self.progress:
            self.progress()
        s, kl, ka = self.unpack(x)
        bad = _layout_violation(self.cfg, s)
        if bad > 0:
            return 10.0 + bad
        order = np.argsort(s)
        args = (s[order], kl[order], ka[order])
        judged = _judged(self.cfg, *args, self.n_modes, self.retained, self.chatter_tol,
                         self.cache)
        d = judged[0]
        val = _penalised(d)
        if val < self.least_val:
            self.least, self.least_val = d, val
        if val < min(self.checked_val, 0.0):
            # Feasible by the reduced eigenvalues and better than the best checked design. The
            # dearer checks (slew voltage, every mode of the FE model: an L-type gain can make a
            # mesh-scale mode far above the reduced band grow) run when it improves on that
            # design by CHECK_STEP; smaller steps wait in ``pending`` for the end.
            if self.checked is None or val < self.checked_val - CHECK_STEP * abs(self.checked_val):
                d = self.full(args, judged)
                val = _penalised(d)
                if d.feasible and val < self.checked_val:
                    self.checked, self.checked_val = d, val
            else:
                self.pending.append((val, args))
        return val

    def finish(self) -> JointDesign | None:
        """The pending checks, then the best design judged on every mode of the FE model."""
        self.pending.sort(key=lambda c: c[0])
        for val, args in self.pending[:PENDING_CHECKS]:
            if val >= self.checked_val:
                break
            d = self.full(args)
            if d.feasible:
                self.checked = d
                break
        best = self.checked if self.checked is not None else self.least
        if best is not None:
            best = self.evaluate((best.starts_m, best.k_L, best.k_A), full_check=True)
        return best


def _quiet_child() -> None:
    """The forked search leaves Ctrl-C to the command (which ends it: :meth:`_Background.stop`)
    and dies quietly on SIGTERM, instead of inheriting the command's handlers and printing a
    traceback of its own."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)


def _search_first(state: Search, start) -> Search:
    with threadpool_limits(1):
        state.run(start)
    return state


def search_first(cfg: Config, start, gain_max: float = 1e4, n_modes: int = 10,
                 retained: int = 12, chatter_tol: float = 0.0, max_evals: int = 300,
                 screen: int | None = SCREEN_MODES):
    """Start :func:`optimise`'s search from ``start`` in a forked process (it needs no map, so it
    runs while the map is computed): a handle whose result is its :class:`Search`, to pass to
    :func:`optimise` as ``first`` (``result()``; ``stop()`` ends it unused). None where processes
    cannot be forked (then optimise searches every start itself)."""
    if "fork" not in multiprocessing.get_all_start_methods():
        return None
    state = Search(cfg, gain_max, n_modes, retained, chatter_tol, max_evals, screen)
    return _Background(state, start)


class _Background:
    """:func:`search_first`'s process: ``result()`` waits for its :class:`Search`; ``stop()``
    ends it (a design command that fails or is interrupted before the joint design)."""

    def __init__(self, state: Search, start):
        self._pool = ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("fork"),
                                         initializer=_quiet_child)
        self._future = self._pool.submit(_search_first, state, start)

    def result(self) -> Search:
        try:
            out = self._future.result()
        except BaseException:   # interrupted while waiting: end the search, do not wait for it
            self.stop()
            raise
        self._pool.shutdown(wait=True)
        return out

    def stop(self) -> None:
        for proc in list(getattr(self._pool, "_processes", {}).values()):
            proc.terminate()
        self._pool.shutdown(wait=True, cancel_futures=True)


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
