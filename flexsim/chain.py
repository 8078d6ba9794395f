"""The MuJoCo link: a chain of rigid bodies on hinges, built as MJCF with dm_control.mjcf.

Frames and units. The world z axis is the hub axis. In the hub frame (body ``hub``) the undeformed
link lies along +x from the hub axis (x = 0) to the free end (x = ``beam.length_m``); it bends in
the x-y plane (thickness along y, width along z). Angles in rad, lengths in m, SI throughout.

Model (names are a contract; others drive this model):

- body ``hub`` with joint ``hub`` (hinge about z) and its own inertia ``hub.inertia_kg_m2``;
  actuator ``hub``: a MuJoCo ``position`` actuator, ``kp = hub.kp_nm_per_rad``,
  ``kv = hub.kv_nms_per_rad``, ``ctrl`` = desired hub angle (rad). It is the PD law (2.39)
  ``u = kp (theta_d - theta) - kv theta'``; its velocity term is integrated implicitly by
  ``implicitfast``.
- bodies ``seg1`` .. ``segN`` (N = ``sim.bodies``), joints ``hinge1`` .. ``hingeN`` about z;
  ``hinge1`` is the root (hub to seg1, at x = 0), ``hinge{j}`` sits at node j-1. Node positions
  ``x_0 = 0 < ... < x_N = L``; every patch edge is the midpoint of a segment
  (``chain.layout = "midpoints"``, the default: each hinge stands wholly inside or wholly
  outside a patch) or a node (``"nodes"``); see :func:`segment_nodes`.
- tendons and actuators ``pzt1``, ``pzt2``, ... in configuration order. Tendon ``pzt{i}`` is a
  fixed tendon over the hinges of the patch span with coefficients ``w_ij``
  (:func:`patch_weights`): with ``midpoints``, +1 on the hinges inside an interior patch (the
  tendon length is the relative rotation of the segments centred on its edges); with
  ``nodes``, 1 on hinges strictly inside and the patch's share of the compliance (about 0.22)
  on the two edge hinges. Either way the static tip slope and deflection per volt equal FE's. Actuator
  ``pzt{i}``: ``general`` on that tendon, ``gear = c`` (:func:`flexsim.section.moment_constant`,
  Eq. 2.19), ``gainprm[0] = 1``, ``biastype = affine``, ``biasprm = 0 0 0``,
  ``ctrlrange = forcerange = +-pzt.max_voltage_v``. Control and actuator force are the patch
  voltage V; the generalised force is ``c V w_i`` (the chain's form of the virtual work 2.17).
  Setting ``biasprm[2] = -k_A / c`` makes ``V = ctrl - k_A * (tendon velocity)``, an actuator
  velocity term that ``implicitfast`` integrates implicitly (errata), saturated by forcerange.
- sites: ``node0`` .. ``nodeN`` at the nodes (``nodeN`` is the free end), ``tip`` (free end, on
  the centreline), ``pzt{i}_start`` / ``pzt{i}_end`` at the patch edges (mid-segment).
- sensors (``data.sensordata``; read them by name): ``hub_angle`` (jointpos), ``hub_rate``
  (jointvel), ``pzt{i}_a`` (tendonvel: the A signal), ``pzt{i}_rot`` (tendonpos),
  ``pzt{i}_start_vel`` / ``pzt{i}_end_vel`` (framelinvel of the patch edges, hub frame),
  ``tip_pos`` and ``node{j}_pos`` (framepos in the hub frame, 3 values each).

Signals. :class:`ChainSignals` reads the sensors as arrays. The L signal is the hub-frame y
component of ``pzt{i}_end_vel`` minus that of ``pzt{i}_start_vel``: in MuJoCo 4.0.1 a
``framelinvel`` sensor with a reference frame reports the rate of change of the position
expressed in that (rotating) frame, which is what the FE's ``l_i^T d'`` is (tested against
finite differences). Exact for the chain, not linearised.

API:

- ``segment_nodes(cfg) -> (N+1,)`` node positions, m.
- ``chain_params(cfg, tuned=None) -> ChainParams`` (nodes, masses, COMs, inertias, stiffnesses,
  patch weights, tuning residual).
- ``build_mjcf(cfg, tuned=None, locked_hub=False, params=None) -> mjcf.RootElement``.
- ``build_model(cfg, tuned=None, locked_hub=False) -> (mujoco.MjModel, ChainInfo)``.
- ``l_lever_arms(cfg, nodes) -> (p, N)``: the linearised L-signal map from hinge rates.
- ``chain_frequencies(cfg, n_modes, tuned=None) -> (n_modes,)`` rad/s, hub locked, from the
  MuJoCo mass matrix and joint stiffness (:mod:`flexsim.crosscheck`).
- ``ChainSignals(model)``: ``hub_angle(data)``, ``hub_rate(data)``, ``a_signal(data)`` (p,),
  ``l_signal(data)`` (p,), ``tip_deflection(data)`` (hub-frame y of ``tip``, m),
  ``tip_position(data)`` (2,), ``node_positions(data)`` ((N+1, 2), hub frame), ``hinge_qpos``,
  ``hinge_qvel`` index arrays (N,), ``pzt_actuator_ids`` (p,), ``hub_actuator_id`` (-1 when
  locked), ``n_patches``. All read the last forward pass (see the class docstring).

With ``locked_hub=True`` the hub body is welded to the world (no joint ``hub``, no actuator
``hub``, no hub sensors): the clamped link of the FE model, used by the cross-checks.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco  # noqa: E402
from dm_control import mjcf  # noqa: E402

from . import fe  # noqa: E402
from .config import Config, ConfigError  # noqa: E402
from .section import bare_section, moment_constant  # noqa: E402

STEEL_RGBA = (0.62, 0.64, 0.68, 1.0)
PZT_RGBA = (0.95, 0.55, 0.10, 1.0)
HUB_RGBA = (0.20, 0.25, 0.35, 1.0)
HUB_MASS_KG = 1.0  # on its own axis, so it has no effect on the motion; only the inertia counts


# --- geometry and sections ------------------------------------------------------------------


LAYOUTS = ("midpoints", "nodes")


def segment_nodes(cfg: Config, layout: str | None = None) -> np.ndarray:
    """Node (hinge) positions ``x_0 = 0 < ... < x_N = L`` (m), N = ``sim.bodies``.

    ``layout`` (None: ``chain.layout``):

    - ``"nodes"``: every patch edge is a node (the issue's first layout; a patch at the free end gets
      at least two segments, so that a hinge lies inside it). The hinges at a patch's edges
      then stand half for bare steel and half for the patch.
    - ``"midpoints"`` (default): every patch edge strictly inside the link is the MIDPOINT of a segment
      (length ``2a`` centred on it, ``a = min(h/2, half the distance to the neighbouring edge,
      to 0 or to L)``, h = L/N). A hinge stands for the beam between the midpoints of its two
      segments (:func:`hinge_regions`), so every hinge is wholly inside or wholly outside a
      patch and the tendon is +1 on the hinges inside; the 50 mm patch at h = 50 mm gets one
      hinge, at its centre. Its A-type damping matches the converged FE model (docs/chain.md).

    Between the fixed points the segments are equal; their counts are chosen greedily to
    minimise the longest segment. Segments stay near the nominal h; only a patch or a gap
    shorter than h (``midpoints``: shorter than h) gives shorter segments.
    """
    length, n = cfg.beam.length_m, cfg.sim.bodies
    tol = 1e-9 * length
    h = length / n
    layout = cfg.chain.layout if layout is None else layout
    if layout not in LAYOUTS:
        raise ValueError(f"layout = {layout!r}: must be one of {LAYOUTS}")
    edges = _unique([x for iv in cfg.patch_intervals() for x in iv if tol < x < length - tol], tol)
    around = [0.0, *edges, length]
    fixed = [0.0, length]
    for k, x in enumerate(edges, start=1):
        a = min(h / 2, (x - around[k - 1]) / 2, (around[k + 1] - x) / 2)
        fixed += [x - a, x + a] if layout == "midpoints" else [x]
    breaks = _unique(fixed, tol)
    gaps = np.diff(breaks)
    least = np.ones(len(gaps), int)
    if layout == "nodes" and any(abs(e - length) <= tol for _, e in cfg.patch_intervals()):
        least[-1] = 2  # a hinge inside a patch at the free end (see patch_weights)
    if least.sum() > n:
        raise ConfigError(
            f"sim.bodies = {n}: the patch layout (chain.layout = {layout!r}) needs "
            f"{least.sum()} bodies; must be >= {least.sum()}")
    counts = np.maximum(least, np.floor(gaps / h + 1e-9)).astype(int)
    while counts.sum() > n:  # remove from the interval whose segments are shortest
        can = np.nonzero(counts > least)[0]
        counts[can[np.argmin(gaps[can] / counts[can])]] -= 1
    while counts.sum() < n:  # add to the interval whose segments are longest
        counts[np.argmax(gaps / counts)] += 1
    nodes = [0.0]
    for a, b, k in zip(breaks, breaks[1:], counts):
        nodes.extend(a + (b - a) * np.arange(1, k + 1) / k)
    nodes = np.asarray(nodes)
    nodes[-1] = length
    return nodes


def _unique(values, tol: float) -> list[float]:
    """Sorted values with near-duplicates (closer than ``tol``) merged."""
    out: list[float] = []
    for x in sorted(values):
        if not out or x - out[-1] > tol:
            out.append(float(x))
    return out


def _layers(cfg: Config, covered: bool):
    """Layers of the cross-section as (density, width, thickness, y-centre)."""
    b, p = cfg.beam, cfg.pzt
    out = [(b.density_kg_m3, b.width_m, b.thickness_m, 0.0)]
    if covered:
        off = 0.5 * (b.thickness_m + p.thickness_m)
        out.append((p.density_kg_m3, p.width_m, p.thickness_m, off))
        if p.faces == 2:
            out.append((p.density_kg_m3, p.width_m, p.thickness_m, -off))
    return out


def _pieces(cfg: Config, a: float, b: float):
    """Split ``[a, b]`` into pieces ``(u, v, patch index or -1)`` of uniform section."""
    cuts = sorted({a, b, *(x for iv in cfg.patch_intervals() for x in iv if a < x < b)})
    out = []
    for u, v in zip(cuts, cuts[1:]):
        mid = 0.5 * (u + v)
        idx = next((i for i, (s, e) in enumerate(cfg.patch_intervals()) if s < mid < e), -1)
        out.append((u, v, idx))
    return out


@dataclass(frozen=True)
class SegmentInertia:
    """Per segment (N,): mass (kg), COM in the segment frame (x, y) (m), principal moments about
    the COM (Ixx, Iyy, Izz) (kg m^2), the body frame at the segment's hub-side node."""

    mass_kg: np.ndarray
    com_m: np.ndarray       # (N, 2)
    inertia_kg_m2: np.ndarray  # (N, 3)


