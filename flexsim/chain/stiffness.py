"""Hinge stiffnesses and PZT tendon weights of the chain, from the link's bending compliance.

Every stiffness and weight here is an integral of ``dx / EI`` over a stretch of the link
(:func:`flexsim.link.compliance`, the one home of that integral). NumPy only.
"""

from __future__ import annotations

import numpy as np

from ..config.schema import PATCH_EDGE_TOL
from ..link import compliance, moment_compliance
from .geometry import hinge_regions

def bar_chain_stiffness(link, nodes: np.ndarray) -> np.ndarray:
    """Untuned hinge stiffnesses (N,) N m/rad: ``k_j = 1 / int_{region j} dx/EI`` (series average).

    For a uniform beam this is EI over the mean of the two adjacent segment lengths, and 2EI/l_1
    at the root (errata: the root region is half a segment long).
    """
    return np.array([1.0 / compliance(link, a, b) for a, b in hinge_regions(nodes)])


def patch_weights(link, nodes: np.ndarray, stiffness: np.ndarray) -> np.ndarray:
    """(p, N) tendon coefficients: patch i's generalised force per volt on hinge j is ``c w_ij``.

    A constant patch moment ``m = c V`` bends the FE beam with curvature ``m/EI`` over the patch
    only, so per unit ``c V`` its static tip slope is ``S = int_patch dx/EI`` and its tip
    deflection ``D = int_patch (L - x) dx/EI``. The chain's static hinge angles are
    ``q_j = c V w_ij / k_j``, its tip slope ``sum_j q_j`` and deflection ``sum_j q_j (L - x_j)``.

    Start from ``w0_ij = k_j int_{region j within patch i} dx/EI`` (:func:`hinge_regions`; the
    last region extended to the free end): hinge j turns by exactly the FE curvature integrated
    over its share of the patch, which matches ``S``, and ``D`` when the hinges sit at the
    centres of their shares (equal segments inside the patch). With the ``midpoints`` layout
    and the patch hinges' bar-chain stiffness (the tuning leaves them alone), ``w0 = 1`` on the
    hinges inside an interior patch and 0 elsewhere; with ``nodes``, the edge hinges get the
    patch's share of their compliance. Then the minimum-norm correction of ``w0`` on the hinges
    at and inside the patch that meets both equations exactly (zero to rounding for an
    interior patch; a patch at the free end has no hinge at its far edge and is corrected:
    with ``midpoints`` at N = 20, w = 4/3 on its one hinge).
    """
    regions = hinge_regions(nodes)
    regions[-1, 1] = nodes[-1]
    x = nodes[:-1]
    length = link.beam.length_m
    tol = PATCH_EDGE_TOL * length
    w = np.zeros((len(link.patches), len(x)))
    for i, (s, e) in enumerate(link.patch_intervals()):
        w0 = np.array([stiffness[j] * compliance(link, a, b, patch=i)
                       for j, (a, b) in enumerate(regions)])
        on = np.nonzero((x >= s - tol) & (x <= e + tol) & (w0 != 0))[0]
        A = np.stack([1.0 / stiffness[on], (length - x[on]) / stiffness[on]])
        target = np.array([compliance(link, s, e, patch=i), moment_compliance(link, s, e)])
        w[i] = w0
        w[i, on] += np.linalg.pinv(A) @ (target - A @ w0[on])
    return np.where(np.abs(w - 1.0) < 1e-12, 1.0, w)


def patch_hinges(link, nodes: np.ndarray) -> np.ndarray:
    """(N,) bool: hinges whose region lies wholly inside a patch. The tuning leaves their
    stiffness at the bar-chain value ``EI_patch / region length``, so their tendon weight stays
    exactly 1 and the patch's local compliance exactly FE's."""
    tol = PATCH_EDGE_TOL * link.beam.length_m
    return np.array([any(a >= s - tol and b <= e + tol for s, e in link.patch_intervals())
                     for a, b in hinge_regions(nodes)], bool)
