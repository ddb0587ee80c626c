"""The multi-clip reference source: several clips, one selected per world by a one-hot.

Training for a multi-skill policy (the original work's third task): reference state
initialisation draws a clip and a frame; within an episode the selection changes
at random times, each selection held U[hold_s] seconds (the original: a 7.5 s mean).
At a change the new clip's reference starts on the frame nearest Bob's pose (the
skill manager's matcher, `FrameMatcher`) and its root position and heading are
placed on Bob, as the original synced them; a one-shot clip that reaches its end
hands over the same way instead of ending the episode. Each world keeps a
placement (a turn about the vertical and a shift on the floor) that carries its
clip's reference to where Bob took it up.

A skill set (which clips, in the one-hot's order) is data: a YAML per set in
bob_sim/config/skill_sets/. A skill may say where a change may take it up and leave
it (acrobatics: a flip is entered standing, at its cycle's start, and left only once
it has landed, at its cycle's end; a walk anywhere): per skill, `frames: [first, end)`
are the frames a change may start it on, and `leave: cycle_end` holds a due change
until the running cycle ends (the original switched every skill at a cycle boundary;
for walks at once is as good and this keeps the walk styles' training unchanged).
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Optional

import numpy as np
import yaml

from bob_description.paths import share_path
from bob_retarget.clip import load_clip
from bob_retarget.library import resolve_clip

from ..core.config import from_mapping
from .matching import FrameMatcher
from .reference import ReferenceTrack
from .rotations import heading, quat_conj, quat_mul, quat_rotate, rotate_yaw, yaw_quat
from .switch_focus import SwitchFocus, SwitchFocusConfig


LEAVE_RULES = ("any", "cycle_end")


@dataclass(frozen=True)
class SkillSet:
    name: str
    skills: tuple          # skill names, the one-hot's order
    clips: tuple           # the clip each imitates
    frames: tuple = ()     # per skill: (first, end) frames a change may start it on, or None (all)
    leave: tuple = ()      # per skill: "any" (a change takes it over at once) or "cycle_end"

    def entry_frames(self, i: int) -> Optional[tuple]:
        return self.frames[i] if self.frames else None

    def leave_rule(self, i: int) -> str:
        return self.leave[i] if self.leave else "any"

    @classmethod
    def load(cls, name_or_path: str) -> "SkillSet":
        path = Path(name_or_path)
        if not path.suffix:
            path = share_path("bob_sim", "config", "skill_sets", f"{name_or_path}.yaml",
                              source_root=Path(__file__).resolve().parent.parent.parent)
        try:
            data = yaml.safe_load(Path(path).read_text()) or {}
        except OSError as exc:
            raise ValueError(f"skill set {name_or_path!r}: {exc}") from exc
        entries = data.get("skills") or []
        if len(entries) < 2 or not all(isinstance(e, dict) and "name" in e and "clip" in e for e in entries):
            raise ValueError(f"skill set {path}: needs at least two skills, each {{name: ..., clip: ...}}")
        names = tuple(str(e["name"]) for e in entries)
        if len(set(names)) != len(names):
            raise ValueError(f"skill set {path}: a skill name is repeated: {list(names)}")
        for e in entries:
            unknown = set(e) - {"name", "clip", "frames", "leave"}
            if unknown:
                raise ValueError(f"skill set {path}: skill {e['name']!r} has unknown keys {sorted(unknown)} "
                                 "(known: name, clip, frames, leave)")
        return cls(name=str(data.get("name", path.stem)), skills=names, clips=tuple(str(e["clip"]) for e in entries),
                   frames=tuple(_frames(e, path) for e in entries), leave=tuple(_leave(e, path) for e in entries))


def _frames(entry: dict, path) -> Optional[tuple]:
    f = entry.get("frames")
    if f is None:
        return None
    if not (isinstance(f, (list, tuple)) and len(f) == 2 and all(isinstance(v, int) and not isinstance(v, bool)
                                                                 for v in f) and 0 <= f[0] < f[1]):
        raise ValueError(f"skill set {path}: skill {entry['name']!r}: frames must be [first, end) with "
                         f"0 <= first < end, got {f!r}")
    return (int(f[0]), int(f[1]))


def _leave(entry: dict, path) -> str:
    rule = entry.get("leave", "any")
    if rule not in LEAVE_RULES:
        raise ValueError(f"skill set {path}: skill {entry['name']!r}: leave must be one of {list(LEAVE_RULES)}, "
                         f"got {rule!r}")
    return rule


@dataclass
class SelectorConfig:
    skill_set: str = "walk_styles"        # a set's name (config/skill_sets/NAME.yaml) or a YAML path
    hold_s: tuple = (5.0, 10.0)           # each selection held U[a, b] s (the original: a 7.5 s mean)
    velocity_weight: float = 0.1          # the frame matcher's, as the skill manager's switch.velocity_weight
    focus: Optional[SwitchFocusConfig] = None   # draw changes by their fall rate (envs.switch_focus); None: uniformly

    @classmethod
    def from_dict(cls, d: dict) -> "SelectorConfig":
        d = dict(d)
        focus = d.pop("focus", None)
        cfg = from_mapping(cls, d, "env.selector",
                           focus=SwitchFocusConfig.from_dict(focus) if focus is not None else None)
        lo, hi = (float(v) for v in cfg.hold_s)
        if not 0 < lo <= hi:
            raise ValueError(f"env.selector.hold_s: {list(cfg.hold_s)}; expected 0 < a <= b")
        SkillSet.load(cfg.skill_set)          # a missing or malformed set is refused with the config
        return cfg


def entry_frames(track: ReferenceTrack, frames: Optional[tuple], clip: str) -> range:
    """The frames a change may start `track` on: the skill set's window, else every
    frame of a loop and all but a one-shot clip's last."""
    last = track.num_frames if track.loop else track.num_frames - 1
    if frames is None:
        return range(last)
    if frames[1] > last:
        raise ValueError(f"clip {clip!r}: frames {list(frames)} run past its {last} frames a change may start on")
    return range(*frames)