def segment_inertia(cfg: Config, nodes: np.ndarray) -> SegmentInertia:
    """Mass and rotational inertia of each segment from its real section, integrated piece by piece
    (steel, plus the PZT layers where a patch covers part or all of it)."""
    n = len(nodes) - 1
    mass, com, inertia = np.zeros(n), np.zeros((n, 2)), np.zeros((n, 3))
    for j in range(n):
        a, b = nodes[j], nodes[j + 1]
        parts = []  # (m, xc, yc, Ix_own, Iy_own, Iz_own) of each layer piece about its own centre
        for u, v, idx in _pieces(cfg, a, b):
            for rho, w, t, y in _layers(cfg, idx >= 0):
                m = rho * w * t * (v - u)
                ln = v - u
                parts.append((m, 0.5 * (u + v) - a, y, m * (t**2 + w**2) / 12,
                              m * (ln**2 + w**2) / 12, m * (ln**2 + t**2) / 12))
        p = np.array(parts)
        m_tot = p[:, 0].sum()
        xc, yc = (p[:, 0] * p[:, 1]).sum() / m_tot, (p[:, 0] * p[:, 2]).sum() / m_tot
        dx, dy = p[:, 1] - xc, p[:, 2] - yc
        mass[j] = m_tot
        com[j] = xc, yc
        inertia[j] = ((p[:, 3] + p[:, 0] * dy**2).sum(), (p[:, 4] + p[:, 0] * dx**2).sum(),
                      (p[:, 5] + p[:, 0] * (dx**2 + dy**2)).sum())
    return SegmentInertia(mass, com, inertia)


