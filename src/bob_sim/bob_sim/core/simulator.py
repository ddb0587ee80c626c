"""BobSimulator: one Bob world stepped at the control rate. ROS-free.

The simulation node wraps it with topics; tests and tools use it directly.
Root modes:
- "free": full physics (what policies face);
- "reference": the pelvis is carried along the reference clip's root path and
  the joints follow PD targets (physics-based tracking with the root held);
  the reference is placed in the world and in time by a `Placement` (a skill
  that starts mid-run starts its clip where Bob is);
- "fixed": the pelvis is pinned where the last reset put it.
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Optional

import mujoco
import numpy as np

from bob_description.model import BobLayout
from bob_description.spec import load_spec
from bob_retarget.clip import Clip
from bob_retarget.sampler import ClipSampler, ReferencePose

from .placement import Placement
from .tasks import Event, EventType, Goal, GoalMonitor
from .world import FLOOR_GEOM, TARGET_BODY, TARGET_GEOM, WorldConfig, build_world

ROOT_MODES = ("free", "reference", "fixed")
RESET_MODES = ("default", "clip")


class CommandError(ValueError):
    """A PD-target command that cannot be applied; the simulation is unchanged."""


@dataclass(frozen=True)
class SimState:
    """Bob's state after a control step, all in the world frame, canonical order."""
    time: float
    step: int
    episode: int
    root_pos: np.ndarray       # (3,)
    root_quat: np.ndarray      # (4,) w x y z
    root_lin_vel: np.ndarray   # (3,) world
    root_ang_vel: np.ndarray   # (3,) world
    joint_pos: np.ndarray      # (J,)
    joint_vel: np.ndarray      # (J,)
    body_pos: np.ndarray       # (B, 3)
    body_quat: np.ndarray      # (B, 4)
    body_lin_vel: np.ndarray   # (B, 3)
    body_ang_vel: np.ndarray   # (B, 3)
    body_contact: np.ndarray   # (B,) bool: touching the floor
    com: np.ndarray            # (3,)
    com_vel: np.ndarray        # (3,)
    fallen: bool
    goal_id: str = ""          # the task goal watched in this step ("" none)


