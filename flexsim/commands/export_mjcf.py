"""``flexsim export-mjcf``: write the link's MJCF (and optionally a scene that includes it).

The link file is :func:`flexsim.chain.build_mjcf` serialised; the scene (``--scene``) adds only a
floor, a light and a camera and includes the link by file name (the mujoco_menagerie layout), so
``python -m mujoco.viewer --mjcf <dir>/scene.xml`` opens it in MuJoCo's stock viewer.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

from ..cli import UsageError, config_from_args

HELP = "write the MuJoCo chain as MJCF (--out PATH; --scene adds scene.xml beside it)"


def add_arguments(p) -> None:
    p.add_argument("--out", required=True, metavar="PATH", help="the link's MJCF file to write")
    p.add_argument("--untuned", action="store_true",
                   help="the bar chain without stiffness tuning (overrides chain.tuned)")
    p.add_argument("--scene", action="store_true",
                   help="also write scene.xml (floor, light, camera) that includes PATH")


def link_xml(cfg, tuned: bool | None = None) -> str:
    """The link's MJCF text, exactly as the builder makes it."""
    from ..chain import build_mjcf

    return build_mjcf(cfg, tuned).to_xml_string()


def scene_xml(link_file: str) -> str:
    """A scene that includes ``link_file`` (a path relative to the scene) and adds a checker
    floor 0.1 m below the link's plane, a directional light and a top-down camera."""
    root = ET.Element("mujoco", model="flexible_link scene")
    ET.SubElement(root, "include", file=link_file)
    ET.SubElement(root, "statistic", center="0.5 0 0", extent="1.2")
    visual = ET.SubElement(root, "visual")
    ET.SubElement(visual, "headlight", diffuse="0.6 0.6 0.6", ambient="0.3 0.3 0.3",
                  specular="0 0 0")
    ET.SubElement(visual, "global", azimuth="-90", elevation="-60", offwidth="1280",
                  offheight="720")
    asset = ET.SubElement(root, "asset")
    ET.SubElement(asset, "texture", type="skybox", builtin="gradient", rgb1="0.3 0.5 0.7",
                  rgb2="0 0 0", width="512", height="3072")
    ET.SubElement(asset, "texture", type="2d", name="groundplane", builtin="checker",
                  mark="edge", rgb1="0.2 0.3 0.4", rgb2="0.1 0.2 0.3", markrgb="0.8 0.8 0.8",
                  width="300", height="300")
    ET.SubElement(asset, "material", name="groundplane", texture="groundplane",
                  texuniform="true", texrepeat="5 5", reflectance="0.2")
    world = ET.SubElement(root, "worldbody")
    ET.SubElement(world, "light", pos="0.5 0 1.5", dir="0 0 -1", directional="true")
    ET.SubElement(world, "geom", name="floor", type="plane", size="0 0 0.05", pos="0 0 -0.1",
                  material="groundplane")
    ET.SubElement(world, "camera", name="top", pos="0.5 0 1.8", xyaxes="1 0 0 0 1 0")
    ET.indent(root, space="  ")
    return ET.tostring(root, encoding="unicode") + "\n"


def write(cfg, out: Path, tuned: bool | None = None, scene: bool = False) -> list[Path]:
    """Write the link to ``out`` (and ``scene.xml`` beside it); returns the paths written."""
    if scene and out.name == "scene.xml":
        raise UsageError(f"--out {str(out)!r}: with --scene the link needs another name than scene.xml")
    if not out.parent.is_dir():
        raise UsageError(f"--out {str(out)!r}: folder {str(out.parent)!r} does not exist")
    out.write_text(link_xml(cfg, tuned))
    written = [out]
    if scene:
        path = out.parent / "scene.xml"
        path.write_text(scene_xml(out.name))
        written.append(path)
    return written


def run(args) -> int:
    cfg = config_from_args(args)
    for path in write(cfg, Path(args.out), False if args.untuned else None, args.scene):
        print(path)
    return 0
