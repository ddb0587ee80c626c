"""Many Bob worlds stepped together with `mujoco.rollout`.

One `rollout` call per control step advances every world by its substeps on
all cores (the GIL is released inside), and returns the full physics state and
all sensors in bulk, so observations need no per-world Python. Measured on the
2-core machine: 0.9 of the physics-only bound (shared/ENVIRONMENT.md).
"""
from __future__ import annotations

import os
import time
from dataclasses import dataclass
from typing import Optional

import mujoco
import numpy as np
from mujoco import rollout

from bob_description.model import BobLayout
from bob_description.spec import BobSpec, load_spec

from ..core.world import WorldConfig, world_spec

STATE_SPEC = mujoco.mjtState.mjSTATE_FULLPHYSICS


@dataclass(frozen=True)
class SensorLayout:
    """Slices of the sensordata vector, per body in canonical order."""
    body_pos: np.ndarray      # (B, 3) indices
    body_quat: np.ndarray     # (B, 4)
    body_linvel: np.ndarray   # (B, 3)
    body_angvel: np.ndarray   # (B, 3)
    com: np.ndarray           # (3,)
    com_vel: np.ndarray       # (3,)


def _add_sensors(spec: mujoco.MjSpec, bob: BobSpec) -> None:
    S, O = mujoco.mjtSensor, mujoco.mjtObj
    for link in bob.links:
        for kind, suffix in ((S.mjSENS_FRAMEPOS, "pos"), (S.mjSENS_FRAMEQUAT, "quat"),
                             (S.mjSENS_FRAMELINVEL, "linvel"), (S.mjSENS_FRAMEANGVEL, "angvel")):
            spec.add_sensor(name=f"{link.name}_{suffix}", type=kind, objtype=O.mjOBJ_SITE, objname=link.name)
    spec.add_sensor(name="com", type=S.mjSENS_SUBTREECOM, objtype=O.mjOBJ_BODY, objname="pelvis")
    spec.add_sensor(name="com_vel", type=S.mjSENS_SUBTREELINVEL, objtype=O.mjOBJ_BODY, objname="pelvis")


class BatchWorld:
    def __init__(self, num_worlds: int, config: Optional[WorldConfig] = None, nthread: Optional[int] = None):
        self.config = config or WorldConfig.load()
        self.bob = load_spec()
        spec = world_spec(self.config)
        _add_sensors(spec, self.bob)
        self.model = spec.compile()
        self.layout = BobLayout.of(self.model, self.bob)
        self.num_worlds = num_worlds
        self.substeps = self.config.physics.substeps
        self.control_dt = self.substeps * self.model.opt.timestep
        self.nthread = nthread or os.cpu_count() or 1
        self._datas = [mujoco.MjData(self.model) for _ in range(self.nthread)]
        self._scratch = mujoco.MjData(self.model)
        self._rollout = rollout.Rollout(nthread=self.nthread)
        m = self.model
        self.nstate = mujoco.mj_stateSize(m, STATE_SPEC)
        # FULLPHYSICS layout starts with time, qpos, qvel (checked in tests).
        self.qpos_slice = slice(1, 1 + m.nq)
        self.qvel_slice = slice(1 + m.nq, 1 + m.nq + m.nv)
        self.state = np.zeros((num_worlds, self.nstate))
        self.sensors = np.zeros((num_worlds, m.nsensordata))
        self._state_out = np.zeros((num_worlds, self.substeps, self.nstate))
        self._sensor_out = np.zeros((num_worlds, self.substeps, m.nsensordata))
        # skip_checks needs inputs in their final shapes: one model per world, a
        # control per substep (held constant over the control step).
        self._models = [m] * num_worlds
        self._ctrl = np.zeros((num_worlds, self.substeps, m.nu))
        self.sensor_layout = self._sensor_layout()
        self.physics_seconds = 0.0      # wall-clock inside `rollout`, summed (the trainer's time split)
        stand = m.key("stand").id
        mujoco.mj_resetDataKeyframe(m, self._scratch, stand)
        mujoco.mj_forward(m, self._scratch)
        for i in range(num_worlds):
            self._capture(i)

    def _sensor_layout(self) -> SensorLayout:
        m = self.model

        def idx(name: str) -> np.ndarray:
            s = m.sensor(name)
            return np.arange(int(s.adr[0]), int(s.adr[0]) + int(s.dim[0]))

        names = self.bob.link_names
        return SensorLayout(body_pos=np.stack([idx(f"{n}_pos") for n in names]),
                            body_quat=np.stack([idx(f"{n}_quat") for n in names]),
                            body_linvel=np.stack([idx(f"{n}_linvel") for n in names]),
                            body_angvel=np.stack([idx(f"{n}_angvel") for n in names]),
                            com=idx("com"), com_vel=idx("com_vel"))

    def close(self) -> None:
        self._rollout.close()

    # -- views ---------------------------------------------------------------------
    @property
    def qpos(self) -> np.ndarray:
        return self.state[:, self.qpos_slice]

    @property
    def qvel(self) -> np.ndarray:
        return self.state[:, self.qvel_slice]

    # -- stepping --------------------------------------------------------------------
    def step(self, ctrl: np.ndarray) -> None:
        """Advance every world one control step with actuator targets `ctrl` (N, nu), MuJoCo order."""
        self._ctrl[:] = ctrl[:, None, :]
        start = time.perf_counter()
        self._rollout.rollout(self._models, self._datas, self.state, self._ctrl, nstep=self.substeps,
                              state=self._state_out, sensordata=self._sensor_out, skip_checks=True)
        self.physics_seconds += time.perf_counter() - start
        self.state[:] = self._state_out[:, -1]
        self.sensors[:] = self._sensor_out[:, -1]

    @property
    def substep_sensors(self) -> np.ndarray:
        """(N, substeps, nsensordata): the sensors after each physics step of the last control step."""
        return self._sensor_out

    def set_pose(self, i: int, qpos: np.ndarray, qvel: np.ndarray, ctrl: Optional[np.ndarray] = None) -> None:
        """Put world i into a pose (full qpos/qvel), recomputing its sensors."""
        d = self._scratch
        mujoco.mj_resetData(self.model, d)
        d.qpos[:], d.qvel[:] = qpos, qvel
        if ctrl is not None:
            d.ctrl[:] = ctrl
        mujoco.mj_forward(self.model, d)
        self._capture(i)

    def _capture(self, i: int) -> None:
        mujoco.mj_getState(self.model, self._scratch, self.state[i], STATE_SPEC)
        self.sensors[i] = self._scratch.sensordata
