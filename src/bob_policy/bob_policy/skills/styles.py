"""The styles app's core: one multi-skill policy, the skill chosen by a one-hot. ROS-free.

A multi-skill checkpoint (trained with `env.selector`, bob_sim.envs.multi_clip) names
its skill set in policy.json: `skill_set: {name, skills, clips, one_hot_offset}`, the
skills in the one-hot's order. The app names a skill set too (a YAML in
bob_sim/config/skill_sets/, or a path); the two must agree, skill for skill and clip
for clip in the same order, or the app refuses to start and says where they differ.

Each skill runs as a `StyleSkill` (bob_policy.skills.skill_controllers): its own clip's
reference, the one network they share, its one-hot after the imitation observation.
The skill manager (bob_policy.skills.manager) runs them with a policy set made from the skill
set (`styles_policy_set`) whose switch rule is the training env's: a selection takes
effect on the next state (no waiting for a planted foot, nothing held), and the new
clip starts on the frame of it nearest Bob's pose (the training matcher's frames and
velocity weight), its root position and heading placed on Bob. A one-shot clip that
has played out hands over to the initial skill (training hands over to a random other
one: either is a change the policy learned).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Optional

import numpy as np

from bob_sim.envs.multi_clip import SkillSet, entry_frames

from ..checkpoints.checkpoint import CheckpointError, read_meta
from .policy_sets import PolicySet, Resolved, SkillSpec, SwitchConfig

# The training matcher's velocity weight where a checkpoint's config does not say.
DEFAULT_VELOCITY_WEIGHT = 0.1


class StylesError(ValueError):
    """A multi-skill policy that this app cannot run: the message says why."""


@dataclass(frozen=True)
class StylesConfig:
    """What the styles app runs: the policy node's `styles` controller parameters."""
    policy: str = "walk_styles"         # a shipped policy's name or a checkpoint folder
    skill_set: str = "walk_styles"      # the app's skill set: a name in bob_sim's config/skill_sets/ or a YAML
    initial: str = ""                   # the skill an episode starts with ("": the set's first)
    recover_after_fall: float = 2.0     # s fallen before Bob is put back on his feet (0: never)

    def __post_init__(self):
        if not (math.isfinite(self.recover_after_fall) and self.recover_after_fall >= 0):
            raise StylesError(f"recover_after_fall must be a number of seconds >= 0, got {self.recover_after_fall!r}")


def load_skill_set(name_or_path: str) -> SkillSet:
    try:
        return SkillSet.load(name_or_path)
    except ValueError as exc:
        raise StylesError(str(exc)) from None


def policy_skill_set(meta: dict, where: str) -> dict:
    """A checkpoint's `skill_set` block, or a StylesError saying it has none."""
    block = meta.get("skill_set")
    if not isinstance(block, dict) or not block.get("skills"):
        raise StylesError(f"{where}: not a multi-skill policy (its policy.json has no skill_set; it was trained "
                          f"on clip {meta.get('clip', {}).get('name')!r} alone); the styles app needs one trained "
                          "with env.selector")
    for key in ("skills", "clips", "one_hot_offset"):
        if key not in block:
            raise StylesError(f"{where}: its skill_set has no {key!r}")
    return block


def check_skill_set(meta: dict, skill_set: SkillSet, where: str) -> dict:
    """The checkpoint's skill set, if it is the app's (skills and clips, in order); a
    StylesError that says where the two differ otherwise."""
    block = policy_skill_set(meta, where)
    theirs = list(zip(block["skills"], block["clips"]))
    ours = list(zip(skill_set.skills, skill_set.clips))
    if theirs != ours:
        diff = [f"one-hot {i}: policy {a[0]} ({a[1]}), app {b[0]} ({b[1]})"
                for i, (a, b) in enumerate(zip(theirs, ours)) if a != b]
        if len(theirs) != len(ours):
            diff.append(f"policy has {len(theirs)} skills, app {len(ours)}")
        raise StylesError(f"{where}: its skill set {block.get('name')!r} {[s for s, _ in theirs]} does not match "
                          f"the app's {skill_set.name!r} {[s for s, _ in ours]}: {'; '.join(diff)}")
    return block


