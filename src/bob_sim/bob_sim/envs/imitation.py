"""Imitation (DeepMimic-style) on many Bob worlds at once, composed of named parts.

The environment is a small class over Bob's MJCF that wires its parts together;
each part is its own module, configured from YAML (`ImitationConfig`):
  reference source  which clip frame each world imitates (`reference_source`);
  start states      reference state initialisation, and for some episodes the state
                    another skill hands Bob over in (`transitions`);
  observation       the imitation observation (`observations`) plus each task's inputs;
  reward terms      named, weighted DeepMimic terms (`rewards/`);
  tasks             strike or reach a target, ... (`tasks/`), each with its own reset,
                    observation, reward, successes and failures, blended by its weight;
  terminations      the fall rule (`terminations`), non-finite states, time limits.
What a control step does, for all worlds in bulk:
  targets = reference pose of the next frame + action_scale * action  (residual PD
  targets, which learn several times faster than absolute ones), physics, reward
  terms against the reference, the tasks, early termination, reference state
  initialisation for the worlds that ended, and the next observation.
The interface is the 4 kB one rsl_rl's VecEnv has: num_envs, num_obs,
num_actions, reset() -> obs, step(actions) -> (obs, reward, done, info).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional

import numpy as np

from bob_retarget.clip import load_clip
from bob_retarget.library import resolve_clip

from ..core.config import from_mapping
from ..core.world import WorldConfig
from .batch import BatchWorld
from .dataset_starts import DatasetStarts
from .multi_clip import MultiClipReference, SelectorConfig, SkillSet
from .observations import ObservationBuilder
from .reference import ReferenceTrack
from .reference_source import ClipReference
from .rewards import RewardConfig, RewardTerms
from .rotations import heading, quat_rotate, rotate_yaw
from .state import StepState
from .strike import StrikeConfig
from .tasks import build_task, parse_task
from .terminations import FALL_BODIES, FallDetector
from .transitions import PolicyRecorder, TransitionConfig, TransitionStarts

# DeepMimic's per-joint weights of the pose and velocity terms (humanoid3d/bob.txt "DiffWeight").
JOINT_WEIGHTS = {"chest": 0.5, "neck": 0.3, "hip": 0.5, "knee": 0.3, "ankle": 0.2, "shoulder": 0.3, "elbow": 0.2}
END_EFFECTORS = ("right_foot", "left_foot", "right_hand", "left_hand")
__all__ = ["ImitationConfig", "ImitationEnv", "RewardConfig", "FALL_BODIES", "JOINT_WEIGHTS", "END_EFFECTORS"]


@dataclass
class ImitationConfig:
    clip: str = "walk"
    num_envs: int = 64
    action_scale: float = 0.5              # rad per unit action, around the reference pose
    episode_start_s: float = 0.5           # episode length curriculum (DeepMimic: 0.5 s -> 20 s)
    episode_end_s: float = 20.0
    episode_anneal_samples: float = 5e6
    fall_height: float = 0.01              # m: a fall body this close to the floor has touched it
    # Bodies whose touching the floor ends an episode: None, the pelvis, torso and head (what
    # every policy up to the walk styles trained with), a list, or "all_but_feet", DESIGN.md's
    # fall (DeepMimic's rule). With hands allowed down, the zombie walk learned to stand
    # on all fours (34 cm off its clip after 1.1 M samples, hardly ever "falling").
    fall_bodies: Optional[object] = None
    reward: RewardConfig = field(default_factory=RewardConfig)
    strike: Optional[StrikeConfig] = None  # a strike (or reach) task layered on the imitation
    tasks: list = field(default_factory=list)   # other tasks, each {kind: NAME, ...its settings} (envs/tasks)
    transitions: Optional[TransitionConfig] = None   # some episodes start as a skill switch hands over
    # Several clips, one selected per world by a one-hot that the observation carries
    # (the multi-skill policy; envs/multi_clip.py): replaces `clip` as the reference source.
    selector: Optional[SelectorConfig] = None
    # No reference at all (a policy that picks its own motion: AMP, APP): episodes start in
    # states of this skill set's clips, the observation is Bob's own state (plus the tasks'),
    # and there is nothing to imitate: the reward is the tasks' (env.reward.weights: {}).
    dataset_starts: Optional[str] = None
    action_mode: str = "residual"          # "residual": around the reference's next pose; "absolute":
                                           # action_scale * action is the PD target (the stand pose at 0)
    seed: int = 0

    @classmethod
    def from_dict(cls, d: dict) -> "ImitationConfig":
        d = dict(d)
        reward = from_mapping(RewardConfig, d.pop("reward", {}), "env.reward")
        strike = d.pop("strike", None)
        strike = StrikeConfig.from_dict(strike) if strike else None
        tasks = [dict(t) if isinstance(t, dict) else t for t in d.pop("tasks", None) or []]
        for t in tasks:
            parse_task(t, "env.tasks")        # refuse an unknown kind or setting now, not at the first reset
        transitions = d.pop("transitions", None)
        transitions = TransitionConfig.from_dict(transitions) if transitions else None
        selector = d.pop("selector", None)
        selector = SelectorConfig.from_dict(selector) if selector is not None else None
        if selector is not None and (strike or tasks or transitions):
            raise ValueError("env.selector: a multi-clip env takes no strike, tasks or transitions (yet)")
        cfg = from_mapping(cls, d, "env", reward=reward, strike=strike, tasks=tasks, transitions=transitions,
                           selector=selector)
        if cfg.action_mode not in ("residual", "absolute"):
            raise ValueError(f"env.action_mode: {cfg.action_mode!r}; expected 'residual' or 'absolute'")
        if cfg.dataset_starts is not None:
            if selector is not None or transitions is not None or strike is not None:
                raise ValueError("env.dataset_starts: an env without a reference takes no selector, "
                                 "transitions or strike (use env.tasks)")
            if cfg.reward.weights or cfg.action_mode != "absolute":
                raise ValueError("env.dataset_starts: nothing to imitate, so env.reward.weights must be {} "
                                 "and env.action_mode absolute")
            SkillSet.load(cfg.dataset_starts)
        return cfg

    def task_entries(self) -> list[tuple[str, object]]:
        """Every task of this env as (kind, settings): `strike` first, then `tasks`."""
        return ([(self.strike.kind, self.strike)] if self.strike else []) + [parse_task(t, "env.tasks")
                                                                             for t in self.tasks]


def fall_bodies(setting, layout) -> tuple[str, ...]:
    """A config's fall bodies: None (FALL_BODIES), a list of body names, or "all_but_feet"."""
    if setting is None:
        return FALL_BODIES
    if setting == "all_but_feet":
        return tuple(n for n in layout.body_names if not n.endswith("_foot"))
    if isinstance(setting, str) or not all(isinstance(n, str) for n in setting):
        raise ValueError(f"env.fall_bodies: {setting!r}; expected body names or 'all_but_feet'")
    unknown = sorted(set(setting) - set(layout.body_names))
    if unknown:
        raise ValueError(f"env.fall_bodies: unknown bodies {unknown}; Bob's: {list(layout.body_names)}")
    return tuple(setting)


