"""The SPECs of ``flexsim sweep --vary`` and the plan of runs: grids, lists, seeded draws, and
every bad input refused before anything runs (one line naming the key, exit 2)."""

import math

import numpy as np
import pytest

from flexsim.analysis.sweep import spec
from flexsim.analysis.sweep import table as tbl
from flexsim.cli import main
from flexsim.config import ConfigError, load, load_table


def test_range_list_and_distributions_parse():
    v = spec.parse_vary("hub.inertia_kg_m2=0.005:0.02:4")
    assert v.values == tuple(np.linspace(0.005, 0.02, 4)) and not v.random
    assert spec.parse_vary("sim.bodies=10:30:3").values == (10, 20, 30)  # whole step: ints
    assert spec.parse_vary("sim.bodies=10:20:3").values == (10.0, 15.0, 20.0)
    assert spec.parse_vary('maneuver.profile=["quintic", "cycloidal"]').values == (
        "quintic", "cycloidal")
    n = spec.parse_vary("pzt.d31_m_per_v=normal(179e-12, 10e-12)")
    assert (n.distribution, n.params) == ("normal", (179e-12, 10e-12))
    assert spec.parse_vary("hub.inertia_kg_m2=lognormal(-4.6, 0.35)").random


def test_plan_is_the_product_of_grids_crossed_with_seeded_draws():
    base = load_table()
    varies = [spec.parse_vary("patches.0.k_A=[5000, 7500]"),
              spec.parse_vary("hub.inertia_kg_m2=lognormal(-4.6, 0.35)")]
    p = spec.plan(base, varies, controllers=("A", "composite"), models=("fe",), samples=5,
                  seed=3)
    assert len(p.runs) == 2 * 5 * 2
    assert [r.run_id for r in p.runs] == list(range(len(p.runs)))
    rng = np.random.default_rng(3)
    want = [rng.lognormal(-4.6, 0.35) for _ in range(5)]
    assert p.drawn["hub.inertia_kg_m2"] == want
    # every grid point sees the same draws (common random numbers)
    for k_a in (5000, 7500):
        got = [r.values["hub.inertia_kg_m2"] for r in p.runs
               if r.values["patches.0.k_A"] == k_a and r.controller == "A"]
        assert got == want
    again = spec.plan(base, varies, controllers=("A", "composite"), models=("fe",), samples=5,
                      seed=3)
    assert again.fingerprint(base) == p.fingerprint(base)
    other = spec.plan(base, varies, controllers=("A", "composite"), models=("fe",), samples=5,
                      seed=4)
    assert other.fingerprint(base) != p.fingerprint(base)


def test_the_first_m_draws_of_n_samples_are_the_draws_of_m():
    base = load_table()
    varies = [spec.parse_vary("pzt.d31_m_per_v=uniform(150e-12, 200e-12)"),
              spec.parse_vary("hub.inertia_kg_m2=lognormal(-4.6, 0.35)")]
    few = spec.plan(base, varies, controllers=("A",), models=("fe",), samples=3, seed=1)
    many = spec.plan(base, varies, controllers=("A",), models=("fe",), samples=8, seed=1)
    assert [r.values for r in many.runs[:3]] == [r.values for r in few.runs]
    assert len({r.values["pzt.d31_m_per_v"] for r in many.runs}) == 8


def test_a_run_config_is_the_simulate_config_of_its_set_flags():
    base = load_table(None, ["sim.duration_s=3"])
    p = spec.plan(base, [spec.parse_vary("patches.1.start_m=0.40:0.50:3")],
                  controllers=("A",), models=("fe",))
    for r in p.runs:
        assert spec.run_config(base, r) == load(None, ["sim.duration_s=3", *r.overrides()])


def test_toml_values_round_trip_exactly():
    import tomllib

    for v in (0.1, 1e-300, 179e-12, -2.5, 7, True, "quintic", math.pi):
        assert tomllib.loads(f"v = {spec.toml_value(v)}")["v"] == v


def test_sweep_toml_reads_back():
    import tomllib

    rec = {"sweep": {"vary": ["a=1:2:2"], "seed": 0}, "drawn": {"patches.0.start_m": [0.2]},
           "config": load_table()}
    assert tomllib.loads(tbl.toml_dumps(rec)) == rec


BAD = [
    ("hub.inertia_kg_m2=1:2", "hub.inertia_kg_m2"),                    # not a SPEC
    ("hub.inertia_kg_m2=0.1:0.2:0", "hub.inertia_kg_m2"),              # n = 0
    ("hub.inertia_kg_m2=gauss(1, 2)", "hub.inertia_kg_m2"),            # unknown distribution
    ("hub.inertia_kg_m2=normal(1)", "hub.inertia_kg_m2"),              # one parameter
    ("hub.inertia_kg_m2=normal(0.01, -1)", "hub.inertia_kg_m2"),       # sigma <= 0
    ("hub.inertia_kg_m2=uniform(2, 1)", "hub.inertia_kg_m2"),
    ("hub.inertia_kg_m2=[0.01, ", "hub.inertia_kg_m2"),                # bad TOML
    ("hub.inertia_kg_m2=[]", "hub.inertia_kg_m2"),
    ("hub.inertia_kgm2=[0.01]", "hub.inertia_kgm2"),                   # unknown key
    ("hubb.inertia_kg_m2=[0.01]", "hubb"),                             # unknown section
    ("patches.7.start_m=[0.2]", "patches.7"),                          # no such patch
    ("hub.inertia_kg_m2=[0.01, -0.01]", "hub.inertia_kg_m2"),          # out of range
    ("patches.0.start_m=0.1:0.99:3", "patches"),                       # off the beam
    ("sim.bodies=[10.5]", "sim.bodies"),                               # not an integer
]


@pytest.mark.parametrize("vary, names", BAD)
def test_bad_specs_exit_2_with_one_line_before_anything_runs(vary, names, tmp_path, capsys):
    out = tmp_path / "never"
    assert main(["sweep", "--vary", vary, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("flexsim sweep: error: ")
    assert names in err
    assert not out.exists()


@pytest.mark.parametrize("argv, names", [
    (["--vary", "pzt.d31_m_per_v=normal(179e-12, 1e-12)"], "--samples"),  # draws need N
    (["--vary", "patches.0.k_A=[1, 2]", "--samples", "4"], "--samples"),   # nothing random
    (["--vary", "a.b=[1]", "--vary", "a.b=[2]"], "a.b"),
    (["--controller", "A,quadratic"], "quadratic"),
    (["--model", "fe,ansys"], "ansys"),
    (["--scenario", "experiment", "--model", "fe"], "--scenario"),
    (["--vary", "pzt.d31_m_per_v=normal(179e-12, 900e-12)", "--samples", "50"],
     "pzt.d31_m_per_v"),  # a drawn value out of range (d31 <= 0) is caught before any run
])
def test_bad_sweeps_exit_2_with_one_line(argv, names, tmp_path, capsys):
    out = tmp_path / "never"
    assert main(["sweep", *argv, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and names in err, err
    assert not out.exists()


def test_plan_refuses_a_bad_drawn_value():
    with pytest.raises(ConfigError, match="pzt.d31_m_per_v"):
        spec.plan(load_table(), [spec.parse_vary("pzt.d31_m_per_v=normal(0, 1e-12)")],
                  controllers=("A",), models=("fe",), samples=20)