def _compliance(cfg: Config, a: float, b: float, patch: int | None = None) -> float:
    """``int_a^b dx / EI(x)`` (1/(N m)); with ``patch`` given, only the part inside that patch."""
    from .section import patch_section

    ei_b = bare_section(cfg).ei_nm2
    ei_p = patch_section(cfg).ei_nm2 if cfg.patches else ei_b
    total = 0.0
    for u, v, idx in _pieces(cfg, a, b):
        if patch is None or idx == patch:
            total += (v - u) / (ei_p if idx >= 0 else ei_b)
    return total


def hinge_regions(nodes: np.ndarray) -> np.ndarray:
    """(N, 2): the stretch of beam each hinge stands for, from the midpoint of the segment before
    it (or the hub, x = 0, for the root) to the midpoint of the segment after it."""
    mid = 0.5 * (nodes[:-1] + nodes[1:])
    lo = np.concatenate([[nodes[0]], mid[:-1]])
    return np.stack([lo, mid], axis=1)


def bar_chain_stiffness(cfg: Config, nodes: np.ndarray) -> np.ndarray:
    """Untuned hinge stiffnesses (N,) N m/rad: ``k_j = 1 / int_{region j} dx/EI`` (series average).

    For a uniform beam this is EI over the mean of the two adjacent segment lengths, and 2EI/l_1
    at the root (errata: the root region is half a segment long).
    """
    return np.array([1.0 / _compliance(cfg, a, b) for a, b in hinge_regions(nodes)])


