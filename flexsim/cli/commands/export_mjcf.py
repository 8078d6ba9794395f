"""``flexsim export-mjcf``: write the link's MJCF (and optionally a scene that includes it).

The link file is :func:`flexsim.chain.link_xml` (the builder's MJCF serialised); the scene (``--scene``) adds only a
floor, a light and a camera and includes the link by file name (the mujoco_menagerie layout), so
``python -m mujoco.viewer --mjcf <dir>/scene.xml`` opens it in MuJoCo's stock viewer.
"""

from __future__ import annotations

from pathlib import Path

from ...chain import link_xml, scene_xml
from ...output.files import atomic, check_file
from ..args import UsageError, config_from_args

HELP = "write the MuJoCo chain as MJCF (--out PATH; --scene adds scene.xml beside it)"


def add_arguments(p) -> None:
    p.add_argument("--out", required=True, metavar="PATH", help="the link's MJCF file to write")
    p.add_argument("--untuned", action="store_true",
                   help="the bar chain without stiffness tuning (overrides chain.tuned)")
    p.add_argument("--scene", action="store_true",
                   help="also write scene.xml (floor, light, camera) that includes PATH")


def write(cfg, out: Path, tuned: bool | None = None, scene: bool = False) -> list[Path]:
    """Write the link to ``out`` (and ``scene.xml`` beside it); returns the paths written.
    Both paths are checked before the model is built; each file appears whole or not at all."""
    if scene and out.name == "scene.xml":
        raise UsageError(f"--out {str(out)!r}: with --scene the link needs another name than scene.xml")
    out = check_file(out, "--out")
    paths = [out] + ([check_file(out.parent / "scene.xml", "--scene")] if scene else [])
    texts = [link_xml(cfg, tuned)] + ([scene_xml(out.name)] if scene else [])
    for path, text in zip(paths, texts):
        with atomic(path) as tmp:
            tmp.write_text(text)
    return paths


def run(args) -> int:
    cfg = config_from_args(args)
    for path in write(cfg, Path(args.out), False if args.untuned else None, args.scene):
        print(path)
    return 0
