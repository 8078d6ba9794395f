"""The FE mesh of the link: nodes from the hub to the free end, every patch edge a node.

NumPy only. Positions in m from the hub axis.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..config.schema import PATCH_EDGE_TOL


@dataclass(frozen=True)
class Mesh:
    """Node positions ``nodes_m`` (n+1,) and, per element, the patch index covering it or -1."""

    nodes_m: np.ndarray
    element_patch: np.ndarray

    @property
    def n_elements(self) -> int:
        return len(self.nodes_m) - 1

    @property
    def lengths_m(self) -> np.ndarray:
        return np.diff(self.nodes_m)

    def node_index(self, x_m: float) -> int:
        """Index of the node at ``x_m`` (must be a node, to 1e-9 of the link length)."""
        j = int(np.argmin(np.abs(self.nodes_m - x_m)))
        if abs(self.nodes_m[j] - x_m) > 1e-9 * self.nodes_m[-1]:
            raise ValueError(f"x = {x_m} m is not a mesh node")
        return j


def build_mesh(length_m: float, intervals, max_element_m: float) -> Mesh:
    """Conforming mesh: nodes at 0, ``length_m`` and every patch edge; between consecutive
    breakpoints, equal elements no longer than ``max_element_m``.

    ``intervals``: ``[(start_m, end_m), ...]`` of the patches (non-overlapping).
    """
    if not max_element_m > 0:
        raise ValueError(f"max_element_m = {max_element_m!r}: must be > 0")
    tol = PATCH_EDGE_TOL * length_m  # edges the configuration accepts as touching merge
    breaks = sorted({0.0, float(length_m), *(float(x) for iv in intervals for x in iv)})
    merged = [breaks[0]]
    for x in breaks[1:]:
        if x - merged[-1] > tol:
            merged.append(x)
    merged[-1] = float(length_m)
    nodes = [0.0]
    for a, b in zip(merged, merged[1:]):
        n = max(1, math.ceil((b - a) / max_element_m - 1e-9))
        nodes.extend(a + (b - a) * np.arange(1, n + 1) / n)
    nodes_m = np.asarray(nodes)
    mid = 0.5 * (nodes_m[:-1] + nodes_m[1:])
    element_patch = np.full(len(mid), -1, dtype=int)
    for i, (a, b) in enumerate(intervals):
        element_patch[(mid > a) & (mid < b)] = i
    return Mesh(nodes_m, element_patch)
