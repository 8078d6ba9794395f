"""Configuration: TOML files loaded into frozen dataclasses, SI units throughout.

The defaults live in one checked-in file, ``flexsim/defaults.toml`` (the thesis's link). A user
file may set only some keys; the rest come from the defaults. A ``[[patches]]`` list, when given,
replaces the default list; ``patches = []`` gives the bare beam. ``--set section.key=value``
overrides are applied last, with the value parsed as TOML (``--set patches=[]``,
``--set sim.bodies=30``, ``--set 'patches=[{start_m=0.95, k_L=7000.0, k_A=0.0}]'``).

Every check raises :class:`ConfigError` (a ``ValueError``) whose message names the field, the
value and what is allowed. The command line prints that one line and exits with status 2.

Adding a section: write a frozen dataclass whose fields carry a ``check`` in their metadata, add
it to :data:`SECTIONS` and a field of that name to :class:`Config`, and give its defaults in
``defaults.toml``.
"""

from __future__ import annotations

import difflib
import math
import tomllib
from dataclasses import MISSING, dataclass, field, fields, replace
from pathlib import Path
from typing import Any, Callable

DEFAULTS_PATH = Path(__file__).with_name("defaults.toml")


class ConfigError(ValueError):
    """A bad configuration value. The message is one line meant for the user."""


# --- field checks: each returns None when the value is allowed, else a description of what is.


def positive(v: float) -> str | None:
    return None if math.isfinite(v) and v > 0 else "a finite number > 0"


def nonnegative(v: float) -> str | None:
    return None if math.isfinite(v) and v >= 0 else "a finite number >= 0"


def finite(v: float) -> str | None:
    return None if math.isfinite(v) else "a finite number"


def at_least(lo: int) -> Callable[[int], str | None]:
    def check(v: int) -> str | None:
        return None if v >= lo else f"an integer >= {lo}"

    return check


def one_of(*choices: str) -> Callable[[str], str | None]:
    def check(v: str) -> str | None:
        return None if v in choices else "one of " + ", ".join(repr(c) for c in choices)

    return check


def anything(v: Any) -> str | None:
    return None


def _f(check: Callable, doc: str = "", **kw) -> Any:
    return field(metadata={"check": check, "doc": doc}, **kw)


# --- sections


@dataclass(frozen=True)
class Beam:
    """The steel link. ``thickness_m`` is in the bending direction."""

    length_m: float = _f(positive, "link length from the hub axis to the free end")
    thickness_m: float = _f(positive, "thickness in the bending direction")
    width_m: float = _f(positive, "width (out of the bending plane)")
    youngs_modulus_pa: float = _f(positive)
    density_kg_m3: float = _f(positive)
    structural_damping_ratio: float = _f(
        nonnegative, "damping ratio of clamped mode 1, stiffness-proportional (C = beta K, "
        "beta = 2 zeta / omega_1): zeta_k = zeta omega_k / omega_1; 0 = none", default=0.0)


@dataclass(frozen=True)
class Pzt:
    """One PZT patch type, bonded on ``faces`` faces (2: a pair, one on each face)."""

    length_m: float = _f(positive)
    thickness_m: float = _f(positive)
    width_m: float = _f(positive)
    youngs_modulus_pa: float = _f(positive)
    density_kg_m3: float = _f(positive)
    d31_m_per_v: float = _f(positive, "piezoelectric strain constant")
    max_voltage_v: float = _f(positive, "amplifier limit; voltages saturate at +-max_voltage_v")
    faces: int = _f(at_least(1), "faces covered at each patch location (1 or 2)", default=2)


@dataclass(frozen=True)
class Patch:
    """One patch location and its feedback gains.

    ``start_m``: distance of the hub-side edge from the hub; ``k_L`` in V s/m multiplies the
    relative transverse velocity of the patch ends, ``k_A`` in V s/rad their relative rotation
    rate (Eqs. 2.43, 2.45, 2.47).
    """

    start_m: float = _f(nonnegative)
    k_L: float = _f(nonnegative, "L-type gain, V s/m", default=0.0)
    k_A: float = _f(nonnegative, "A-type gain, V s/rad", default=0.0)


