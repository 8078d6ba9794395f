"""What a sweep varies: ``--vary KEY=SPEC`` parsed into grids and distributions, and the plan of
runs they make (:func:`plan`).

SPEC forms (``KEY`` is any configuration key of ``--set``, patch keys included:
``patches.0.start_m``):

- ``a:b:n``: ``n`` points from ``a`` to ``b``, linear (``numpy.linspace``); integers when ``a``
  and ``b`` are written as integers and the step is whole (``sim.bodies=10:30:3``);
- ``[v1, v2, ...]``: the values of a TOML list (numbers, strings, booleans);
- ``normal(mu, sigma)``, ``uniform(a, b)``, ``lognormal(mu, sigma)``: random, drawn with
  :class:`numpy.random.Generator` of ``seed`` (``lognormal``: ``mu`` and ``sigma`` of the
  logarithm, as :meth:`numpy.random.Generator.lognormal`, so the median is ``exp(mu)``).

Grid keys form the Cartesian product; with any random SPEC, ``samples`` points are drawn once
(point by point, each point's keys in the order given, so the first M points of a sweep of N
samples are the points of the same sweep with M) and crossed with the grid, so every grid point
sees the same draws. Every run's configuration is built and checked by :mod:`flexsim.config`
before anything runs: a bad SPEC, an unknown key or a value out of range raises
:class:`ConfigError`, one line naming the key.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import re
import tomllib
from dataclasses import dataclass

import numpy as np

from ...config import ConfigError, apply_override, from_dict

DISTRIBUTIONS = {"normal": ("mu", "sigma"), "uniform": ("a", "b"), "lognormal": ("mu", "sigma")}
_CALL = re.compile(r"^\s*([a-z]+)\s*\((.*)\)\s*$")
_NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
_RANGE = re.compile(rf"^\s*({_NUMBER})\s*:\s*({_NUMBER})\s*:\s*(\S+)\s*$")


@dataclass(frozen=True)
class Vary:
    """One ``--vary``: ``key``, the SPEC as written, and either grid ``values`` or a random
    ``distribution`` with its ``params``."""

    key: str
    spec: str
    values: tuple = ()
    distribution: str = ""
    params: tuple = ()

    @property
    def random(self) -> bool:
        return bool(self.distribution)

    def draw(self, rng: np.random.Generator) -> float:
        return float(getattr(rng, self.distribution)(*self.params))


@dataclass(frozen=True)
class Run:
    """One run of a sweep: its id (its index in the plan), the varied values (key -> value),
    the controller, the model and the scenario."""

    run_id: int
    values: dict
    controller: str
    model: str
    scenario: str

    def overrides(self) -> list[str]:
        """The ``--set`` assignments that make this run's configuration."""
        return [f"{k}={toml_value(v)}" for k, v in self.values.items()]


