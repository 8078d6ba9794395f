"""The control engineer's layer: the linearised plant as a python-control ``StateSpace``
(:mod:`.plants`), saving and loading it (:mod:`.io`), and the optimal designs, LQR and LQG, on
the reduced FE model (:mod:`.design`).

    import flexsim.linear as lin
    G = lin.plant(cfg, model="fe")              # or "mujoco"; controller=... closes the PZT loop
    lin.save("p.npz", G); G2 = lin.load("p.npz")

It sits above ``experiment`` and below ``run``: the plant needs ``fe`` and ``chain``, and the run
dispatcher needs the LQR/LQG designs to run them (tests/test_layers.py).
"""

from .api import plant
from .io import load, metadata, save
from .plants import HUB_INPUT, MODELS, fe_plant, mujoco_plant, oscillatory_modes

__all__ = ["HUB_INPUT", "MODELS", "fe_plant", "load", "metadata", "mujoco_plant",
           "oscillatory_modes", "plant", "save"]