class ImitationEnv:
    def __init__(self, config: ImitationConfig, world: Optional[WorldConfig] = None, nthread: Optional[int] = None,
                 record_policy: Optional[PolicyRecorder] = None):
        self.cfg = config
        self.world = BatchWorld(config.num_envs, world, nthread=nthread)
        w = self.world
        self.layout = w.layout
        self.num_envs = config.num_envs
        self.num_actions = self.layout.num_joints
        if config.dataset_starts is not None:
            self.reference = DatasetStarts(config.dataset_starts, w.model, self.layout, w.control_dt, self.num_envs)
            self.clip = load_clip(resolve_clip(self.reference.skill_set.clips[0]), self.layout)
        elif config.selector is not None:
            self.reference = MultiClipReference(config.selector, w.model, self.layout, w.control_dt, self.num_envs)
            self.clip = load_clip(resolve_clip(self.reference.skill_set.clips[0]), self.layout)
        else:
            self.clip = load_clip(resolve_clip(config.clip), self.layout)
            self.reference = ClipReference(ReferenceTrack.build(self.clip, w.model, self.layout, w.control_dt),
                                           self.num_envs)
        self.rng = np.random.default_rng(config.seed)
        self.obs_builder = ObservationBuilder(self.layout, w.sensor_layout, getattr(self.reference, "track", None),
                                              reference=config.dataset_starts is None)
        self.rewards = RewardTerms(config.reward)
        self.tasks = [build_task(kind, settings, self) for kind, settings in config.task_entries()]
        self.num_obs = self.obs_builder.size + self.reference.obs_size + sum(t.obs_size for t in self.tasks)
        self.transitions = (TransitionStarts(config.transitions, self.ref, w.model, self.layout, w.control_dt,
                                             self.rng, record_policy) if config.transitions else None)
        names = self.layout.joint_names
        self.joint_w = np.array([next(v for k, v in JOINT_WEIGHTS.items() if k in n) for n in names])
        self.ee_idx = np.array([self.layout.body_names.index(n) for n in END_EFFECTORS])
        self.falls = FallDetector(w.model, self.layout, config.fall_height, fall_bodies(config.fall_bodies,
                                                                                         self.layout))
        self.lo, self.hi = self.layout.joint_range.T
        self.steps = np.zeros(self.num_envs, dtype=np.int64)     # steps in the current episode
        self.samples = 0
        self.nan_resets = 0
        self.report_state = False       # info["state"] each step (set by an AMP style reward)
        self._ctrl = np.zeros((self.num_envs, w.model.nu))

    # -- the parts, by the names the rest of the code uses ----------------------------
    @property
    def ref(self) -> ReferenceTrack:
        """The one clip's reference track (a multi-clip env has one per skill: reference.tracks)."""
        if not isinstance(self.reference, ClipReference):
            raise AttributeError("a multi-clip env has no single reference track; see env.reference.tracks")
        return self.reference.track

    @property
    def frame(self) -> np.ndarray:
        """Absolute reference frame per world."""
        return self.reference.frame

    @frame.setter
    def frame(self, value: np.ndarray) -> None:
        self.reference.frame = value

    @property
    def strike(self):
        """The strike (or reach) task's StrikeTask, or None."""
        return next((t.task for t in self.tasks if t.name == "strike"), None)

    # -- interface ---------------------------------------------------------------
    def reset(self) -> np.ndarray:
        self._reset_worlds(np.arange(self.num_envs))
        return self.observe()

    def reset_at(self, frames: np.ndarray) -> np.ndarray:
        """Start every world on a given reference frame (deterministic evaluation)."""
        return self.reset_on({"frame": frames})

    def reset_on(self, start: dict) -> np.ndarray:
        """Start every world on given starts instead of drawn ones: {"frame": (N,)} and,
        for a reference of several clips or a dataset, {"skill": (N,)} (deterministic
        evaluation on a fixed set)."""
        self._reset_worlds(np.arange(self.num_envs), {k: np.array(v) for k, v in start.items()})
        return self.observe()

    def step(self, actions: np.ndarray, auto_reset: bool = True):
        actions = np.asarray(actions, dtype=float)
        if actions.shape != (self.num_envs, self.num_actions):
            raise ValueError(f"actions have shape {actions.shape}, expected {(self.num_envs, self.num_actions)}")
        bad_action = ~np.all(np.isfinite(actions), axis=1)
        actions = np.where(bad_action[:, None], 0.0, actions)
        if self.cfg.action_mode == "absolute":
            targets = np.clip(self.cfg.action_scale * actions, self.lo, self.hi)
        else:
            targets = np.clip(self.reference.next_joint_pos() + self.cfg.action_scale * actions, self.lo, self.hi)
        self._ctrl[:, self.layout.actuator_idx] = targets
        self.world.step(self._ctrl)
        self.reference.frame += 1
        self.steps += 1
        self.samples += self.num_envs

        step = self.step_state()
        terms = self.rewards.compute(step)
        reward = self.rewards.total(terms)
        events = {"hit": np.zeros(self.num_envs, dtype=bool), "missed": np.zeros(self.num_envs, dtype=bool),
                  "target_open": np.zeros(self.num_envs, dtype=bool)}
        failed = np.zeros(self.num_envs, dtype=bool)
        for t in self.tasks:
            out = t.reward(self, step)
            terms[t.name] = out.reward
            reward = (1 - out.weight) * reward + out.weight * out.reward
            events.update(out.events)
            failed |= t.failure(self)
        nan = ~np.all(np.isfinite(self.world.state), axis=1) | bad_action
        fell = self.fallen() & ~nan
        time_up = (self.steps >= self.max_episode_steps()) | self.reference.ended()
        done = fell | nan | time_up | failed
        reward = np.where(nan, 0.0, reward)
        for t in self.tasks:
            events.update(t.after_step(self, done))
        info = {"terms": terms, "fell": fell, "time_up": time_up & ~fell & ~nan & ~failed, "nan": nan,
                "task_failed": failed & ~nan, "tracking_error": self.tracking_error(step.bob, step.ref),
                "pd_targets": targets, **events}     # the PD targets this step applied (APP judges them)
        if self.report_state:
            # Bob's state after the step, for a discriminator (copied: the ended worlds are reset
            # below); only when asked, it is a copy of every state array each step.
            info["state"] = {k: np.array(v) for k, v in step.bob.items() if k != "local"}
        if isinstance(self.reference, MultiClipReference):
            info["skill"] = self.reference.skill.copy()     # the skill this step imitated
            changed = self.reference.after_step(self.rng, step.bob, fell, done)
            info["selection_changed"] = np.isin(np.arange(self.num_envs), changed) & ~done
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

    def _reset_worlds(self, idx: np.ndarray, start: Optional[dict] = None) -> None:
        """Reference state initialisation: each world starts on a random frame of the clip
        (or, for a share of them, in a state another skill hands over), or on `start`."""
        handover = np.zeros(idx.size, dtype=bool)
        if start is None:
            start = self.reference.sample(self.rng, idx.size)
            if self.transitions is not None:
                handover = self.rng.random(idx.size) < self.cfg.transitions.fraction
        frames = start["frame"] = np.array(start["frame"], dtype=np.int64)
        state = self.reference.start_state(start)
        if handover.any():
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
        self.reference.begin(idx, start, self.rng)
        self.steps[idx] = 0
        for t in self.tasks:
            t.reset(self, idx, frames)

    def observe(self) -> np.ndarray:
        obs = self.obs_builder.build(self.world.qpos, self.world.qvel, self.world.sensors, self.frame,
                                     self.reference.next_targets())
        parts = ([self.reference.observe()] if self.reference.obs_size else []) + [t.observe(self) for t in self.tasks]
        return np.concatenate([obs] + parts, axis=1) if parts else obs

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

    def _reference(self) -> dict:
        return self.reference.state()

    def step_state(self) -> StepState:
        """Bob's and the reference's state, and both in the heading frame, once per step:
        the reward terms, the tasks and the tracking error share them."""
        cur, ref = self.bob_state(), self.reference.state()
        cur["local"] = self._root_relative(cur["body_pos"], cur["root_pos"], cur["root_quat"])
        if ref is not None:
            ref["local"] = self._root_relative(ref["body_pos"], ref["root_pos"], ref["root_quat"])
        return StepState(bob=cur, ref=ref, joint_weights=self.joint_w / self.joint_w.sum(), end_effectors=self.ee_idx)

    def reward_terms(self, cur: dict, ref: dict) -> dict[str, np.ndarray]:
        """The imitation terms from `bob_state()` and `_reference()` (with "local": the
        bodies in the heading frame)."""
        return self.rewards.compute(StepState(bob=cur, ref=ref, joint_weights=self.joint_w / self.joint_w.sum(),
                                              end_effectors=self.ee_idx))

    @staticmethod
    def _root_relative(points: np.ndarray, root_pos: np.ndarray, root_quat: np.ndarray) -> np.ndarray:
        """Points in the root's heading frame (yaw removed), origin at the root."""
        return rotate_yaw(-heading(root_quat), points - root_pos[:, None, :])

    def tracking_error(self, cur: dict, ref: dict) -> dict[str, np.ndarray]:
        """Mean body-position error per world (m): global and root-relative (DESIGN.md's measure);
        zeros where nothing is imitated."""
        if ref is None:
            return {"global": np.zeros(self.num_envs), "root_relative": np.zeros(self.num_envs)}
        glob = np.linalg.norm(cur["body_pos"] - ref["body_pos"], axis=2).mean(1)
        local = np.linalg.norm(cur["local"] - ref["local"], axis=2).mean(1)
        return {"global": glob, "root_relative": local}

    def fallen(self) -> np.ndarray:
        s = self.world.sensor_layout
        return self.falls.fallen(self.world.sensors[:, s.body_pos], self.world.sensors[:, s.body_quat])