def patch_weights(cfg: Config, nodes: np.ndarray, stiffness: np.ndarray) -> np.ndarray:
    """(p, N) tendon coefficients: patch i's generalised force per volt on hinge j is ``c w_ij``.

    A constant patch moment ``m = c V`` bends the FE beam with curvature ``m/EI`` over the patch
    only, so per unit ``c V`` its static tip slope is ``S = int_patch dx/EI`` and its tip
    deflection ``D = int_patch (L - x) dx/EI``. The chain's static hinge angles are
    ``q_j = c V w_ij / k_j``, its tip slope ``sum_j q_j`` and deflection ``sum_j q_j (L - x_j)``.

    Start from ``w0_ij = k_j int_{region j within patch i} dx/EI`` (:func:`hinge_regions`; the
    last region extended to the free end): hinge j turns by exactly the FE curvature integrated
    over its share of the patch, which matches ``S``, and ``D`` when the hinges sit at the
    centres of their shares (equal segments inside the patch). With the ``midpoints`` layout
    and the patch hinges' bar-chain stiffness (the tuning leaves them alone), ``w0 = 1`` on the
    hinges inside an interior patch and 0 elsewhere; with ``nodes``, the edge hinges get the
    patch's share of their compliance. Then the minimum-norm correction of ``w0`` on the hinges
    at and inside the patch that meets both equations exactly (zero to rounding for an
    interior patch; a patch at the free end has no hinge at its far edge and is corrected:
    with ``midpoints`` at N = 20, w = 4/3 on its one hinge).
    """
    regions = hinge_regions(nodes)
    regions[-1, 1] = nodes[-1]
    x = nodes[:-1]
    length = cfg.beam.length_m
    tol = 1e-12 * length
    w = np.zeros((len(cfg.patches), len(x)))
    for i, (s, e) in enumerate(cfg.patch_intervals()):
        w0 = np.array([stiffness[j] * _compliance(cfg, a, b, patch=i)
                       for j, (a, b) in enumerate(regions)])
        on = np.nonzero((x >= s - tol) & (x <= e + tol) & (w0 != 0))[0]
        A = np.stack([1.0 / stiffness[on], (length - x[on]) / stiffness[on]])
        target = np.array([_compliance(cfg, s, e, patch=i), _moment_compliance(cfg, s, e, i)])
        w[i] = w0
        w[i, on] += np.linalg.pinv(A) @ (target - A @ w0[on])
    return np.where(np.abs(w - 1.0) < 1e-12, 1.0, w)