def styles_policy_set(skill_set: SkillSet, tracks: dict, velocity_weight: float, initial: str = "",
                      recover_after_fall: float = 2.0, source: str = "") -> PolicySet:
    """The policy set the skill manager runs the styles with: the skill set's skills in
    its order, each matched on the frames training matches on (the set's `frames`, else a
    loop's every frame and a one-shot clip's all but its last), switched as training
    switches: at once, or for a skill left at its cycle's end (`leave: cycle_end`, a
    flip) on that cycle's last frame."""
    if initial and initial not in skill_set.skills:
        raise StylesError(f"initial skill {initial!r} is not one of the skill set's {list(skill_set.skills)}")
    specs = []
    for i, (name, clip) in enumerate(zip(skill_set.skills, skill_set.clips)):
        t = tracks[name]
        window = entry_frames(t, skill_set.entry_frames(i), clip)
        # A loop's whole cycle is match_window's default; anything narrower is passed on.
        frames = None if (t.loop and len(window) == t.num_frames) else (window.start, window.stop)
        leave = (t.num_frames - 1, t.num_frames) if skill_set.leave_rule(i) == "cycle_end" else None
        specs.append(SkillSpec(name, (clip,), frames=frames, leave_frames=leave))
    switch = SwitchConfig(planted_foot=False, max_wait=0.0, velocity_weight=velocity_weight)
    return PolicySet(skill_set.name, initial or skill_set.skills[0], tuple(specs), return_after_strike=False,
                     switch=switch, source=source, recover_after_fall=recover_after_fall)


def resolve_styles(cfg: StylesConfig):
    """(skill set, policy folder, its metadata, its skill_set block) once the policy and
    the app's skill set are known to agree; a StylesError that says why not."""
    from ..checkpoints.library import available_policies, resolve_policy

    skill_set = load_skill_set(cfg.skill_set)
    try:
        folder = resolve_policy(cfg.policy)
    except CheckpointError:
        shipped = [n for n, f in available_policies().items() if read_meta(f).get("skill_set")]
        raise StylesError(f"no multi-skill policy {cfg.policy!r}: not a checkpoint folder, and no shipped policy of "
                          f"that name (shipped multi-skill policies: {shipped or 'none yet'}); train one "
                          "(./bob train src/bob_policy/config/train/walk_styles.yaml) and pass its folder") from None
    meta = read_meta(folder)
    block = check_skill_set(meta, skill_set, f"policy {cfg.policy!r}")
    if cfg.initial and cfg.initial not in skill_set.skills:
        raise StylesError(f"initial skill {cfg.initial!r} is not one of the skill set's {list(skill_set.skills)}")
    return skill_set, folder, meta, block


def start_clip(cfg: StylesConfig) -> str:
    """The clip the app's simulator starts on (the initial skill's), once the policy and
    the app's skill set agree: what `./bob launch styles` checks before a node starts."""
    skill_set = resolve_styles(cfg)[0]
    return skill_set.clips[skill_set.skills.index(cfg.initial or skill_set.skills[0])]


def load_styles(cfg: StylesConfig, dt: float, log: Callable[[str], None] = print):
    """(policy set, controllers, resolved) for bob_policy.skills.manager.SkillManager: one
    StyleSkill per skill of the app's set, all on the one network of `cfg.policy`.
    A StylesError (or CheckpointError) says why a policy cannot be run."""
    from bob_description.model import load_bob
    from bob_sim.envs.observations import ObservationBuilder

    from ..checkpoints.policy import LoadedPolicy
    from .skill_controllers import StyleSkill

    skill_set, folder, meta, block = resolve_styles(cfg)
    model, layout, _ = load_bob()
    n = len(skill_set.skills)
    # The imitation observation's size is where the one-hot starts (training's layout).
    offset = ObservationBuilder(layout, None, None).size
    if block["one_hot_offset"] != offset:
        raise StylesError(f"policy {cfg.policy!r}: its one-hot starts at observation {block['one_hot_offset']}, "
                          f"this code's imitation observation has {offset} numbers")
    network = LoadedPolicy(folder, offset + n, list(layout.joint_names), threads=1)
    controllers, tracks = {}, {}
    for i, (name, clip) in enumerate(zip(skill_set.skills, skill_set.clips)):
        controllers[name] = StyleSkill(clip, np.eye(n)[i], network, model, layout, dt,
                                       name=f"policy:{meta.get('name', folder.name)}[{name}]")
        tracks[name] = controllers[name].track
        log(f"skill {name}: one-hot {i} of policy {folder.name}, clip {clip}")
    selector = (meta.get("config", {}).get("env", {}) or {}).get("selector") or {}
    pset = styles_policy_set(skill_set, tracks, float(selector.get("velocity_weight", DEFAULT_VELOCITY_WEIGHT)),
                             cfg.initial, cfg.recover_after_fall, source=str(folder))
    resolved = {name: Resolved(name, "policy", str(folder), clip, stand_in=False)
                for name, clip in zip(skill_set.skills, skill_set.clips)}
    return pset, controllers, resolved


def shipped_styles_policy(name: str) -> Optional[str]:
    """The shipped multi-skill policy `name`'s folder, if there is one."""
    from ..checkpoints.library import available_policies
    folder = available_policies().get(name)
    return str(folder) if folder is not None and read_meta(folder).get("skill_set") else None
