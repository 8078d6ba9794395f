"""Reading the chain's signals from MuJoCo's sensors, as NumPy arrays (hub frame, SI)."""

from __future__ import annotations

import numpy as np

from .._mujoco import mujoco


class ChainSignals:
    """Reads the model's signals from ``data`` as NumPy arrays (hub frame, SI).

    ``model``: a model built by :func:`build_model`. Every method reads what the last forward pass
    computed (``data.sensordata``), so all signals describe one and the same state: after
    ``mujoco.mj_forward`` the current one; after ``mujoco.mj_step`` the state at the start of
    that step (the state its controls acted on). The L signal comes from the ``framelinvel``
    sensors with the hub as reference frame: in MuJoCo 4.0.1 they report the rate of change of
    the hub-frame position (checked against finite differences in tests/chain/test_chain.py).
    """

    def __init__(self, model: mujoco.MjModel):
        self.model = model
        S = mujoco.mjtObj.mjOBJ_SENSOR

        def sensor(name: str) -> slice | None:
            k = mujoco.mj_name2id(model, S, name)
            return None if k < 0 else slice(model.sensor_adr[k], model.sensor_adr[k] + model.sensor_dim[k])

        def obj(t, n):
            return mujoco.mj_name2id(model, t, n)

        J, A, T = mujoco.mjtObj.mjOBJ_JOINT, mujoco.mjtObj.mjOBJ_ACTUATOR, mujoco.mjtObj.mjOBJ_TENDON
        self.hub_actuator_id = obj(A, "hub")
        n_seg = 0
        while obj(J, f"hinge{n_seg + 1}") >= 0:
            n_seg += 1
        hinges = [obj(J, f"hinge{j + 1}") for j in range(n_seg)]
        self.hinge_qpos = np.array([model.jnt_qposadr[j] for j in hinges])
        self.hinge_qvel = np.array([model.jnt_dofadr[j] for j in hinges])
        n_p = 0
        while obj(T, f"pzt{n_p + 1}") >= 0:
            n_p += 1
        self.n_patches = n_p
        self.pzt_actuator_ids = np.array([obj(A, f"pzt{i + 1}") for i in range(n_p)], int)
        self._hub_angle, self._hub_rate = sensor("hub_angle"), sensor("hub_rate")
        self._a = [sensor(f"pzt{i + 1}_a") for i in range(n_p)]
        self._v_start = [sensor(f"pzt{i + 1}_start_vel") for i in range(n_p)]
        self._v_end = [sensor(f"pzt{i + 1}_end_vel") for i in range(n_p)]
        self._tip = sensor("tip_pos")
        self._nodes = [sensor(f"node{j}_pos") for j in range(n_seg + 1)]

    def hub_angle(self, data) -> float:
        """Hub angle theta (rad); 0 when the hub is locked."""
        return float(data.sensordata[self._hub_angle][0]) if self._hub_angle else 0.0

    def hub_rate(self, data) -> float:
        """Hub rate theta' (rad/s); 0 when the hub is locked."""
        return float(data.sensordata[self._hub_rate][0]) if self._hub_rate else 0.0

    def a_signal(self, data) -> np.ndarray:
        """(p,) A signals: velocity of tendon ``pzt{i}``, the chain's relative rotation rate of
        the patch ends (rad/s), the FE's ``b_i^T d'``."""
        return np.array([data.sensordata[a][0] for a in self._a])

    def l_signal(self, data) -> np.ndarray:
        """(p,) L signals: ``d/dt [y(end) - y(start)]`` of the patch edges in the hub frame (m/s),
        the FE's ``l_i^T d'``."""
        return np.array([data.sensordata[e][1] - data.sensordata[s][1]
                         for s, e in zip(self._v_start, self._v_end)])

    def tip_position(self, data) -> np.ndarray:
        """(2,) tip (x, y) in the hub frame (m)."""
        return data.sensordata[self._tip][:2].copy()

    def tip_deflection(self, data) -> float:
        """Tip transverse deflection: hub-frame y of site ``tip`` (m)."""
        return float(data.sensordata[self._tip][1])

    def node_positions(self, data) -> np.ndarray:
        """((N+1), 2) node (x, y) in the hub frame (m), hub to tip."""
        return np.array([data.sensordata[n][:2] for n in self._nodes])