class MultiClipReference:
    def __init__(self, cfg: SelectorConfig, model, layout, control_dt: float, num_envs: int):
        self.cfg = cfg
        self.skill_set = SkillSet.load(cfg.skill_set)
        self.tracks = [ReferenceTrack.build(load_clip(resolve_clip(c), layout), model, layout, control_dt)
                       for c in self.skill_set.clips]
        self.matchers = [FrameMatcher(t, entry_frames(t, self.skill_set.entry_frames(i), self.skill_set.clips[i]),
                                      cfg.velocity_weight) for i, t in enumerate(self.tracks)]
        self.at_cycle_end_only = np.array([self.skill_set.leave_rule(i) == "cycle_end"
                                           for i in range(len(self.tracks))])
        self.dt = control_dt
        self.num_skills = len(self.tracks)
        self.frame = np.zeros(num_envs, dtype=np.int64)       # absolute frame within the selected clip
        self.skill = np.zeros(num_envs, dtype=np.int64)       # the selected clip per world
        self.turn = np.zeros(num_envs)                        # placement: yaw about the vertical ...
        self.shift = np.zeros((num_envs, 3))                  # ... then this shift (z stays 0)
        self.hold = np.zeros(num_envs, dtype=np.int64)        # steps left before the selection changes
        self.changed = np.zeros(num_envs, dtype=bool)         # selection changed on the last step
        self.focus = (SwitchFocus(cfg.focus, len(self.tracks), num_envs, control_dt)
                      if cfg.focus is not None else None)
        # Every track's frames, stacked: row `start[c] + i` is clip c's frame i.
        self.start = np.cumsum([0] + [len(t.root_pos) for t in self.tracks])[:-1]
        cat = lambda key: np.concatenate([getattr(t, key) for t in self.tracks])   # noqa: E731
        self._data = {k: cat(k) for k in ("root_pos", "root_quat", "root_lin_vel", "root_ang_vel", "joint_pos",
                                          "joint_vel", "body_pos", "com_vel")}
        self.num_frames = np.array([t.num_frames for t in self.tracks])
        self.loop = np.array([t.loop for t in self.tracks])
        self.cycle_offset = np.stack([t.cycle_offset for t in self.tracks])

    # -- where each world is in its clip -----------------------------------------------
    def _rows(self, frame: np.ndarray, skill: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(row in the stacked data, cycle) for absolute frames of the given clips."""
        n = self.num_frames[skill]
        loop = self.loop[skill]
        i = np.where(loop, frame % n, np.minimum(frame, n - 1))
        cycle = np.where(loop, frame // n, 0)
        return self.start[skill] + i, cycle

    def phase(self, frame: np.ndarray, skill: np.ndarray) -> np.ndarray:
        n = self.num_frames[skill]
        i = np.where(self.loop[skill], frame % n, np.minimum(frame, n - 1))
        return np.where(self.loop[skill], i / n, i / np.maximum(n - 1, 1))

    def placed(self, frame: np.ndarray, idx=slice(None)) -> dict:
        """The selected clips' reference at `frame` for worlds `idx`, carried by their cycles
        and placed by each world's placement."""
        skill = self.skill[idx]
        rows, cycle = self._rows(frame, skill)
        d, turn = self._data, self.turn[idx]
        root = d["root_pos"][rows] + cycle[:, None] * self.cycle_offset[skill]
        body = d["body_pos"][rows] + (cycle[:, None] * self.cycle_offset[skill])[:, None, :]
        shift = self.shift[idx]
        return dict(root_pos=rotate_yaw(turn, root) + shift, root_quat=quat_mul(yaw_quat(turn), d["root_quat"][rows]),
                    root_lin_vel=rotate_yaw(turn, d["root_lin_vel"][rows]),
                    root_ang_vel=rotate_yaw(turn, d["root_ang_vel"][rows]), joint_pos=d["joint_pos"][rows],
                    joint_vel=d["joint_vel"][rows], body_pos=rotate_yaw(turn, body) + shift[:, None, :],
                    com_vel=rotate_yaw(turn, d["com_vel"][rows]))

    # -- the reference source's questions ----------------------------------------------
    def sample(self, rng: np.random.Generator, n: int) -> dict:
        """Reference state initialisation: a clip per world, uniformly, and a frame in it."""
        skill = rng.integers(0, self.num_skills, size=n)
        last = np.where(self.loop[skill], self.num_frames[skill], self.num_frames[skill] - 1)
        return {"frame": (rng.random(n) * last).astype(np.int64), "skill": skill}

    def begin(self, idx: np.ndarray, start: dict, rng: np.random.Generator) -> None:
        """Worlds `idx` start an episode at `start` (frames; skills, default the first),
        unplaced, each selection held for a fresh U[hold_s]."""
        self.skill[idx] = self._skills(start, len(idx))
        self.frame[idx] = start["frame"]
        self.turn[idx], self.shift[idx] = 0.0, 0.0
        self.hold[idx] = self._hold_steps(rng, len(idx))
        self.changed[idx] = False
        if self.focus is not None:
            self.focus.pair[idx] = -1

    @staticmethod
    def _skills(start: dict, n: int) -> np.ndarray:
        skill = start.get("skill")
        return np.zeros(n, dtype=np.int64) if skill is None else np.asarray(skill, dtype=np.int64)

    def _hold_steps(self, rng: np.random.Generator, n: int) -> np.ndarray:
        lo, hi = self.cfg.hold_s
        return np.maximum(1, np.round(rng.uniform(lo, hi, size=n) / self.dt)).astype(np.int64)

    def start_state(self, start: dict) -> dict:
        """Bob in the (unplaced) reference state at the start's frames and clips; root
        angular velocity in the body frame, as MuJoCo's qvel has it."""
        rows, _ = self._rows(np.asarray(start["frame"]), self._skills(start, len(start["frame"])))
        d = self._data
        return {"root_pos": d["root_pos"][rows], "root_quat": d["root_quat"][rows],
                "joint_pos": d["joint_pos"][rows], "root_lin_vel": d["root_lin_vel"][rows],
                "root_ang_vel": quat_rotate(quat_conj(d["root_quat"][rows]), d["root_ang_vel"][rows]),
                "joint_vel": d["joint_vel"][rows]}

    def next_joint_pos(self) -> np.ndarray:
        rows, _ = self._rows(self.frame + 1, self.skill)
        return self._data["joint_pos"][rows]

    def state(self) -> dict:
        return self.placed(self.frame)

    def next_targets(self) -> dict:
        """What the observation shows: phase, and the next frame's joints and placed root."""
        nxt = self.placed(self.frame + 1)
        return {"phase": self.phase(self.frame, self.skill), "joint_pos": nxt["joint_pos"],
                "root_pos": nxt["root_pos"], "root_quat": nxt["root_quat"]}

    @property
    def obs_size(self) -> int:
        return self.num_skills

    def observe(self) -> np.ndarray:
        """The one-hot of each world's selected skill (the skill set's order)."""
        return np.eye(self.num_skills)[self.skill]

    def ended(self) -> np.ndarray:
        """Never: a one-shot clip at its end hands over to another skill (`select`)."""
        return np.zeros(self.frame.shape, dtype=bool)

    def take_up(self, idx: np.ndarray, skills: np.ndarray, bob: dict) -> None:
        """Worlds `idx` take up clips `skills` on the frame nearest Bob's pose (`bob`:
        `ImitationEnv.bob_state()`), turned and shifted onto him: the original's sync of
        root position and heading at a switch (the hold is the caller's)."""
        idx, skills = np.asarray(idx), np.asarray(skills)
        for c in np.unique(skills):
            w = idx[skills == c]
            frame, _ = self.matchers[c].nearest(bob["body_pos"][w], bob["root_pos"][w], bob["root_quat"][w],
                                                bob["root_lin_vel"][w])
            track = self.tracks[c]
            self.turn[w] = heading(bob["root_quat"][w]) - heading(track.root_quat[frame])
            self.shift[w, :2] = bob["root_pos"][w, :2] - rotate_yaw(self.turn[w], track.root_pos[frame])[:, :2]
            self.shift[w, 2] = 0.0
            self.skill[w], self.frame[w] = c, frame

    def after_step(self, rng: np.random.Generator, bob: dict, fell: Optional[np.ndarray] = None,
                   done: Optional[np.ndarray] = None) -> np.ndarray:
        """After a step: worlds whose selection is due (or whose one-shot clip ended) take
        up another skill, on the frame nearest Bob's pose, placed on Bob. Returns them.
        With `focus`, the step's falls and ends (`fell`, `done`) first judge the open
        changes, and the next skills are drawn by their pairs' fall rates."""
        if self.focus is not None and fell is not None:
            self.focus.step(fell, done)
        self.hold -= 1
        n = self.num_frames[self.skill]
        ended = ~self.loop[self.skill] & (self.frame >= n - 1)
        # A skill left at its cycle's end (a flip) holds a due change until it has landed.
        may_leave = ~self.at_cycle_end_only[self.skill] | ((self.frame + 1) % n == 0) | ended
        due = np.flatnonzero(((self.hold <= 0) & may_leave) | ended)
        self.changed[:] = False
        if due.size == 0:
            return due
        old = self.skill[due].copy()
        if self.focus is None:
            new = (old + rng.integers(1, self.num_skills, size=due.size)) % self.num_skills
        else:
            new = self.focus.choose(rng, old)
            self.focus.changed(due, old, new)
        self.take_up(due, new, bob)
        self.hold[due] = self._hold_steps(rng, due.size)
        self.changed[due] = True
        return due
