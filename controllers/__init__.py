"""Feedback laws of flexsim: the hub PD (2.39) and the PZT L-type (2.45), A-type (2.43) and
composite (2.47) velocity feedback. They see only the signals they are given, never MuJoCo."""