@dataclass(frozen=True)
class Hub:
    inertia_kg_m2: float = _f(positive, "hub's own inertia about its axis (beam excluded)")
    kp_nm_per_rad: float = _f(nonnegative, "PD proportional gain (2.39)")
    kv_nms_per_rad: float = _f(nonnegative, "PD derivative gain (2.39)")


@dataclass(frozen=True)
class Maneuver:
    mode: str = _f(one_of("pd", "prescribed"))
    profile: str = _f(one_of("quintic", "cycloidal", "trapezoid", "table"))
    angle_deg: float = _f(finite, "slew angle, degrees (the one user-facing angle unit)")
    rise_time_s: float = _f(positive, "duration of the slew")
    file: str = _f(anything, "CSV with columns t_s,theta_rad (profile = 'table')", default="")

    @property
    def angle_rad(self) -> float:
        return math.radians(self.angle_deg)


@dataclass(frozen=True)
class Sim:
    duration_s: float = _f(positive)
    timestep_s: float = _f(positive)
    bodies: int = _f(at_least(2), "rigid bodies in the MuJoCo chain")
    fe_elements: int = _f(at_least(1), "FE mesh: maximum element length is length_m / fe_elements")
    fe_modes: int = _f(at_least(1), "clamped modes kept by the FE time-domain model (fe_sim)",
                       default=80)
    settle_band_m: float = _f(positive, "settling band on |tip deflection| (metrics)",
                              default=0.005)


@dataclass(frozen=True)
class Chain:
    """The MuJoCo chain (docs/chain.md): stiffness tuning and integrator."""

    tuned: bool = _f(anything, "tune hinge stiffnesses to the FE frequencies (false: bar chain)",
                     default=True)
    tune_modes: int = _f(at_least(1), "natural frequencies matched to FE (at most bodies // 3)",
                         default=6)
    integrator: str = _f(one_of("implicitfast", "implicit", "Euler", "RK4", "discrete"),
                         "MuJoCo integrator of the chain", default="implicitfast")
    layout: str = _f(one_of("nodes", "midpoints"),
                     "patch edges at segment boundaries or at segment midpoints (docs/chain.md)",
                     default="midpoints")


@dataclass(frozen=True)
class Sensing:
    """The experiment's sensing chain (section 5.2, App. B; docs/experiment.md). Used by
    ``flexsim simulate --scenario experiment``. Curvatures in 1/m; see flexsim.sensing."""

    zones: int = _f(at_least(1), "ShapeTape sensing zones, equal, over the link (thesis: 7)")
    sample_rate_hz: float = _f(positive, "sampling and control update rate (thesis: 100 Hz)")
    curvature_noise_per_m: float = _f(nonnegative, "white noise std of each zone reading, 1/m")
    curvature_bias_per_m: float = _f(nonnegative, "std of each zone's constant bias, 1/m")
    curvature_quantum_per_m: float = _f(nonnegative, "resolution of a zone reading, 1/m (0: none)")
    differentiator_taps: int = _f(at_least(2), "samples in the least-squares FIR differentiator")
    differentiator_order: int = _f(at_least(1), "degree of its polynomial fit")
    filter_cutoff_hz: float = _f(positive, "Butterworth low-pass cut-off (thesis: 30 Hz)")
    filter_order: int = _f(at_least(0), "Butterworth order (0: no filter)")
    delay_s: float = _f(nonnegative, "transport delay of the half-duplex serial link, s")
    seed: int = _f(at_least(0), "random seed of the noise and the biases")


