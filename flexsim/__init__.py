"""flexsim: a slewing flexible link with PZT vibration control, in MuJoCo and in finite elements.

Rooms (data flows one way): ``config`` -> ``section`` -> ``fe`` / ``eigen`` (NumPy only) ->
the MuJoCo chain builder -> the simulation loop -> logging and plots. Feedback laws live in the
top-level ``controllers`` package.
"""

__version__ = "0.1.0"