def patch_hinges(cfg: Config, nodes: np.ndarray) -> np.ndarray:
    """(N,) bool: hinges whose region lies wholly inside a patch. The tuning leaves their
    stiffness at the bar-chain value ``EI_patch / region length``, so their tendon weight stays
    exactly 1 and the patch's local compliance exactly FE's."""
    tol = 1e-12 * cfg.beam.length_m
    return np.array([any(a >= s - tol and b <= e + tol for s, e in cfg.patch_intervals())
                     for a, b in hinge_regions(nodes)], bool)


def _moment_compliance(cfg: Config, s: float, e: float, patch: int) -> float:
    """``int_s^e (L - x) dx / EI(x)`` over patch ``patch`` (m/(N m))."""
    from .section import patch_section

    ei = patch_section(cfg).ei_nm2
    length = cfg.beam.length_m
    return ((length - s) ** 2 - (length - e) ** 2) / (2.0 * ei)


def l_lever_arms(cfg: Config, nodes: np.ndarray) -> np.ndarray:
    """(p, N) linearised L-signal map: ``l_signal ~ l_lever_arms @ hinge_qvel`` near the straight
    link. A point at x on the chain moves in the hub frame with ``sum_{x_j < x} (x - x_j) q_j'``;
    the L signal is that of the patch end (x = e_i) minus that of its start (x = s_i). The patch
    edges are mid-segment points, not nodes (:func:`segment_nodes`). Exact to first order in
    the hinge angles (the sensors, :meth:`ChainSignals.l_signal`, are exact)."""
    x = nodes[:-1]
    return np.array([np.maximum(0.0, e - x) - np.maximum(0.0, s - x)
                     for s, e in cfg.patch_intervals()]).reshape(len(cfg.patches), len(x))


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


def _tuned(cfg: Config, tuned: bool | None) -> bool:
    return cfg.chain.tuned if tuned is None else bool(tuned)


def chain_params(cfg: Config, tuned: bool | None = None, tune_modes: int | None = None,
                 layout: str | None = None) -> ChainParams:
    """Bar-chain parameters of ``cfg``'s link, with the stiffnesses tuned to the FE model
    (:mod:`flexsim.chain_tuning`, ``tune_modes`` defaults to ``chain.tune_modes``) when
    ``tuned`` (None: ``chain.tuned`` of the configuration). ``layout`` (None:
    ``chain.layout``): see :func:`segment_nodes`."""
    tuned = _tuned(cfg, tuned)
    nodes = segment_nodes(cfg, layout)
    inertia = segment_inertia(cfg, nodes)
    k = bar_chain_stiffness(cfg, nodes)
    residual = np.zeros(0)
    if tuned:
        from . import chain_tuning

        k, residual = chain_tuning.tune_stiffness(cfg, nodes, inertia, k, tune_modes,
                                                  frozen=patch_hinges(cfg, nodes))
    return ChainParams(nodes, inertia, k, patch_weights(cfg, nodes, k), tuned, residual)


