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
hinge's angle over the stretch of beam it stands for (:func:`flexsim.chain.hinge_regions`) in
proportion to the bending compliance, so a zone reads the rotation of the hinges inside it plus
the shares of those at its edges.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from controllers.base import Signals

from ..actuation import Amplifier, encoder
from ..config import Config
from .delay import TransportDelay
from .differentiator import FIRDifferentiator
from .filters import ButterworthLowPass
from .shapetape import ShapeTape, equal_zones


def compliance_profile(cfg: Config) -> tuple[np.ndarray, np.ndarray]:
    """Cumulative bending compliance ``C(x) = int_0^x dx / EI`` (rad/(N m)) of the link, as
    breakpoints ``x_m`` and values ``c`` (piecewise linear between them; EI of
    :mod:`flexsim.section`, the patch-covered one on the patches)."""
    from ..section import bare_section, patch_section

    bare = bare_section(cfg).ei_nm2
    covered = patch_section(cfg).ei_nm2 if cfg.patches else bare
    iv = cfg.patch_intervals()
    x = np.unique(np.concatenate([[0.0, cfg.beam.length_m], np.ravel(iv) if iv else []]))
    mid = 0.5 * (x[:-1] + x[1:])
    on = np.zeros(len(mid), bool)
    for a, b in iv:
        on |= (mid > a) & (mid < b)
    flex = np.where(on, 1.0 / covered, 1.0 / bare)
    return x, np.concatenate([[0.0], np.cumsum(flex * np.diff(x))])


