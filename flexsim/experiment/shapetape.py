"""ShapeTape model: bend curvature of sensing zones, and the planar shape rebuilt from it.

Sensing zones ``[s_i, s_{i+1}]`` (arc length from the hub, m; the thesis's 7 zones by default,
section 5.2) each report one bend curvature. A fibre loop integrates bending over its zone, so the
zone reads the *mean* curvature

    kappa_i = (psi(s_{i+1}) - psi(s_i)) / (s_{i+1} - s_i)            (1/m)

with ``psi(s)`` the tangent angle of the centreline in the hub frame (rad, x along the undeformed
link, y the bending direction). Twist is zero (App. B: loads through the shear centre), so the
binormal is the constant hub z axis and the Frenet frame stays in the x-y plane.

Rebuilding (App. B). With curvature constant over a zone, (B.3) and (B.4) integrate exactly: the
tangent t and normal n turn by ``kappa_i (s - s_i)``, a rotation. (B.5) then gives the chord

    r(s) - r(s_i) = int t ds = delta * sinc(a) * (cos(a) t_i + sin(a) n_i),
    delta = s - s_i,  a = kappa_i delta / 2,  sinc(a) = sin(a)/a,

the exact circular arc. The root is clamped to the hub: ``r(0) = 0``, ``t(0) = x``. The nodal
displacement is ``w(s) = r_y(s)`` and the nodal angle ``phi(s) = psi(s)`` (the yaw minus the hub
angle of App. B). ``w`` at arc length ``s`` matches the FE ``w(x)`` at ``x = s`` to second order in
the deflection (the link is inextensible).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def equal_zones(length_m: float, n_zones: int) -> np.ndarray:
    """Zone edges (n_zones + 1,), m: ``n_zones`` equal zones over ``[0, length_m]``."""
    if n_zones < 1:
        raise ValueError(f"n_zones = {n_zones!r}: must be an integer >= 1")
    if not length_m > 0:
        raise ValueError(f"length_m = {length_m!r}: must be > 0")
    return length_m * np.arange(n_zones + 1) / n_zones


def _check_edges(edges_m) -> np.ndarray:
    e = np.asarray(edges_m, float)
    if e.ndim != 1 or len(e) < 2 or e[0] != 0.0 or np.any(np.diff(e) <= 0):
        raise ValueError(f"zone edges {e!r}: must start at 0 and increase strictly")
    return e


def zone_curvature(edges_m, tangent_angle_rad) -> np.ndarray:
    """True mean curvature of each zone, (..., n_zones) 1/m, from the tangent angles at the zone
    edges ``tangent_angle_rad`` (..., n_zones + 1) (hub frame, rad; ``psi(0) = 0`` when clamped)."""
    e = _check_edges(edges_m)
    psi = np.asarray(tangent_angle_rad, float)
    return np.diff(psi, axis=-1) / np.diff(e)


@dataclass(frozen=True)
class Shape:
    """A rebuilt shape at query arc lengths: each array (..., q), hub frame.

    ``x_m`` along the undeformed link, ``w_m`` transverse displacement, ``phi_rad`` nodal angle."""

    x_m: np.ndarray
    w_m: np.ndarray
    phi_rad: np.ndarray


def rebuild(edges_m, curvature_per_m, s_m) -> Shape:
    """Integrate (B.3)-(B.5) over zones of constant curvature; evaluate at arc lengths ``s_m``.

    ``curvature_per_m``: (..., n_zones) zone curvatures; ``s_m``: (q,) arc lengths in
    ``[0, edges_m[-1]]``. Exact for any curve whose curvature is constant on each zone.
    """
    e = _check_edges(edges_m)
    kappa = np.asarray(curvature_per_m, float)
    if kappa.shape[-1] != len(e) - 1:
        raise ValueError(f"curvature has {kappa.shape[-1]} zones, edges give {len(e) - 1}")
    s = np.asarray(s_m, float)
    if np.any(s < 0) or np.any(s > e[-1] * (1 + 1e-12)):
        raise ValueError(f"s_m outside the tape [0, {e[-1]}] m")
    length = np.diff(e)
    # Tangent angle and position at every zone edge, starting from the clamped root.
    turn = kappa * length
    psi_e = np.concatenate([np.zeros(kappa.shape[:-1] + (1,)), np.cumsum(turn, axis=-1)], -1)
    cx, cy = _chord(psi_e[..., :-1], kappa, length)
    zero = np.zeros(kappa.shape[:-1] + (1,))
    x_e = np.concatenate([zero, np.cumsum(cx, axis=-1)], -1)
    y_e = np.concatenate([zero, np.cumsum(cy, axis=-1)], -1)
    # Partial zone up to each query point.
    z = np.clip(np.searchsorted(e, s, side="right") - 1, 0, len(length) - 1)
    delta = s - e[z]
    k = kappa[..., z]
    px, py = _chord(psi_e[..., z], k, delta)
    return Shape(x_m=x_e[..., z] + px, w_m=y_e[..., z] + py, phi_rad=psi_e[..., z] + k * delta)


def _chord(psi0, kappa, delta):
    """Chord of an arc of constant curvature: start angle psi0, length delta (broadcast)."""
    a = 0.5 * kappa * delta
    scale = delta * np.sinc(a / np.pi)  # np.sinc(x) = sin(pi x) / (pi x)
    return scale * np.cos(psi0 + a), scale * np.sin(psi0 + a)


class ShapeTape:
    """The sensor: zone curvatures with a fixed bias per zone, white noise and quantisation.

    ``edges_m`` (n+1,) zone edges; ``noise_std_per_m`` std of the white noise added to each
    reading (1/m); ``bias_std_per_m`` std of each zone's constant bias, drawn once per run (1/m);
    ``quantum_per_m`` the output resolution (1/m, 0: none); ``seed`` makes a run repeatable.
    """

    def __init__(self, edges_m, noise_std_per_m: float = 0.0, bias_std_per_m: float = 0.0,
                 quantum_per_m: float = 0.0, seed: int = 0):
        self.edges_m = _check_edges(edges_m)
        for name, v in [("noise_std_per_m", noise_std_per_m),
                        ("bias_std_per_m", bias_std_per_m), ("quantum_per_m", quantum_per_m)]:
            if not (np.isfinite(v) and v >= 0):
                raise ValueError(f"{name} = {v!r}: must be a finite number >= 0")
        self.noise_std_per_m = float(noise_std_per_m)
        self.quantum_per_m = float(quantum_per_m)
        self._rng = np.random.default_rng(seed)
        self.bias_per_m = self._rng.normal(0.0, 1.0, self.n_zones) * bias_std_per_m

    @property
    def n_zones(self) -> int:
        return len(self.edges_m) - 1

    def read(self, tangent_angle_rad) -> np.ndarray:
        """One frame: measured curvatures (n_zones,) 1/m from the true tangent angles at the zone
        edges (n_zones + 1,) rad."""
        k = zone_curvature(self.edges_m, tangent_angle_rad) + self.bias_per_m
        if self.noise_std_per_m:
            k = k + self._rng.normal(0.0, self.noise_std_per_m, self.n_zones)
        if self.quantum_per_m:
            k = self.quantum_per_m * np.round(k / self.quantum_per_m)
        return k

    def rebuild(self, curvature_per_m, s_m) -> Shape:
        """:func:`rebuild` on this tape's zones."""
        return rebuild(self.edges_m, curvature_per_m, s_m)