# --- MJCF -------------------------------------------------------------------------------------


def build_mjcf(cfg: Config, tuned: bool | None = None, locked_hub: bool = False,
               params: ChainParams | None = None) -> mjcf.RootElement:
    """The link as an MJCF tree (see the module docstring for names, frames and units).

    ``tuned``: None takes ``chain.tuned`` from the configuration; ``params`` (from
    :func:`chain_params`) overrides both."""
    par = params if params is not None else chain_params(cfg, tuned)
    b, p = cfg.beam, cfg.pzt
    c = moment_constant(cfg)
    root = mjcf.RootElement(model="flexible_link")
    root.compiler.angle = "radian"
    root.option.timestep = cfg.sim.timestep_s
    root.option.integrator = cfg.chain.integrator
    root.default.geom.contype = 0
    root.default.geom.conaffinity = 0
    root.default.site.size = [0.004]
    root.default.site.rgba = [0.1, 0.6, 0.9, 1.0]

    hub = root.worldbody.add("body", name="hub")
    if not locked_hub:
        hub.add("joint", name="hub", type="hinge", axis=[0, 0, 1], pos=[0, 0, 0])
    j_hub = cfg.hub.inertia_kg_m2
    hub.add("inertial", pos=[0, 0, 0], mass=HUB_MASS_KG, diaginertia=[j_hub, j_hub, j_hub])
    hub.add("geom", name="hub", type="cylinder", size=[0.03, 0.02], rgba=HUB_RGBA, mass=0)

    nodes = par.nodes_m
    intervals = cfg.patch_intervals()
    beta = fe.structural_damping_beta(cfg)  # structural damping C = beta K: hinge damping beta k_j
    parent, x_prev = hub, 0.0
    for j in range(par.n_bodies):
        a, e = nodes[j], nodes[j + 1]
        seg = parent.add("body", name=f"seg{j + 1}", pos=[a - x_prev, 0, 0])
        hinge = dict(stiffness=float(par.stiffness_nm_per_rad[j]), springref=0)
        if beta > 0:
            hinge["damping"] = beta * float(par.stiffness_nm_per_rad[j])
        seg.add("joint", name=f"hinge{j + 1}", type="hinge", axis=[0, 0, 1], pos=[0, 0, 0],
                **hinge)
        com = par.inertia.com_m[j]
        seg.add("inertial", pos=[com[0], com[1], 0], mass=float(par.inertia.mass_kg[j]),
                diaginertia=par.inertia.inertia_kg_m2[j].tolist())
        seg.add("geom", name=f"seg{j + 1}", type="box",
                size=[(e - a) / 2, b.thickness_m / 2, b.width_m / 2],
                pos=[(e - a) / 2, 0, 0], rgba=STEEL_RGBA, mass=0)
        for u, v, idx in _pieces(cfg, a, e):
            if idx < 0:
                continue
            off = 0.5 * (b.thickness_m + p.thickness_m)
            for sign, face in zip((1, -1), ("top", "bottom")[:p.faces]):
                seg.add("geom", name=f"pzt{idx + 1}_seg{j + 1}_{face}", type="box",
                        size=[(v - u) / 2, p.thickness_m / 2, p.width_m / 2],
                        pos=[0.5 * (u + v) - a, sign * off, 0], rgba=PZT_RGBA, mass=0)
        seg.add("site", name=f"node{j}", pos=[0, 0, 0])
        last = j == par.n_bodies - 1
        for i, (s, en) in enumerate(intervals):
            for name, x in (("start", s), ("end", en)):
                if a <= x < e or (last and x == e):
                    seg.add("site", name=f"pzt{i + 1}_{name}", pos=[x - a, 0, 0], rgba=PZT_RGBA)
        if j == par.n_bodies - 1:
            seg.add("site", name=f"node{j + 1}", pos=[e - a, 0, 0])
            seg.add("site", name="tip", pos=[e - a, 0, 0], rgba=[0.9, 0.1, 0.1, 1.0])
        parent, x_prev = seg, a

    if not locked_hub:
        root.actuator.add("position", name="hub", joint="hub", kp=cfg.hub.kp_nm_per_rad,
                          kv=cfg.hub.kv_nms_per_rad)
    vmax = p.max_voltage_v
    for i in range(len(cfg.patches)):
        ten = root.tendon.add("fixed", name=f"pzt{i + 1}")
        for j in np.nonzero(par.patch_weights[i])[0]:
            ten.add("joint", joint=f"hinge{j + 1}", coef=float(par.patch_weights[i, j]))
        root.actuator.add("general", name=f"pzt{i + 1}", tendon=f"pzt{i + 1}", gear=[c],
                          gainprm=[1], biastype="affine", biasprm=[0, 0, 0], ctrllimited=True,
                          ctrlrange=[-vmax, vmax], forcelimited=True, forcerange=[-vmax, vmax])

    if not locked_hub:
        root.sensor.add("jointpos", name="hub_angle", joint="hub")
        root.sensor.add("jointvel", name="hub_rate", joint="hub")
    for i in range(len(cfg.patches)):
        root.sensor.add("tendonvel", name=f"pzt{i + 1}_a", tendon=f"pzt{i + 1}")
        root.sensor.add("tendonpos", name=f"pzt{i + 1}_rot", tendon=f"pzt{i + 1}")
        for edge in ("start", "end"):
            root.sensor.add("framelinvel", name=f"pzt{i + 1}_{edge}_vel", objtype="site",
                            objname=f"pzt{i + 1}_{edge}", reftype="body", refname="hub")
    root.sensor.add("framepos", name="tip_pos", objtype="site", objname="tip",
                    reftype="body", refname="hub")
    for j in range(par.n_bodies + 1):
        root.sensor.add("framepos", name=f"node{j}_pos", objtype="site", objname=f"node{j}",
                        reftype="body", refname="hub")
    return root


