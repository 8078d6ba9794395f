"""The link's bending compliance: the one home of the integral of ``dx / EI(x)``.

``EI`` is piecewise constant: the bare section between patches, the homogenised covered section
on them (:mod:`flexsim.link.section`). The chain's hinge stiffnesses and tendon weights
(:mod:`flexsim.chain.stiffness`) and the ShapeTape's view of the chain
(:mod:`flexsim.experiment.sensor_chain`) are all integrals of it.
"""

from __future__ import annotations

import numpy as np

from .section import bare_section, patch_section


def pieces(link, a: float, b: float) -> list[tuple[float, float, int]]:
    """Split ``[a, b]`` into pieces ``(u, v, patch index or -1)`` of uniform section."""
    intervals = link.patch_intervals()
    cuts = sorted({a, b, *(x for iv in intervals for x in iv if a < x < b)})
    out = []
    for u, v in zip(cuts, cuts[1:]):
        mid = 0.5 * (u + v)
        idx = next((i for i, (s, e) in enumerate(intervals) if s < mid < e), -1)
        out.append((u, v, idx))
    return out


def _rigidities(link) -> tuple[float, float]:
    """(bare, covered) EI in N m^2; covered = bare on a link without patches."""
    bare = bare_section(link).ei_nm2
    return bare, (patch_section(link).ei_nm2 if link.patches else bare)


def compliance(link, a: float, b: float, patch: int | None = None) -> float:
    """``int_a^b dx / EI(x)`` (1/(N m)); with ``patch`` given, only the part inside that patch."""
    ei_b, ei_p = _rigidities(link)
    total = 0.0
    for u, v, idx in pieces(link, a, b):
        if patch is None or idx == patch:
            total += (v - u) / (ei_p if idx >= 0 else ei_b)
    return total


def moment_compliance(link, s: float, e: float) -> float:
    """``int_s^e (L - x) dx / EI`` over a patch ``[s, e]`` (m/(N m)): a constant patch moment's
    tip deflection per unit moment."""
    ei = patch_section(link).ei_nm2
    length = link.beam.length_m
    return ((length - s) ** 2 - (length - e) ** 2) / (2.0 * ei)


def compliance_profile(link) -> tuple[np.ndarray, np.ndarray]:
    """Cumulative bending compliance ``C(x) = int_0^x dx / EI`` (rad/(N m)) of the whole link, as
    breakpoints ``x_m`` and values ``c`` (piecewise linear between them)."""
    ei_b, ei_p = _rigidities(link)
    cut = pieces(link, 0.0, link.beam.length_m)
    x = np.array([cut[0][0]] + [v for _, v, _ in cut])
    flex = np.array([1.0 / (ei_p if idx >= 0 else ei_b) for _, _, idx in cut])
    return x, np.concatenate([[0.0], np.cumsum(flex * np.diff(x))])
