"""The experiment's sensing chain (Chapter 5, Appendix B), NumPy/SciPy only.

``shapetape``: zone curvatures of the beam with noise, bias and quantisation, and the shape rebuilt
from them by integrating the Frenet-Serret relations (B.3)-(B.5). ``differentiator``: the
least-squares FIR differentiator. ``filters``: the Butterworth low-pass, sample by sample.
``delay``: the transport delay of the half-duplex serial link. ``loop``: the whole chain sampled at
100 Hz, from true beam angles to the velocity signals the controllers are given.
"""