@dataclass(frozen=True)
class ChainInfo:
    """What :func:`build_model` built: its parameters and whether the hub is locked."""

    params: ChainParams
    locked_hub: bool
    moment_constant_nm_per_v: float

    @property
    def n_bodies(self) -> int:
        return self.params.n_bodies

    @property
    def tuned(self) -> bool:
        return self.params.tuned


def build_model(cfg: Config, tuned: bool | None = None, locked_hub: bool = False,
                params: ChainParams | None = None):
    """Compile the link: returns ``(mujoco.MjModel, ChainInfo)``."""
    par = params if params is not None else chain_params(cfg, tuned)
    root = build_mjcf(cfg, tuned, locked_hub, par)
    model = mujoco.MjModel.from_xml_string(root.to_xml_string())
    return model, ChainInfo(par, locked_hub, moment_constant(cfg))


def chain_frequencies(cfg: Config, n_modes: int, tuned: bool | None = None) -> np.ndarray:
    """First ``n_modes`` natural frequencies (rad/s) of the chain at rest, hub locked, from
    MuJoCo's mass matrix (``mj_fullM``) and joint stiffness."""
    from .crosscheck import mass_matrix_frequencies

    model, _ = build_model(cfg, tuned, locked_hub=True)
    return mass_matrix_frequencies(model, n_modes)


# --- signals ----------------------------------------------------------------------------------


