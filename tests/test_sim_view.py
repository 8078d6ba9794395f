"""'flexsim view' without a display stops with one clear line (exit 2), never a traceback."""

from flexsim.cli import main
from flexsim.commands.view import has_display


def test_has_display():
    assert not has_display({})
    assert has_display({"DISPLAY": ":0"})
    assert has_display({"WAYLAND_DISPLAY": "wayland-0"})


def test_view_without_display_prints_one_line(monkeypatch, capsys):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert main(["view"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert "no display" in err and "flexsim simulate --rrd" in err