class BobSimulator:
    def __init__(self, config: Optional[WorldConfig] = None, root_mode: str = "free",
                 reference: Optional[Clip] = None):
        self.config = config or WorldConfig.load()
        self.model = build_world(self.config)
        self.data = mujoco.MjData(self.model)
        self.spec = load_spec()
        self.layout = BobLayout.of(self.model, self.spec)
        self.substeps = self.config.physics.substeps
        self.control_dt = self.substeps * self.model.opt.timestep
        self._floor = self.model.geom(FLOOR_GEOM).id
        self._target_mocap = self.model.body_mocapid[self.model.body(TARGET_BODY).id]
        self._target_geom = self.model.geom(TARGET_GEOM).id
        self._geom_to_canonical = np.full(self.model.ngeom, -1)
        body_index = {int(b): i for i, b in enumerate(self.layout.body_ids)}
        for g in range(self.model.ngeom):
            self._geom_to_canonical[g] = body_index.get(int(self.model.geom_bodyid[g]), -1)
        allowed = {self.spec.link_names.index(n) for n in self.config.fall.allowed_contacts}
        self._fall_bodies = np.array([i not in allowed for i in range(len(self.layout.body_ids))])
        self._pelvis = self.model.body("pelvis").id
        self.goals = GoalMonitor(self.model, self.config.strike, self._target_geom)
        self.reference: Optional[ClipSampler] = None
        self.placement = Placement()
        self.set_reference(reference)
        self.set_root_mode(root_mode)
        self.step_count = 0
        self.episode = 0
        self._fixed_root = None
        self._fallen_reported = False
        self.reset()

    # -- configuration -----------------------------------------------------------
    def set_reference(self, clip: Optional[Clip], placement: Optional[Placement] = None) -> None:
        """The clip Bob is meant to follow (ghost, root in root mode "reference"), placed in
        the world and in time; by default its own frame, clip time = simulation time."""
        if clip is not None:
            clip.validate(self.layout)
        if clip is None and getattr(self, "root_mode", None) == "reference":
            raise ValueError("root mode 'reference' needs a reference clip")
        self.reference = ClipSampler(clip) if clip is not None else None
        self.placement = placement or Placement()

    def set_root_mode(self, mode: str) -> None:
        if mode not in ROOT_MODES:
            raise ValueError(f"unknown root mode {mode!r}; expected one of {ROOT_MODES}")
        if mode == "reference" and self.reference is None:
            raise ValueError("root mode 'reference' needs a reference clip")
        self.root_mode = mode

    @property
    def time(self) -> float:
        return float(self.data.time)

    @property
    def num_joints(self) -> int:
        return self.layout.num_joints

    # -- reset ---------------------------------------------------------------------
    def reset(self, mode: str = "default", clip: Optional[Clip] = None, phase: float = 0.0) -> Event:
        """Reset Bob; raise ValueError (simulation unchanged) for a bad request."""
        if mode not in RESET_MODES:
            raise ValueError(f"unknown reset mode {mode!r}; expected one of {RESET_MODES}")
        if mode == "clip":
            if clip is not None:
                clip.validate(self.layout)
            sampler = ClipSampler(clip) if clip is not None else self.reference
            if sampler is None:
                raise ValueError("reset mode 'clip' needs a clip (none given and no reference clip set)")
            if not 0.0 <= phase < 1.0:
                raise ValueError(f"reset phase must be in [0, 1), got {phase}")
        mujoco.mj_resetDataKeyframe(self.model, self.data, self.model.key("stand").id)
        if mode == "clip":
            pose = sampler.sample(phase * sampler.clip.duration)
            self._set_root(pose)
            self.data.qpos[self.layout.qpos_idx] = pose.joint_pos
            self.data.qvel[self.layout.qvel_idx] = pose.joint_vel
            self.data.ctrl[self.layout.actuator_idx] = pose.joint_pos
            if sampler is self.reference:
                self.data.time = phase * sampler.clip.duration
        # A new episode starts the reference in its own frame again (clip time = simulation time).
        self.placement = Placement()
        mujoco.mj_forward(self.model, self.data)
        self._fixed_root = self.data.qpos[self.layout.root_qpos:self.layout.root_qpos + 7].copy()
        self.step_count = 0
        self.episode += 1
        self._fallen_reported = False
        self.goals.set(self.goals.goal, self.time)
        return Event(EventType.RESET, f"episode {self.episode} ({mode})")

    def place_on_reference(self) -> None:
        """Put Bob on the placed reference now, root and joints, positions and velocities:
        reference state initialisation in mid-run. How a trained skill takes over from a
        stand-in whose root was carried: a policy trained from such starts is at home there,
        while the carried stand-in's pose is no state physics would have led to."""
        pose = self.reference_pose()
        self._set_root(pose)
        self.data.qpos[self.layout.qpos_idx] = pose.joint_pos
        self.data.qvel[self.layout.qvel_idx] = pose.joint_vel
        self.data.ctrl[self.layout.actuator_idx] = pose.joint_pos
        mujoco.mj_forward(self.model, self.data)
        self._fallen_reported = False          # a new stretch of full physics: a fall counts again

    def respawn(self, skill: str) -> Event:
        """Recovery after a fall: Bob back on his feet on the placed reference (its pose
        and velocities) where the skill manager put it, time going on. Bob has no policy
        for getting up; a restart in a pose a policy was trained from is what lets the
        run go on, and the RESPAWN event says it happened."""
        was = tuple(self.data.xpos[self._pelvis])
        self.place_on_reference()
        return Event(EventType.RESPAWN, skill, position=was)

    def _set_root(self, pose: ReferencePose) -> None:
        a, v = self.layout.root_qpos, self.layout.root_qvel
        self.data.qpos[a:a + 3] = pose.root_pos
        self.data.qpos[a + 3:a + 7] = pose.root_quat
        self.data.qvel[v:v + 3] = pose.root_lin_vel
        # MuJoCo's free-joint angular velocity is in the body frame.
        rot = np.empty(9)
        mujoco.mju_quat2Mat(rot, pose.root_quat)
        self.data.qvel[v + 3:v + 6] = rot.reshape(3, 3).T @ pose.root_ang_vel

    # -- stepping ------------------------------------------------------------------
    def validate_command(self, targets, margin: Optional[float] = None) -> np.ndarray:
        """The targets as an array; CommandError for a wrong length, NaN or infinity and,
        with `margin` (rad), a target further than that past its joint's range (a
        controller gone wrong: step() would clip it to the range and Bob would act on it)."""
        arr = np.asarray(targets, dtype=float)
        if arr.shape != (self.num_joints,):
            raise CommandError(f"command has {arr.size} joint targets, Bob has {self.num_joints}")
        if not np.all(np.isfinite(arr)):
            bad = [self.layout.joint_names[i] for i in np.flatnonzero(~np.isfinite(arr))]
            raise CommandError(f"command has NaN/inf targets for {bad[:4]}")
        if margin is not None:
            past = self.range_excess(arr)
            bad = np.flatnonzero(past > margin)
            if bad.size:
                lo, hi = self.layout.joint_range.T
                shown = ", ".join(f"{self.layout.joint_names[i]} {arr[i]:.3g} (range [{lo[i]:.2f}, {hi[i]:.2f}])"
                                  for i in bad[:3])
                raise CommandError(f"{bad.size} targets more than {margin:g} rad past their joint ranges: {shown}"
                                   + (", ..." if bad.size > 3 else ""))
        return arr

    def range_excess(self, targets: np.ndarray) -> np.ndarray:
        """Per joint, how far (rad) a target lies past its range; 0 inside it."""
        lo, hi = self.layout.joint_range.T
        return np.maximum(np.maximum(lo - targets, targets - hi), 0.0)

    def step(self, targets) -> list[Event]:
        """Advance one control step with PD targets (rad, canonical order)."""
        arr = self.validate_command(targets)
        lo, hi = self.layout.joint_range.T
        self.data.ctrl[self.layout.actuator_idx] = np.clip(arr, lo, hi)
        events: list[Event] = []
        if self.root_mode == "free" and self.goals.goal is None:
            mujoco.mj_step(self.model, self.data, nstep=self.substeps)
        else:
            # Goals are judged every physics step: a kicking foot moves 35 cm in one
            # control step, enough to pass through a 20 cm target unseen at 30 Hz.
            dt = self.model.opt.timestep
            for _ in range(self.substeps):
                if self.root_mode != "free":
                    self._hold_root(self.data.time + dt)
                mujoco.mj_step(self.model, self.data)
                if self.goals.goal is not None:
                    events += self.goals.update(self.data, self.data.time)
            if self.root_mode != "free":
                self._hold_root(self.data.time)
                mujoco.mj_forward(self.model, self.data)
        self.step_count += 1
        if self.fallen() and not self._fallen_reported:
            self._fallen_reported = True
            events.append(Event(EventType.FALL, "a body other than the feet touched the floor",
                                position=tuple(self.data.xpos[self._pelvis])))
        return events

    def _hold_root(self, t: float) -> None:
        a, v = self.layout.root_qpos, self.layout.root_qvel
        if self.root_mode == "reference":
            self._set_root(self.reference_pose(t))
        else:
            self.data.qpos[a:a + 7] = self._fixed_root
            self.data.qvel[v:v + 6] = 0.0

    # -- goals -----------------------------------------------------------------------
    def set_goal(self, goal: Optional[Goal]) -> None:
        self.goals.set(goal, self.time)
        if goal is not None and goal.position is not None and goal.type != 0:
            self.data.mocap_pos[self._target_mocap] = goal.position
            self.model.geom_size[self._target_geom, 0] = goal.radius
        else:
            self.data.mocap_pos[self._target_mocap] = (0, 0, -10)
        mujoco.mj_kinematics(self.model, self.data)

    # -- observation ---------------------------------------------------------------
    def body_contacts(self) -> np.ndarray:
        touching = np.zeros(len(self.layout.body_ids), dtype=bool)
        con = self.data.contact[: self.data.ncon]
        for g1, g2 in zip(con.geom1, con.geom2):
            if g1 == self._floor or g2 == self._floor:
                i = self._geom_to_canonical[g2 if g1 == self._floor else g1]
                if i >= 0:
                    touching[i] = True
        return touching

    def fallen(self) -> bool:
        if self.root_mode != "free":
            return False
        if self.data.xpos[self._pelvis, 2] < self.config.fall.min_pelvis_height:
            return True
        return bool(np.any(self.body_contacts() & self._fall_bodies))

    def state(self) -> SimState:
        m, d, lay = self.model, self.data, self.layout
        a, v = lay.root_qpos, lay.root_qvel
        rot = d.xmat[self._pelvis].reshape(3, 3)
        lin, ang = np.empty((len(lay.body_ids), 3)), np.empty((len(lay.body_ids), 3))
        vel = np.zeros(6)
        for i, b in enumerate(lay.body_ids):
            mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_XBODY, int(b), vel, 0)
            ang[i], lin[i] = vel[:3], vel[3:]
        return SimState(
            time=self.time, step=self.step_count, episode=self.episode,
            root_pos=d.qpos[a:a + 3].copy(), root_quat=d.qpos[a + 3:a + 7].copy(),
            root_lin_vel=d.qvel[v:v + 3].copy(), root_ang_vel=rot @ d.qvel[v + 3:v + 6],
            joint_pos=d.qpos[lay.qpos_idx].copy(), joint_vel=d.qvel[lay.qvel_idx].copy(),
            body_pos=d.xpos[lay.body_ids].copy(), body_quat=d.xquat[lay.body_ids].copy(),
            body_lin_vel=lin, body_ang_vel=ang, body_contact=self.body_contacts(),
            com=d.subtree_com[self._pelvis].copy(), com_vel=self._com_velocity(),
            fallen=self.fallen(), goal_id=self.goals.goal.id if self.goals.goal is not None else "")

    def _com_velocity(self) -> np.ndarray:
        lay, m, d = self.layout, self.model, self.data
        masses = m.body_mass[lay.body_ids]
        vel = np.zeros(6)
        total = np.zeros(3)
        for b, mass in zip(lay.body_ids, masses):
            mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_BODY, int(b), vel, 0)
            total += mass * vel[3:]
        return total / masses.sum()

    def reference_pose(self, t: Optional[float] = None) -> Optional[ReferencePose]:
        """The placed reference at simulation time t (default: now), world frame."""
        if self.reference is None:
            return None
        p = self.placement
        pose = self.reference.sample(p.clip_time_at(self.time if t is None else t))
        if p.unmoved:
            return pose
        return replace(pose, root_pos=p.point_to_world(pose.root_pos), root_quat=p.quat_to_world(pose.root_quat),
                       root_lin_vel=p.vector_to_world(pose.root_lin_vel),
                       root_ang_vel=p.vector_to_world(pose.root_ang_vel))