class ChainSignals:
    """Reads the model's signals from ``data`` as NumPy arrays (hub frame, SI).

    ``model``: a model built by :func:`build_model`. Every method reads what the last forward pass
    computed (``data.sensordata``), so all signals describe one and the same state: after
    ``mujoco.mj_forward`` the current one; after ``mujoco.mj_step`` the state at the start of
    that step (the state its controls acted on). The L signal comes from the ``framelinvel``
    sensors with the hub as reference frame: in MuJoCo 4.0.1 they report the rate of change of
    the hub-frame position (checked against finite differences in tests/test_chain.py).
    """

    def __init__(self, model: mujoco.MjModel):
        self.model = model
        S = mujoco.mjtObj.mjOBJ_SENSOR

        def sensor(name: str) -> slice | None:
            k = mujoco.mj_name2id(model, S, name)
            return None if k < 0 else slice(model.sensor_adr[k], model.sensor_adr[k] + model.sensor_dim[k])

        def obj(t, n):
            return mujoco.mj_name2id(model, t, n)

        J, A, T = mujoco.mjtObj.mjOBJ_JOINT, mujoco.mjtObj.mjOBJ_ACTUATOR, mujoco.mjtObj.mjOBJ_TENDON
        self.hub_actuator_id = obj(A, "hub")
        n_seg = 0
        while obj(J, f"hinge{n_seg + 1}") >= 0:
            n_seg += 1
        hinges = [obj(J, f"hinge{j + 1}") for j in range(n_seg)]
        self.hinge_qpos = np.array([model.jnt_qposadr[j] for j in hinges])
        self.hinge_qvel = np.array([model.jnt_dofadr[j] for j in hinges])
        n_p = 0
        while obj(T, f"pzt{n_p + 1}") >= 0:
            n_p += 1
        self.n_patches = n_p
        self.pzt_actuator_ids = np.array([obj(A, f"pzt{i + 1}") for i in range(n_p)], int)
        self._hub_angle, self._hub_rate = sensor("hub_angle"), sensor("hub_rate")
        self._a = [sensor(f"pzt{i + 1}_a") for i in range(n_p)]
        self._v_start = [sensor(f"pzt{i + 1}_start_vel") for i in range(n_p)]
        self._v_end = [sensor(f"pzt{i + 1}_end_vel") for i in range(n_p)]
        self._tip = sensor("tip_pos")
        self._nodes = [sensor(f"node{j}_pos") for j in range(n_seg + 1)]

    def hub_angle(self, data) -> float:
        """Hub angle theta (rad); 0 when the hub is locked."""
        return float(data.sensordata[self._hub_angle][0]) if self._hub_angle else 0.0

    def hub_rate(self, data) -> float:
        """Hub rate theta' (rad/s); 0 when the hub is locked."""
        return float(data.sensordata[self._hub_rate][0]) if self._hub_rate else 0.0

    def a_signal(self, data) -> np.ndarray:
        """(p,) A signals: velocity of tendon ``pzt{i}``, the chain's relative rotation rate of
        the patch ends (rad/s), the FE's ``b_i^T d'``."""
        return np.array([data.sensordata[a][0] for a in self._a])

    def l_signal(self, data) -> np.ndarray:
        """(p,) L signals: ``d/dt [y(end) - y(start)]`` of the patch edges in the hub frame (m/s),
        the FE's ``l_i^T d'``."""
        return np.array([data.sensordata[e][1] - data.sensordata[s][1]
                         for s, e in zip(self._v_start, self._v_end)])

    def tip_position(self, data) -> np.ndarray:
        """(2,) tip (x, y) in the hub frame (m)."""
        return data.sensordata[self._tip][:2].copy()

    def tip_deflection(self, data) -> float:
        """Tip transverse deflection: hub-frame y of site ``tip`` (m)."""
        return float(data.sensordata[self._tip][1])

    def node_positions(self, data) -> np.ndarray:
        """((N+1), 2) node (x, y) in the hub frame (m), hub to tip."""
        return np.array([data.sensordata[n][:2] for n in self._nodes])


__all__ = [
    "ChainInfo", "ChainParams", "ChainSignals", "SegmentInertia", "bar_chain_stiffness",
    "build_mjcf", "build_model", "chain_frequencies", "chain_params", "hinge_regions",
    "l_lever_arms", "patch_hinges", "patch_weights", "segment_inertia",
    "segment_nodes",
]
