"""Actuator placement and gain design (thesis Chapter 3), NumPy/SciPy only.

- :mod:`flexsim.analysis.design.maps`: batched, mode-tracked damped eigenvalues of the clamped link with
  PZT velocity feedback, over a grid of gains and a sweep of patch positions; feasibility
  (3.3)-(3.4) and the best gains per mode.
- :mod:`flexsim.analysis.design.thesis`: the thesis's 7-element study (Figs. 3.2-3.9, Table 4.3).
- :mod:`flexsim.analysis.design.joint`: positions and gains of three patches chosen together.
- the PNG figures (matplotlib, Agg) are drawn by :mod:`flexsim.output.figures.design`.
"""
