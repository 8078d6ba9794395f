"""A plant on disk: ``save(path, G, **meta)`` writes an ``.npz`` (A, B, C, D and the names),
``load(path)`` reads it back as a python-control ``StateSpace``.

Keys of the file (a contract): ``A``, ``B``, ``C``, ``D`` (float arrays), ``inputs``,
``outputs``, ``states`` (string arrays), ``name`` (a string); the ``meta`` given to
:func:`save` as ``meta_<key>`` strings (e.g. the model and the controller).
"""

from __future__ import annotations

from pathlib import Path

import control
import numpy as np


def save(path, G: control.StateSpace, **meta) -> Path:
    """Write ``G`` to ``path`` (``.npz``; NumPy adds the suffix when it is missing)."""
    path = Path(path)
    if path.suffix != ".npz":
        path = path.with_name(path.name + ".npz")
    np.savez(path, A=G.A, B=G.B, C=G.C, D=G.D, inputs=np.array(G.input_labels),
             outputs=np.array(G.output_labels), states=np.array(G.state_labels),
             name=np.array(G.name), **{f"meta_{k}": np.array(str(v)) for k, v in meta.items()})
    return path


def load(path) -> control.StateSpace:
    """The ``StateSpace`` saved by :func:`save` at ``path``, with its names."""
    with np.load(Path(path), allow_pickle=False) as f:
        return control.ss(f["A"], f["B"], f["C"], f["D"], inputs=[str(s) for s in f["inputs"]],
                          outputs=[str(s) for s in f["outputs"]],
                          states=[str(s) for s in f["states"]], name=str(f["name"]))


def metadata(path) -> dict[str, str]:
    """The ``meta`` strings saved with the plant at ``path``."""
    with np.load(Path(path), allow_pickle=False) as f:
        return {k[5:]: str(f[k]) for k in f.files if k.startswith("meta_")}
