"""The sampled sensing chain of the experiment: true beam -> the signals the controllers get.

At every sample (``sensing.sample_rate_hz``, 100 Hz by default, section 5.2):

1. ShapeTape reads the zone curvatures (noise, bias, quantisation; :mod:`.shapetape`);
2. the frame crosses the half-duplex serial link (``sensing.delay_s``; :mod:`.delay`);
3. the shape is rebuilt by (B.3)-(B.5) at the patch edges and the tip (:func:`.shapetape.rebuild`);
4. the least-squares FIR differentiator turns the patch signals ``w(e) - w(s)``, ``phi(e) -
   phi(s)``, the tip ``w`` and the encoder's hub angle into rates (:mod:`.differentiator`);
5. the Butterworth low-pass smooths the rates (:mod:`.filters`).

The controllers get :class:`controllers.Signals` built from the result (A signal ``a_rad_s``, L
signal ``l_m_s``, encoder hub angle and its filtered rate), held until the next sample (ZOH).

The true beam enters as the tangent angle ``psi`` (rad, hub frame) at the zone edges. For the
MuJoCo chain, whose bending is concentrated in hinges, :func:`chain_tangent_angle` spreads each
hinge's angle over the stretch of beam it stands for (``flexsim.chain.hinge_regions``) in
proportion to the bending compliance, so a zone reads the rotation of the hinges inside it plus
the shares of those at its edges.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from controllers.base import Signals

from ..config import Config
from .actuation import encoder
from .delay import TransportDelay
from .differentiator import FIRDifferentiator
from .filters import ButterworthLowPass
from .shapetape import ShapeTape, equal_zones


def chain_tangent_angle(regions_m: np.ndarray, hinge_angles_rad: np.ndarray, s_m,
                        compliance=None) -> np.ndarray:
    """Tangent angle (q,) rad at arc lengths ``s_m`` (q,) of a hinge chain.

    ``regions_m`` (N, 2): the beam stretch ``[lo_j, hi_j]`` hinge j stands for;
    ``hinge_angles_rad`` (N,): the hinge angles (root first). Each hinge's angle is spread over
    its stretch in proportion to the bending compliance ``int dx/EI`` (the curvature ``M/EI`` of
    a locally constant moment), ``psi(s) = sum_j q_j [C(clip(s, lo_j, hi_j)) - C(lo_j)] /
    [C(hi_j) - C(lo_j)]``; ``compliance`` = ``(x_m, c)`` from :func:`flexsim.link.compliance_profile`, or None
    for a uniform section (spread by length)."""
    lo, hi = regions_m[:, 0], regions_m[:, 1]
    s = np.clip(np.asarray(s_m, float)[:, None], lo[None], hi[None])
    if compliance is None:
        frac = (s - lo[None]) / (hi - lo)[None]
    else:
        x, c = compliance
        c_lo, c_hi = np.interp(lo, x, c), np.interp(hi, x, c)
        frac = (np.interp(s, x, c) - c_lo[None]) / (c_hi - c_lo)[None]
    return frac @ np.asarray(hinge_angles_rad, float)


@dataclass(frozen=True)
class Reading:
    """What the chain produced at one sample (hub frame, SI).

    ``curvature_per_m`` (zones,) the frame used (delayed); ``tip_w_m`` rebuilt tip deflection;
    ``patch_dw_m``, ``patch_dphi_rad`` (p,) rebuilt ``w(e) - w(s)``, ``phi(e) - phi(s)``;
    ``tip_rate_m_s`` filtered tip rate; ``hub_angle_rad`` encoder reading; ``signals`` what the
    controllers are given."""

    curvature_per_m: np.ndarray
    tip_w_m: float
    patch_dw_m: np.ndarray
    patch_dphi_rad: np.ndarray
    tip_rate_m_s: float
    hub_angle_rad: float
    signals: Signals


class SensorChain:
    """Steps 1-5 above for ``cfg`` (sections ``[sensing]``, ``[actuation]`` for the encoder)."""

    def __init__(self, cfg: Config):
        s = cfg.sensing
        self.period_s = 1.0 / s.sample_rate_hz
        self.tape = ShapeTape(equal_zones(cfg.beam.length_m, s.zones), s.curvature_noise_per_m,
                              s.curvature_bias_per_m, s.curvature_quantum_per_m, s.seed)
        iv = np.array(cfg.patch_intervals(), float).reshape(-1, 2)
        self.n_patches = len(iv)
        self.query_m = np.concatenate([iv[:, 0], iv[:, 1], [cfg.beam.length_m]])
        n_ch = 2 * self.n_patches + 2  # dw, dphi per patch, tip w, hub angle
        self.delay = TransportDelay(s.delay_s, self.period_s, self.tape.n_zones)
        self.diff = FIRDifferentiator(s.differentiator_taps, s.differentiator_order,
                                      self.period_s, n_ch)
        self.filter = (ButterworthLowPass(s.filter_cutoff_hz, s.sample_rate_hz, s.filter_order, n_ch)
                       if s.filter_order > 0 else None)
        self.encoder_rad = math.radians(cfg.actuation.encoder_resolution_deg)

    @property
    def edges_m(self) -> np.ndarray:
        """Zone edges (zones + 1,), m: where the true tangent angle is needed."""
        return self.tape.edges_m

    def sample(self, tangent_angle_rad, hub_angle_rad: float, hub_ref_rad: float) -> Reading:
        """One sample from the true tangent angles at :attr:`edges_m` and the true hub angle."""
        kappa = self.delay.step(self.tape.read(tangent_angle_rad))
        shape = self.tape.rebuild(kappa, self.query_m)
        p = self.n_patches
        dw = shape.w_m[p:2 * p] - shape.w_m[:p]
        dphi = shape.phi_rad[p:2 * p] - shape.phi_rad[:p]
        theta = float(encoder(hub_angle_rad, self.encoder_rad))
        rates = self.diff.step(np.concatenate([dw, dphi, [shape.w_m[-1], theta]]))
        if self.filter is not None:
            rates = self.filter.step(rates)
        signals = Signals(hub_angle_rad=theta, hub_rate_rad_s=float(rates[-1]),
                          hub_ref_rad=float(hub_ref_rad), a_rad_s=rates[p:2 * p].copy(),
                          l_m_s=rates[:p].copy())
        return Reading(kappa, float(shape.w_m[-1]), dw, dphi, float(rates[-2]), theta, signals)
