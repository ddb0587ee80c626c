"""Imitation (DeepMimic-style) on many Bob worlds at once, with optional task terms.

An environment is this small class over Bob's MJCF; its reward is a weighted sum
of named terms whose weights and scales are data (`ImitationConfig`, from YAML).
What it does each control step, for all worlds in bulk:
  targets = reference pose of the next frame + action_scale * action  (residual PD
  targets, which learn several times faster than absolute ones), physics, reward
  terms against the reference, early termination (pelvis, torso or head on the
  floor: DeepMimic's fall rule), reference state initialisation for the worlds
  that ended, and the next observation.
The interface is the 4 kB one rsl_rl's VecEnv has: num_envs, num_obs,
num_actions, reset() -> obs, step(actions) -> (obs, reward, done, info).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional

import mujoco
import numpy as np

from bob_retarget.clip import load_clip
from bob_retarget.library import resolve_clip

from ..config import from_mapping
from ..world import WorldConfig
from .batch import BatchWorld
from .observations import ObservationBuilder
from .reference import ReferenceTrack
from .rotations import heading, quat_angle, quat_conj, quat_mul, quat_rotate, rotate_yaw
from .strike import StrikeConfig, StrikeTask
from .transitions import PolicyRecorder, TransitionConfig, TransitionStarts

# DeepMimic's per-joint weights of the pose and velocity terms (humanoid3d/bob.txt "DiffWeight").
JOINT_WEIGHTS = {"chest": 0.5, "neck": 0.3, "hip": 0.5, "knee": 0.3, "ankle": 0.2, "shoulder": 0.3, "elbow": 0.2}
END_EFFECTORS = ("right_foot", "left_foot", "right_hand", "left_hand")
FALL_BODIES = ("pelvis", "torso", "head")


@dataclass
class RewardConfig:
    """DeepMimic's imitation reward (its code, not its paper: the paper has no root term).

    weights: pose 0.5, velocity 0.05, end_effector 0.15, root 0.2, com 0.1
    scales:  pose 2, velocity 0.1, end_effector 40, root 5, com 10
    (DESIGN.md lists 10 for the end-effector scale; DeepMimic's code uses 40 on the
    sum of squared end-effector distances, which separates 5 cm from 10 cm errors
    far better: exp(-40*4*0.0025) = 0.67 against exp(-40*4*0.01) = 0.20.)
    """
    weights: dict = field(default_factory=lambda: {"pose": 0.5, "velocity": 0.05, "end_effector": 0.15,
                                                   "root": 0.2, "com": 0.1})
    scales: dict = field(default_factory=lambda: {"pose": 2.0, "velocity": 0.1, "end_effector": 40.0,
                                                  "root": 5.0, "com": 10.0})


@dataclass
class ImitationConfig:
    clip: str = "walk"
    num_envs: int = 64
    action_scale: float = 0.5              # rad per unit action, around the reference pose
    episode_start_s: float = 0.5           # episode length curriculum (DeepMimic: 0.5 s -> 20 s)
    episode_end_s: float = 20.0
    episode_anneal_samples: float = 5e6
    fall_height: float = 0.01              # m: a fall body this close to the floor has touched it
    reward: RewardConfig = field(default_factory=RewardConfig)
    strike: Optional[StrikeConfig] = None  # a strike task layered on the imitation
    transitions: Optional[TransitionConfig] = None   # some episodes start as a skill switch hands over
    seed: int = 0

    @classmethod
    def from_dict(cls, d: dict) -> "ImitationConfig":
        d = dict(d)
        reward = from_mapping(RewardConfig, d.pop("reward", {}), "env.reward")
        strike = d.pop("strike", None)
        strike = StrikeConfig.from_dict(strike) if strike else None
        transitions = d.pop("transitions", None)
        transitions = TransitionConfig.from_dict(transitions) if transitions else None
        return from_mapping(cls, d, "env", reward=reward, strike=strike, transitions=transitions)


class ImitationEnv:
    def __init__(self, config: ImitationConfig, world: Optional[WorldConfig] = None, nthread: Optional[int] = None,
                 record_policy: Optional[PolicyRecorder] = None):
        self.cfg = config
        self.world = BatchWorld(config.num_envs, world, nthread=nthread)
        w = self.world
        self.layout = w.layout
        self.num_envs = config.num_envs
        self.num_actions = self.layout.num_joints
        self.clip = load_clip(resolve_clip(config.clip), self.layout)
        self.ref = ReferenceTrack.build(self.clip, w.model, self.layout, w.control_dt)
        self.rng = np.random.default_rng(config.seed)
        self.obs_builder = ObservationBuilder(self.layout, w.sensor_layout, self.ref)
        self.strike = (StrikeTask(config.strike, w.model, self.layout, config.num_envs, self.rng, self.ref)
                       if config.strike else None)
        self.num_obs = self.obs_builder.size + (self.strike.obs_size if self.strike else 0)
        self.transitions = (TransitionStarts(config.transitions, self.ref, w.model, self.layout, w.control_dt,
                                             self.rng, record_policy) if config.transitions else None)
        names = self.layout.joint_names
        self.joint_w = np.array([next(v for k, v in JOINT_WEIGHTS.items() if k in n) for n in names])
        self.ee_idx = np.array([self.layout.body_names.index(n) for n in END_EFFECTORS])
        self._fall_geoms = self._fall_geometry(w.model)
        self.lo, self.hi = self.layout.joint_range.T
        self.frame = np.zeros(self.num_envs, dtype=np.int64)     # absolute reference frame per world
        self.steps = np.zeros(self.num_envs, dtype=np.int64)     # steps in the current episode
        self.samples = 0
        self.nan_resets = 0
        self._ctrl = np.zeros((self.num_envs, w.model.nu))

    # -- interface ---------------------------------------------------------------
    def reset(self) -> np.ndarray:
        self._reset_worlds(np.arange(self.num_envs))
        return self.observe()

    def reset_at(self, frames: np.ndarray) -> np.ndarray:
        """Start every world on a given reference frame (deterministic evaluation)."""
        self._reset_worlds(np.arange(self.num_envs), np.asarray(frames, dtype=np.int64))
        return self.observe()

    def step(self, actions: np.ndarray, auto_reset: bool = True):
        actions = np.asarray(actions, dtype=float)
        if actions.shape != (self.num_envs, self.num_actions):
            raise ValueError(f"actions have shape {actions.shape}, expected {(self.num_envs, self.num_actions)}")
        bad_action = ~np.all(np.isfinite(actions), axis=1)
        actions = np.where(bad_action[:, None], 0.0, actions)
        i_next, _ = self.ref.index(self.frame + 1)
        targets = np.clip(self.ref.joint_pos[i_next] + self.cfg.action_scale * actions, self.lo, self.hi)
        self._ctrl[:, self.layout.actuator_idx] = targets
        self.world.step(self._ctrl)
        self.frame += 1
        self.steps += 1
        self.samples += self.num_envs

        # Bob's and the reference's state, and both in the heading frame, once per step:
        # the reward terms and the tracking error share them.
        cur, ref = self.bob_state(), self._reference()
        cur["local"] = self._root_relative(cur["body_pos"], cur["root_pos"], cur["root_quat"])
        ref["local"] = self._root_relative(ref["body_pos"], ref["root_pos"], ref["root_quat"])
        terms = self.reward_terms(cur, ref)
        reward = sum(self.cfg.reward.weights[k] * v for k, v in terms.items())
        hit = np.zeros(self.num_envs, dtype=bool)
        if self.strike is not None:
            s = self.world.sensor_layout
            sens = self.world.substep_sensors
            task, hit = self.strike.update(sens[:, :, s.body_pos], sens[:, :, s.body_quat],
                                           sens[:, :, s.body_linvel], sens[:, :, s.body_angvel], self.frame)
            terms["strike"] = task
            wt = self.strike.weight(self.samples)
            reward = (1 - wt) * reward + wt * task
        nan = ~np.all(np.isfinite(self.world.state), axis=1) | bad_action
        fell = self.fallen() & ~nan
        time_up = self.steps >= self.max_episode_steps()
        if not self.ref.loop:
            time_up |= self.frame >= self.ref.num_frames - 1
        done = fell | nan | time_up
        reward = np.where(nan, 0.0, reward)
        # Strike outcomes: `missed`, a looping clip's target replaced unhit; `open`, an
        # episode ending on a target whose moment had come, unhit (its reset hides it).
        missed = open_ = np.zeros(self.num_envs, bool)
        if self.strike is not None:
            a = self.layout.root_qpos
            missed = self.strike.advance(self.frame, self.world.qpos[:, a:a + 3], self.world.qpos[:, a + 3:a + 7])
            open_ = done & self.strike.pending_missed(self.frame)
            self.strike.score(hit, missed, open_)
        info = {"terms": terms, "fell": fell, "time_up": time_up & ~fell & ~nan, "nan": nan,
                "tracking_error": self.tracking_error(cur, ref), "hit": hit, "missed": missed, "target_open": open_}
        if nan.any():
            self.nan_resets += int(nan.sum())
        ended = np.flatnonzero(done)
        if ended.size and auto_reset:
            self._reset_worlds(ended)
        obs = self.observe()
        # A finite state can still give a non-finite observation (a degenerate quaternion,
        # a sensor after MuJoCo reset a diverged world itself): such a world is a NaN
        # episode as well. Left in, it reaches the rollout and makes every weight NaN.
        bad = ~np.all(np.isfinite(obs), axis=1) & ~done
        if bad.any():
            self.nan_resets += int(bad.sum())
            info["nan"] = nan | bad
            done, reward = done | bad, np.where(bad, 0.0, reward)
            if auto_reset:
                self._reset_worlds(np.flatnonzero(bad))
                obs = self.observe()
        return obs, reward, done, info

    def close(self) -> None:
        self.world.close()

    # -- pieces ------------------------------------------------------------------
    def max_episode_steps(self) -> int:
        c = self.cfg
        a = min(1.0, self.samples / max(c.episode_anneal_samples, 1.0))
        return int(round((c.episode_start_s + a * (c.episode_end_s - c.episode_start_s)) / self.world.control_dt))

    def _reset_worlds(self, idx: np.ndarray, frames: Optional[np.ndarray] = None) -> None:
        """Reference state initialisation: each world starts on a random frame of the clip."""
        last = self.ref.num_frames if self.ref.loop else self.ref.num_frames - 1
        r = self.ref
        handover = np.zeros(idx.size, dtype=bool)
        if frames is None:
            frames = self.rng.integers(0, last, size=idx.size)
            if self.transitions is not None:
                handover = self.rng.random(idx.size) < self.cfg.transitions.fraction
        frames = np.array(frames, dtype=np.int64)
        # Reference state initialisation: Bob in the reference's state at each start frame ...
        state = {"root_pos": r.root_pos[frames], "root_quat": r.root_quat[frames], "joint_pos": r.joint_pos[frames],
                 "root_lin_vel": r.root_lin_vel[frames],
                 "root_ang_vel": quat_rotate(quat_conj(r.root_quat[frames]), r.root_ang_vel[frames]),
                 "joint_vel": r.joint_vel[frames]}
        if handover.any():
            # ... or, for some, in another skill's state, handed over as a switch does.
            frames[handover], other = self.transitions.sample(int(handover.sum()))
            for k, v in other.items():
                state[k][handover] = v
        m, lay = self.world.model, self.layout
        qpos, qvel = np.zeros(m.nq), np.zeros(m.nv)
        a, v = lay.root_qpos, lay.root_qvel
        for j, i in enumerate(idx):
            qpos[a:a + 3], qpos[a + 3:a + 7] = state["root_pos"][j], state["root_quat"][j]
            qpos[lay.qpos_idx] = state["joint_pos"][j]
            qvel[v:v + 3], qvel[v + 3:v + 6] = state["root_lin_vel"][j], state["root_ang_vel"][j]
            qvel[lay.qvel_idx] = state["joint_vel"][j]
            self._ctrl[i, lay.actuator_idx] = state["joint_pos"][j]
            self.world.set_pose(int(i), qpos, qvel, self._ctrl[i])
        self.frame[idx] = frames
        self.steps[idx] = 0
        if self.strike is not None:
            a = lay.root_qpos
            self.strike.reset(idx, frames, self.world.qpos[idx, a:a + 3], self.world.qpos[idx, a + 3:a + 7])

    def observe(self) -> np.ndarray:
        obs = self.obs_builder.build(self.world.qpos, self.world.qvel, self.world.sensors, self.frame)
        if self.strike is None:
            return obs
        a = self.layout.root_qpos
        q = self.world.qpos
        return np.concatenate([obs, self.strike.observe(q[:, a:a + 3], q[:, a + 3:a + 7])], axis=1)

    def bob_state(self) -> dict:
        """Bob's state per world (root angular velocity in the world frame)."""
        w, lay, s = self.world, self.layout, self.world.sensor_layout
        qpos, qvel, sens = w.qpos, w.qvel, w.sensors
        a = lay.root_qpos
        return dict(root_pos=qpos[:, a:a + 3], root_quat=qpos[:, a + 3:a + 7],
                    root_lin_vel=qvel[:, lay.root_qvel:lay.root_qvel + 3],
                    root_ang_vel=quat_rotate(qpos[:, a + 3:a + 7], qvel[:, lay.root_qvel + 3:lay.root_qvel + 6]),
                    joint_pos=qpos[:, lay.qpos_idx], joint_vel=qvel[:, lay.qvel_idx],
                    body_pos=sens[:, s.body_pos], body_quat=sens[:, s.body_quat],
                    com_vel=sens[:, s.com_vel])

    def _reference(self):
        i, _ = self.ref.index(self.frame)
        off = self.ref.offset(self.frame)
        r = self.ref
        return dict(root_pos=r.root_pos[i] + off, root_quat=r.root_quat[i], root_lin_vel=r.root_lin_vel[i],
                    root_ang_vel=r.root_ang_vel[i], joint_pos=r.joint_pos[i], joint_vel=r.joint_vel[i],
                    body_pos=r.body_pos[i] + off[:, None, :], com_vel=r.com_vel[i])

    def reward_terms(self, cur: dict, ref: dict) -> dict[str, np.ndarray]:
        """DeepMimic's terms from `bob_state()` and `_reference()` (with "local": the
        bodies in the heading frame)."""
        sc = self.cfg.reward.scales
        w = self.joint_w / self.joint_w.sum()
        root_rot_err = quat_angle(quat_mul(cur["root_quat"], quat_conj(ref["root_quat"]))) ** 2
        pose_err = ((cur["joint_pos"] - ref["joint_pos"]) ** 2 * w).sum(1) * 3 + root_rot_err
        vel_err = ((cur["joint_vel"] - ref["joint_vel"]) ** 2 * w).sum(1) * 3
        ee_err = ((cur["local"][:, self.ee_idx] - ref["local"][:, self.ee_idx]) ** 2).sum((1, 2))
        root_err = (((cur["root_pos"] - ref["root_pos"]) ** 2).sum(1) + 0.1 * root_rot_err
                    + 0.01 * ((cur["root_lin_vel"] - ref["root_lin_vel"]) ** 2).sum(1)
                    + 0.001 * ((cur["root_ang_vel"] - ref["root_ang_vel"]) ** 2).sum(1))
        com_err = ((cur["com_vel"] - ref["com_vel"]) ** 2).sum(1)
        return {"pose": np.exp(-sc["pose"] * pose_err), "velocity": np.exp(-sc["velocity"] * vel_err),
                "end_effector": np.exp(-sc["end_effector"] * ee_err), "root": np.exp(-sc["root"] * root_err),
                "com": np.exp(-sc["com"] * com_err)}

    @staticmethod
    def _root_relative(points: np.ndarray, root_pos: np.ndarray, root_quat: np.ndarray) -> np.ndarray:
        """Points in the root's heading frame (yaw removed), origin at the root."""
        return rotate_yaw(-heading(root_quat), points - root_pos[:, None, :])

    def tracking_error(self, cur: dict, ref: dict) -> dict[str, np.ndarray]:
        """Mean body-position error per world (m): global and root-relative (DESIGN.md's measure)."""
        glob = np.linalg.norm(cur["body_pos"] - ref["body_pos"], axis=2).mean(1)
        local = np.linalg.norm(cur["local"] - ref["local"], axis=2).mean(1)
        return {"global": glob, "root_relative": local}

    # -- falls -----------------------------------------------------------------------
    def _fall_geometry(self, model: mujoco.MjModel):
        """(body index, geom local centre, local axis * half length, radius) of the fall bodies' geoms."""
        out = []
        for name in FALL_BODIES:
            bid = model.body(name).id
            b = self.layout.body_names.index(name)
            for g in range(model.ngeom):
                if model.geom_bodyid[g] != bid:
                    continue
                rot = np.empty(9)
                mujoco.mju_quat2Mat(rot, model.geom_quat[g])
                half = model.geom_size[g, 1] if model.geom_type[g] == mujoco.mjtGeom.mjGEOM_CAPSULE else 0.0
                out.append((b, model.geom_pos[g].copy(), rot.reshape(3, 3)[:, 2] * half, model.geom_size[g, 0]))
        return out

    def fallen(self) -> np.ndarray:
        s = self.world.sensor_layout
        pos, quat = self.world.sensors[:, s.body_pos], self.world.sensors[:, s.body_quat]
        low = np.full(self.num_envs, np.inf)
        for b, centre, axis, radius in self._fall_geoms:
            c = pos[:, b] + quat_rotate(quat[:, b], np.broadcast_to(centre, (self.num_envs, 3)))
            ax = quat_rotate(quat[:, b], np.broadcast_to(axis, (self.num_envs, 3)))
            low = np.minimum(low, c[:, 2] - np.abs(ax[:, 2]) - radius)
        return low < self.cfg.fall_height
