"""Optimal PZT laws on the reduced FE model (placeholder until the designs land)."""

OPTIMAL: tuple = ()


def closed_loop(cfg, G, model, controller):
    raise ValueError(f"controller = {controller!r}: not available")