def toml_value(v) -> str:
    """``v`` as a TOML value that parses back to exactly ``v`` (floats by ``repr``)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v) if math.isfinite(v) else ("nan" if math.isnan(v) else
                                                 ("inf" if v > 0 else "-inf"))
    if isinstance(v, (int, str)):
        return json.dumps(v)
    raise ConfigError(f"value {v!r}: a sweep varies numbers, strings or booleans")


def parse_vary(text: str) -> Vary:
    """``KEY=SPEC`` (one ``--vary``) as a :class:`Vary`; raises :class:`ConfigError`."""
    if "=" not in text:
        raise ConfigError(f"--vary {text!r}: expected KEY=SPEC (a:b:n, [v1, v2], "
                          f"normal(mu, sigma), uniform(a, b), lognormal(mu, sigma))")
    key, spec = (s.strip() for s in text.split("=", 1))
    where = f"--vary {key}={spec}"
    if not key:
        raise ConfigError(f"{where}: no key before '='")
    m = _RANGE.match(spec)
    if m:
        return Vary(key, spec, values=_linspace(where, *m.groups()))
    if spec.startswith("["):
        try:
            values = tomllib.loads(f"v = {spec}")["v"]
        except tomllib.TOMLDecodeError as e:
            raise ConfigError(f"{where}: not a TOML list ({e})") from None
        if not values:
            raise ConfigError(f"{where}: the list is empty")
        if any(isinstance(v, (list, dict)) for v in values):
            raise ConfigError(f"{where}: list items must be numbers, strings or booleans")
        return Vary(key, spec, values=tuple(values))
    m = _CALL.match(spec)
    if m and m.group(1) in DISTRIBUTIONS:
        name, names = m.group(1), DISTRIBUTIONS[m.group(1)]
        try:
            params = tuple(float(p) for p in m.group(2).split(","))
        except ValueError:
            params = ()
        if len(params) != 2 or not all(math.isfinite(p) for p in params):
            raise ConfigError(f"{where}: {name} takes two numbers ({', '.join(names)})")
        if name in ("normal", "lognormal") and not params[1] > 0:
            raise ConfigError(f"{where}: sigma = {params[1]:g}, must be > 0")
        if name == "uniform" and not params[1] > params[0]:
            raise ConfigError(f"{where}: uniform(a, b) needs b > a")
        return Vary(key, spec, distribution=name, params=params)
    raise ConfigError(f"{where}: unknown SPEC; use a:b:n, [v1, v2, ...], normal(mu, sigma), "
                      f"uniform(a, b) or lognormal(mu, sigma)")


def _linspace(where: str, a: str, b: str, n: str) -> tuple:
    if not n.isdigit() or int(n) < 1:
        raise ConfigError(f"{where}: n = {n!r}, must be a whole number >= 1")
    n_pts = int(n)
    if n_pts == 1 and float(a) != float(b):
        raise ConfigError(f"{where}: one point needs a == b")
    ints = all(re.fullmatch(r"[-+]?\d+", s) for s in (a, b))
    if ints and (n_pts == 1 or (int(b) - int(a)) % (n_pts - 1) == 0):
        step = 0 if n_pts == 1 else (int(b) - int(a)) // (n_pts - 1)
        return tuple(int(a) + i * step for i in range(n_pts))
    return tuple(float(v) for v in np.linspace(float(a), float(b), n_pts))


@dataclass(frozen=True)
class Plan:
    """Every run of a sweep, in run-id order, and what made them."""

    varies: tuple
    samples: int
    seed: int
    controllers: tuple
    models: tuple
    scenario: str
    runs: tuple
    drawn: dict  # random key -> the drawn values (samples of them)

    @property
    def keys(self) -> list[str]:
        return [v.key for v in self.varies]

    def fingerprint(self, base: dict) -> str:
        """A hash of the base configuration and every run: a resumed sweep must match it."""
        text = json.dumps([base, [(r.values, r.controller, r.model, r.scenario)
                                  for r in self.runs]], sort_keys=True, default=repr)
        return hashlib.sha256(text.encode()).hexdigest()


def plan(base: dict, varies, *, controllers, models, scenario="ideal", samples=None,
         seed=0) -> Plan:
    """The runs of ``varies`` (a list of :class:`Vary`) over the merged configuration table
    ``base`` (:func:`flexsim.config.load_table`), for each controller and model. Every run's
    configuration is checked here; raises :class:`ConfigError` on the first bad one."""
    keys = [v.key for v in varies]
    for k in {k for k in keys if keys.count(k) > 1}:
        raise ConfigError(f"--vary {k}: given twice")
    random_vs = [v for v in varies if v.random]
    if random_vs and samples is None:
        raise ConfigError(f"--vary {random_vs[0].key}={random_vs[0].spec}: a random SPEC needs "
                          f"--samples N")
    if samples is not None and samples < 1:
        raise ConfigError(f"--samples {samples}: must be >= 1")
    if samples is not None and not random_vs:
        raise ConfigError(f"--samples {samples}: no random SPEC to draw from (give "
                          f"normal(..), uniform(..) or lognormal(..))")
    rng = np.random.default_rng(seed)
    drawn: dict = {v.key: [] for v in random_vs}
    for _ in range(samples if random_vs else 0):  # point by point: N draws start with M < N's
        for v in random_vs:
            drawn[v.key].append(v.draw(rng))
    grid = [v for v in varies if not v.random]
    points = []
    for combo in itertools.product(*(v.values for v in grid)):
        for s in range(samples if random_vs else 1):
            point = dict(zip((v.key for v in grid), combo))
            point.update({k: d[s] for k, d in drawn.items()})
            points.append({k: point[k] for k in keys})  # columns in --vary order
    runs = []
    checked: set = set()
    for point in points:
        key = json.dumps(point, sort_keys=True)
        if key not in checked:
            check(base, point)
            checked.add(key)
        for model in models:
            for controller in controllers:
                runs.append(Run(len(runs), point, controller, model, scenario))
    return Plan(tuple(varies), samples or 0, seed, tuple(controllers), tuple(models), scenario,
                tuple(runs), drawn)


def check(base: dict, values: dict):
    """The configuration of ``base`` with ``values`` applied (key -> value), validated."""
    data = base
    for key, value in values.items():
        try:
            data = apply_override(data, f"{key}={toml_value(value)}")
        except ConfigError as e:
            raise ConfigError(str(e).replace("--set ", "--vary ", 1)) from None
    try:
        return from_dict(data)
    except ConfigError as e:
        raise ConfigError(f"--vary {', '.join(f'{k}={v!r}' for k, v in values.items())}: {e}") \
            from None


def run_config(base: dict, run: Run):
    """The validated configuration of one run."""
    return check(base, run.values)
