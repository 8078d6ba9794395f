"""Regenerate the checked-in MJCF of the default link: mjcf/flexible_link.xml and mjcf/scene.xml.

    .venv/bin/python scripts/make_mjcf.py

tests/test_model_folder.py fails until this is rerun after any change to the builder or the defaults.
"""

from pathlib import Path

from flexsim import config
from flexsim.cli.commands import export_mjcf

if __name__ == "__main__":
    out = Path(__file__).resolve().parents[1] / "mjcf" / "flexible_link.xml"
    for path in export_mjcf.write(config.defaults(), out, scene=True):
        print(path)