def chain_tangent_angle(regions_m: np.ndarray, hinge_angles_rad: np.ndarray, s_m,
                        compliance=None) -> np.ndarray:
    """Tangent angle (q,) rad at arc lengths ``s_m`` (q,) of a hinge chain.

    ``regions_m`` (N, 2): the beam stretch ``[lo_j, hi_j]`` hinge j stands for;
    ``hinge_angles_rad`` (N,): the hinge angles (root first). Each hinge's angle is spread over
    its stretch in proportion to the bending compliance ``int dx/EI`` (the curvature ``M/EI`` of
    a locally constant moment), ``psi(s) = sum_j q_j [C(clip(s, lo_j, hi_j)) - C(lo_j)] /
    [C(hi_j) - C(lo_j)]``; ``compliance`` = ``(x_m, c)`` from :func:`compliance_profile`, or None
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




def experiment_config(cfg: Config) -> Config:
    """The experiment's link and slew (section 5.2): ``maneuver.rise_time_s =
    actuation.slew_time_s`` (22 s), the run lengthened by as much, so the time left after the
    slew is unchanged, and the link damped as :func:`experiment_damping_ratio` says."""
    from dataclasses import replace

    extra = cfg.actuation.slew_time_s - cfg.maneuver.rise_time_s
    return replace(cfg, maneuver=replace(cfg.maneuver, rise_time_s=cfg.actuation.slew_time_s),
                   sim=replace(cfg.sim, duration_s=max(cfg.sim.duration_s + extra,
                                                       cfg.actuation.slew_time_s)),
                   beam=replace(cfg.beam, structural_damping_ratio=experiment_damping_ratio(cfg)))


def experiment_damping_ratio(cfg: Config) -> float:
    """Mode-1 damping ratio of the experiment's link, identified from section 5.3: under hub
    control alone its vibration "died out after 22 seconds". Read as a fall by
    ``actuation.hub_only_decay_factor`` in ``actuation.hub_only_decay_s``, and (the hub PD's own
    decay time is ~1350 s here) all of it structural: ``zeta_1 = ln(factor) / (omega_1 t)``.
    ``hub_only_decay_s = 0`` keeps ``beam.structural_damping_ratio``."""
    a = cfg.actuation
    if a.hub_only_decay_s == 0.0:
        return cfg.beam.structural_damping_ratio
    from .. import fe

    omega_1 = float(fe.clamped_frequencies(cfg, 1)[0])
    return math.log(a.hub_only_decay_factor) / (omega_1 * a.hub_only_decay_s)


class ExperimentLoop:
    """The sampled-data loop on the MuJoCo chain, the hook :func:`flexsim.mj_sim.run` calls.

    Every physics step ``control(t, data)`` returns the hub actuator's ``ctrl`` and the PZT
    voltages. At each sample instant (every ``1/sample_rate_hz``; taken at the first physics step
    at or after it, so a period that is not a whole number of steps jitters by up to one step;
    the default 10 ms is 10 steps of 1 ms) the :class:`SensorChain` reads
    the chain and the PZT ``law`` (a :class:`controllers.PztFeedback`) computes the voltage
    commands, held to the next sample (ZOH); between samples the amplifier
    (:class:`flexsim.actuation.Amplifier`: +-max_voltage_v, first-order bandwidth) follows them.

    Hub servo. The hub keeps the chain's ``position`` actuator (PD 2.39, velocity term implicit):
    a 100 Hz sampled velocity loop with k_v = 49.85 N m s/rad is unstable on any hub inertia below
    k_v T / 2 = 0.25 kg m^2 (ours: 0.01 + the link), so the experiment's hub loop cannot have
    been one (docs/experiment.md). The encoder enters the position term: at each sample the
    reference becomes ``theta_d + (theta - theta_enc)``, so the proportional action is
    ``k_p (theta_d - theta_enc)`` at the sample instants. The actuator's force is limited to
    the motor's hub torque ``N k_t I_max`` (:class:`flexsim.actuation.HubMotor`).

    The MuJoCo model must be driven with a zero-gain law (``internal_law``): the A and L parts
    act only through the sensed signals here. ``attach`` is called once the model is built.
    """

    def __init__(self, cfg: Config, law, profile):
        from controllers import PztFeedback

        from ..actuation import HubMotor
        from .. import chain

        self.cfg, self.law, self.profile = cfg, law, profile
        self.sensors = SensorChain(cfg)
        a = cfg.actuation
        self.motor = HubMotor(a.motor_torque_constant_nm_per_a, a.motor_rotor_inertia_kg_m2,
                              a.motor_electrical_time_constant_s, a.motor_viscous_nms_per_rad,
                              a.gear_ratio, a.motor_current_limit_a)
        self.amplifier = None
        self.internal_law = PztFeedback(law.name, np.zeros(law.n_patches),
                                        np.zeros(law.n_patches), law.v_max)
        self._regions = chain.hinge_regions(chain.segment_nodes(cfg))
        self._compliance = compliance_profile(cfg)
        self._next_t = 0.0
        self._hub_ctrl = 0.0
        self._command = np.zeros(law.n_patches)
        self._log: dict[str, list] = {k: [] for k in (
            "t_s", "curvature_per_m", "true_curvature_per_m", "tip_w_m", "tip_rate_m_s",
            "hub_angle_rad", "hub_rate_rad_s", "a_rad_s", "l_m_s", "command_v")}

    def attach(self, model, signals, hub_qpos: int) -> None:
        """Wire into the compiled model (``signals``: its :class:`flexsim.chain.ChainSignals`,
        ``hub_qpos``: the hub joint's qpos address): PZT velocity terms off, hub torque limited."""
        self._hinge_qpos = np.asarray(signals.hinge_qpos)
        self._hub_qpos = int(hub_qpos)
        self._h = float(model.opt.timestep)
        for aid in signals.pzt_actuator_ids:
            model.actuator_biasprm[aid, 2] = 0.0
        if signals.hub_actuator_id >= 0:
            lim = self.motor.torque_limit_nm
            model.actuator_forcelimited[signals.hub_actuator_id] = 1
            model.actuator_forcerange[signals.hub_actuator_id] = [-lim, lim]
        self.amplifier = Amplifier(self.law.v_max, self.cfg.actuation.amplifier_bandwidth_hz,
                                   self.law.n_patches)

    def control(self, t: float, data) -> tuple[float, np.ndarray]:
        """(hub ctrl in rad, PZT voltages (p,) in V) to apply over the step starting at ``t``."""
        if t >= self._next_t - 1e-9 * self.sensors.period_s:
            self._sample(t, data)
            self._next_t += self.sensors.period_s
        return self._hub_ctrl, self.amplifier.step(self._command, self._h)

    def _sample(self, t: float, data) -> None:
        edges = self.sensors.edges_m
        psi = chain_tangent_angle(self._regions, data.qpos[self._hinge_qpos], edges,
                                  self._compliance)
        theta = float(data.qpos[self._hub_qpos])
        ref = float(self.profile.angle(t))
        r = self.sensors.sample(psi, theta, ref)
        self._command = np.asarray(self.law.output(r.signals), float)
        self._hub_ctrl = ref + (theta - r.hub_angle_rad)
        log = self._log
        log["t_s"].append(t)
        log["curvature_per_m"].append(r.curvature_per_m)
        log["true_curvature_per_m"].append(np.diff(psi) / np.diff(edges))
        log["tip_w_m"].append(r.tip_w_m)
        log["tip_rate_m_s"].append(r.tip_rate_m_s)
        log["hub_angle_rad"].append(r.hub_angle_rad)
        log["hub_rate_rad_s"].append(r.signals.hub_rate_rad_s)
        log["a_rad_s"].append(r.signals.a_rad_s)
        log["l_m_s"].append(r.signals.l_m_s)
        log["command_v"].append(self._command)

    def series(self) -> dict[str, np.ndarray]:
        """The sensed series at the sample instants: ``t_s`` (S,), ``curvature_per_m`` and
        ``true_curvature_per_m`` (S, zones) (the frame used, delayed, and the true one now),
        ``tip_w_m``, ``tip_rate_m_s``, ``hub_angle_rad`` (encoder), ``hub_rate_rad_s`` (S,),
        ``a_rad_s``, ``l_m_s``, ``command_v`` (S, p)."""
        return {k: np.asarray(v, float) for k, v in self._log.items()}
