"""Feedback laws of flexsim: the hub PD (2.39) and the PZT L-type (2.45), A-type (2.43) and
composite (2.47) velocity feedback. They see only the signals they are given, never MuJoCo.

Every law has ``output(signals: Signals)``; see :mod:`controllers.base`.
"""

from .base import Law, Signals
from .hub import HubPD
from .pzt import CONTROLLERS, PztFeedback

__all__ = ["CONTROLLERS", "HubPD", "Law", "PztFeedback", "Signals"]