@dataclass(frozen=True)
class Actuation:
    """Amplifier and hub motor of the experiment (section 5.2, Pittman S14204)."""

    amplifier_bandwidth_hz: float = _f(positive, "PZT amplifier first-order bandwidth, Hz")
    motor_torque_constant_nm_per_a: float = _f(positive, "k_t")
    motor_rotor_inertia_kg_m2: float = _f(positive, "J_m (reflected, it is part of hub.inertia)")
    motor_electrical_time_constant_s: float = _f(nonnegative, "tau_E")
    motor_viscous_nms_per_rad: float = _f(nonnegative, "K_D at the rotor")
    gear_ratio: float = _f(positive, "motor turns per hub turn (assumed)")
    motor_current_limit_a: float = _f(positive, "current limit; hub torque limit N k_t I_max")
    encoder_resolution_deg: float = _f(nonnegative, "hub encoder resolution, degrees")
    slew_time_s: float = _f(positive, "the experiment's slew duration (thesis: 22 s)")
    hub_only_decay_s: float = _f(
        nonnegative, "the experiment's hub-only vibration died out in this time (section 5.3); "
        "sets the experiment's beam.structural_damping_ratio; 0 = keep the beam's", default=22.0)
    hub_only_decay_factor: float = _f(
        positive, "the amplitude ratio that 'died out' is read as (assumed)", default=10.0)


@dataclass(frozen=True)
class Config:
    beam: Beam
    pzt: Pzt
    patches: tuple[Patch, ...]
    hub: Hub
    maneuver: Maneuver
    sim: Sim
    sensing: Sensing
    actuation: Actuation
    chain: Chain

    def patch_intervals(self) -> list[tuple[float, float]]:
        """``[(start_m, end_m), ...]`` of every patch, in configuration order."""
        return [(p.start_m, p.start_m + self.pzt.length_m) for p in self.patches]

    def with_patches(self, patches) -> "Config":
        """A copy with another patch list (validated like a loaded one)."""
        cfg = replace(self, patches=tuple(patches))
        _check_layout(cfg)
        return cfg


SECTIONS: dict[str, type] = {
    "beam": Beam,
    "pzt": Pzt,
    "hub": Hub,
    "maneuver": Maneuver,
    "sim": Sim,
    "sensing": Sensing,
    "actuation": Actuation,
    "chain": Chain,
}
LIST_SECTIONS: dict[str, type] = {"patches": Patch}


# --- loading


def _suggest(key: str, known) -> str:
    known = list(known)
    close = difflib.get_close_matches(key, known, n=1, cutoff=0.5)
    close = close or [k for k in known if k.startswith(key) or key.startswith(k.split("_")[0])]
    return f"; did you mean '{close[0]}'?" if close else f"; known keys: {', '.join(sorted(known))}"


def _coerce(where: str, f, value: Any) -> Any:
    """Type-check one value against the dataclass field ``f``; ints are accepted for floats."""
    t = f.type if isinstance(f.type, str) else f.type.__name__
    if t == "float":
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{where} = {value!r}: expected a number")
        value = float(value)
    elif t == "int":
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{where} = {value!r}: expected an integer")
    elif t == "bool":
        if not isinstance(value, bool):
            raise ConfigError(f"{where} = {value!r}: expected true or false")
    elif t == "str":
        if not isinstance(value, str):
            raise ConfigError(f"{where} = {value!r}: expected a string")
    allowed = f.metadata["check"](value)
    if allowed is not None:
        raise ConfigError(f"{where} = {value!r}: must be {allowed}")
    return value


def _build(cls: type, where: str, table: Any) -> Any:
    if not isinstance(table, dict):
        raise ConfigError(f"{where} = {table!r}: expected a table of keys")
    known = {f.name: f for f in fields(cls)}
    for key in table:
        if key not in known:
            raise ConfigError(f"{where}.{key}: unknown key{_suggest(key, known)}")
    kwargs = {}
    for name, f in known.items():
        if name in table:
            kwargs[name] = _coerce(f"{where}.{name}", f, table[name])
        elif f.default is MISSING and f.default_factory is MISSING:
            raise ConfigError(f"{where}.{name}: missing (required)")
    return cls(**kwargs)


def _merge(base: dict, override: dict) -> dict:
    out = dict(base)
    for key, value in override.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = _merge(out[key], value)
        else:
            out[key] = value  # lists (patches) replace, never merge
    return out


