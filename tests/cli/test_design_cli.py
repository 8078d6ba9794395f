"""``flexsim design``: JSON contract, figures, one-line errors."""

import json

import pytest

from flexsim.cli import main


def _run(capsys, *argv):
    code = main(["design", *argv])
    out, err = capsys.readouterr()
    return code, out, err


def test_json_contract_and_figures(capsys, tmp_path):
    code, out, _ = _run(capsys, "--positions", "0.2", "0.6", "--grid", "11", "--json",
                        "--out", str(tmp_path))
    assert code == 0
    r = json.loads(out)
    assert [p["start_m"] for p in r["positions"]] == [0.2, 0.6]
    for p in r["positions"]:
        assert p["pure_A_unstable"] is False
        assert set(p) >= {"start_m", "pure_A_unstable", "best", "best_stable", "feasible_fraction"}
        for b in p["best"] + p["best_stable"]:
            assert set(b) == {"mode", "k_A", "k_L", "a", "b"} and b["a"] < 0
    j = r["joint_design"]
    assert set(j) >= {"design", "thesis", "evaluations", "time_domain"}
    assert len(j["design"]["patches"]) == 3
    assert j["thesis"]["patches"][0]["start_m"] == 0.21
    assert (tmp_path / "design.json").exists() and (tmp_path / "summary.png").exists()
    assert (tmp_path / "joint.png").exists()
    assert any(p.name.startswith("placement_") for p in tmp_path.iterdir())


def test_text_output(capsys):
    code, out, _ = _run(capsys, "--positions", "0.5", "--grid", "5", "--no-joint")
    assert code == 0 and "pure A-type" in out


@pytest.mark.parametrize("argv,needle", [
    (["--grid", "1"], "--grid 1"),
    (["--positions", "0.99"], "--positions 0.99"),
    (["--gain-max", "-3"], "--gain-max"),
    (["--chatter-tol", "-0.1"], "--chatter-tol"),
    (["--set", "beam.length_m=-1"], "beam.length_m"),
])
def test_bad_input_is_one_line(capsys, argv, needle):
    code, out, err = _run(capsys, *argv)
    assert code == 2 and needle in err and err.count("\n") == 1
