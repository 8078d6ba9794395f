"""The physical link both models share: the steel beam, the PZT type and where the patches sit.

A :class:`Link` is the narrow parameter set of everything below ``run/``: the FE model and the
MuJoCo chain depend on the beam, the patch type, the patch positions and the hub's own inertia,
never on the feedback gains, the maneuver or the sensing chain. It is frozen and hashable, so
caches key on it: changing a gain does not re-assemble the FE model or re-tune the chain.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..config import Beam, Pzt


@dataclass(frozen=True)
class PatchSite:
    """Where one patch pair sits: ``start_m`` is its hub-side edge (m from the hub axis)."""

    start_m: float


@dataclass(frozen=True)
class Link:
    """Beam, PZT type, patch sites (configuration order) and the hub's own inertia (kg m^2)."""

    beam: Beam
    pzt: Pzt
    patches: tuple[PatchSite, ...]
    hub_inertia_kg_m2: float

    @classmethod
    def of(cls, cfg) -> "Link":
        """The link of a :class:`flexsim.config.Config` (a Link is returned as it is)."""
        if isinstance(cfg, cls):
            return cfg
        return cls(cfg.beam, cfg.pzt, tuple(PatchSite(p.start_m) for p in cfg.patches),
                   cfg.hub.inertia_kg_m2)

    def patch_intervals(self) -> list[tuple[float, float]]:
        """``[(start_m, end_m), ...]`` of every patch, in configuration order."""
        return [(p.start_m, p.start_m + self.pzt.length_m) for p in self.patches]