def _parse_value(text: str) -> Any:
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text  # a bare word is a string: --set maneuver.profile=cycloidal


def apply_override(data: dict, assignment: str) -> dict:
    """Apply one ``section.key=value`` (or ``patches=[...]``, ``patches.1.k_A=...``)."""
    if "=" not in assignment:
        raise ConfigError(f"--set {assignment!r}: expected section.key=value")
    path, text = assignment.split("=", 1)
    keys = path.strip().split(".")
    value = _parse_value(text.strip())
    data = _merge(data, {})
    node: Any = data
    for i, key in enumerate(keys[:-1]):
        here = ".".join(keys[: i + 1])
        if isinstance(node, list):
            if not key.isdigit() or int(key) >= len(node):
                raise ConfigError(f"--set {path}: {here} is not a patch index (0..{len(node) - 1})")
            node[int(key)] = dict(node[int(key)])
            node = node[int(key)]
        else:
            if key not in node:
                known = list(SECTIONS) + list(LIST_SECTIONS)
                raise ConfigError(f"--set {path}: unknown section '{here}'{_suggest(key, known)}")
            node[key] = list(node[key]) if isinstance(node[key], list) else dict(node[key])
            node = node[key]
    node[keys[-1]] = value
    return data


def from_dict(data: dict) -> Config:
    """Validate a full configuration table (defaults already merged) into a :class:`Config`."""
    for key in data:
        if key not in SECTIONS and key not in LIST_SECTIONS:
            known = list(SECTIONS) + list(LIST_SECTIONS)
            raise ConfigError(f"[{key}]: unknown section{_suggest(key, known)}")
    kwargs: dict[str, Any] = {}
    for name, cls in SECTIONS.items():
        kwargs[name] = _build(cls, name, data.get(name, {}))
    for name, cls in LIST_SECTIONS.items():
        items = data.get(name, [])
        if not isinstance(items, list):
            raise ConfigError(f"{name} = {items!r}: expected a list of tables ([[{name}]])")
        kwargs[name] = tuple(_build(cls, f"{name}[{i}]", t) for i, t in enumerate(items))
    cfg = Config(**kwargs)
    _check_layout(cfg)
    return cfg


def _check_layout(cfg: Config) -> None:
    """Patches must lie on the beam and must not overlap one another."""
    length = cfg.beam.length_m
    tol = 1e-12 * length
    for i, (a, b) in enumerate(cfg.patch_intervals()):
        if b > length + tol:
            raise ConfigError(
                f"patches[{i}].start_m = {a!r}: patch [{a:.4g}, {b:.4g}] m leaves the beam; "
                f"must be <= beam.length_m - pzt.length_m = {length - cfg.pzt.length_m:.6g}"
            )
    order = sorted(range(len(cfg.patches)), key=lambda i: cfg.patches[i].start_m)
    iv = cfg.patch_intervals()
    for i, j in zip(order, order[1:]):
        if iv[j][0] < iv[i][1] - tol:
            raise ConfigError(
                f"patches[{j}].start_m = {iv[j][0]!r}: overlaps patches[{i}] "
                f"([{iv[i][0]:.4g}, {iv[i][1]:.4g}] m); must be >= {iv[i][1]:.6g}"
            )


def read_toml(path: str | Path) -> dict:
    p = Path(path)
    try:
        with open(p, "rb") as fh:
            return tomllib.load(fh)
    except FileNotFoundError:
        raise ConfigError(f"--config {str(p)!r}: no such file") from None
    except tomllib.TOMLDecodeError as e:
        raise ConfigError(f"--config {str(p)!r}: not valid TOML ({e})") from None


def load(path: str | Path | None = None, overrides: list[str] | tuple[str, ...] = ()) -> Config:
    """Defaults, then the file at ``path`` (if any), then each ``section.key=value`` override."""
    data = read_toml(DEFAULTS_PATH)
    if path is not None:
        data = _merge(data, read_toml(path))
    for assignment in overrides:
        data = apply_override(data, assignment)
    return from_dict(data)


def defaults() -> Config:
    return load()
