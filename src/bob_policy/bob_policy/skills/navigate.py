"""The navigate app's core: a prior policy (AMP or APP) that walks Bob to a goal. ROS-free.

A navigate policy follows no clip: it sees Bob's own state and its goal, exactly as
its training env builds them (bob_sim.envs: `ObservationBuilder(reference=False)`,
then `goal_observation` of the navigate task), and acts with absolute PD targets
(`env.action_mode: absolute`: action_scale x action, clipped to the joint ranges).

What is checked when a policy folder loads (`check_navigate_policy`), each refused
with the reason (a NavigateError):
- policy.json is readable and says it is a navigate policy: its training env has
  `dataset_starts` (no reference), `action_mode: absolute`, one task of kind
  `navigate`, and it was trained with an adversarial prior (`adversarial`: kind amp
  or app, its dataset the env's, its discriminator file named);
- policy.safetensors loads and fits the network and observation (Bob's own state
  plus the goal's 3 numbers) this code builds, for Bob's joints;
- the discriminator file is there and fits the discriminator its config describes
  (the app does not run it, but a folder without it is not the policy that was
  trained and evaluated, and could not be trained on);
- the dataset: its skill set loads, and each of its clips loads and fits Bob (Bob
  starts on one, and a fall's recovery puts him on it). APP's specialists are not
  run or checked: the app never needs them.

Which goal the policy sees (`GoalInView`): the one the simulator watches
(BobState.goal_id) where the simulator placed it (its GOAL_SET event), so a goal
the simulator refused never reaches the policy; with no goal open, one where Bob's
pelvis was when the last goal ended or the episode began: distance 0, training's
goal once reached, where standing pays.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Optional

import numpy as np

from ..checkpoints.checkpoint import DISCRIMINATOR, CheckpointError, load_module, read_meta

# The shipped navigate policies the app takes by default, the better one first (issue
# 18's benchmark decides; until one ships the app says so and asks for policy:=FOLDER).
SHIPPED = ("navigate_app", "navigate_amp")
TRAIN_CONFIGS = "src/bob_policy/config/train/navigate_amp.yaml (or navigate_app.yaml)"
GOAL_OBS = 3        # NavigatePart.obs_size: direction in the heading frame (2), distance (1)


class NavigateError(ValueError):
    """A navigate policy the app cannot run: the message says why."""


@dataclass(frozen=True)
class NavigatePolicy:
    """A checked navigate policy folder."""
    folder: Path
    meta: dict
    kind: str                   # amp | app (| prior_distill: the warm start, evaluation only)
    dataset: str                # the skill set (bob_sim config/skill_sets/ name or a YAML path)
    skills: tuple               # the dataset's skills ...
    clips: tuple                # ... and their clips
    action_scale: float

    def start_clip(self, skill: str = "") -> str:
        """The clip Bob starts on (and is put back on after a fall): the dataset skill
        `skill`, by default `stand` where the dataset has one, else its first."""
        if skill:
            if skill not in self.skills:
                raise NavigateError(f"start skill {skill!r} is not one of the policy's dataset {self.dataset!r} "
                                    f"skills {list(self.skills)}")
            return self.clips[self.skills.index(skill)]
        return self.clips[self.skills.index("stand")] if "stand" in self.skills else self.clips[0]


def resolve_navigate(policy: str = "") -> Path:
    """A navigate policy folder: `policy` (a shipped policy's name or a checkpoint folder),
    or for "" the shipped default (SHIPPED, the first there is); a NavigateError says
    what is missing and how to pass a folder."""
    from ..checkpoints.library import available_policies, resolve_policy

    shipped = available_policies()
    if not policy:
        for name in SHIPPED:
            if name in shipped:
                return shipped[name]
        raise NavigateError(f"no navigate policy is shipped yet (looked for {' or '.join(SHIPPED)} in "
                            f"src/bob_policy/policies/); train one (./bob train {TRAIN_CONFIGS}) and pass its "
                            "checkpoint folder: policy:=PATH (./bob demo --app navigate --policy PATH)")
    try:
        return resolve_policy(policy)
    except CheckpointError:
        raise NavigateError(f"no navigate policy {policy!r}: not a checkpoint folder (no policy.json in it), and "
                            f"no shipped policy of that name (shipped navigate policies: "
                            f"{[n for n in SHIPPED if n in shipped] or 'none yet'}); pass policy:=PATH") from None


def check_navigate_policy(folder: Path, warm_start: bool = False) -> NavigatePolicy:
    """The metadata, discriminator and dataset checks above (the weights are checked by
    NavigateController when it loads them); a NavigateError says what is wrong.
    `warm_start`: also accept the priors' warm start (`kind: prior_distill`, distilled
    from the specialists into the prior's observation and action form, no discriminator
    yet): `./bob eval-navigate` judges it like a prior; the app does not run it."""
    folder = Path(folder)
    where = f"navigate policy {folder}"
    try:
        meta = read_meta(folder)
    except CheckpointError as exc:
        raise NavigateError(f"{where}: {exc}") from None
    env = (meta.get("config") or {}).get("env") or {}
    run = (meta.get("config") or {}).get("run") or {}
    tasks = env.get("tasks") or []
    kinds = [t.get("kind") for t in tasks if isinstance(t, dict)]
    if not env.get("dataset_starts") or kinds != ["navigate"] or env.get("strike") or env.get("selector"):
        raise NavigateError(f"{where}: not a navigate policy (its training env has dataset_starts "
                            f"{env.get('dataset_starts')!r}, tasks {kinds}; a navigate policy is trained with "
                            f"dataset_starts and the one task navigate, e.g. {TRAIN_CONFIGS})")
    if env.get("action_mode") != "absolute":
        raise NavigateError(f"{where}: its actions are {env.get('action_mode')!r}, a navigate policy's are absolute "
                            "PD targets (env.action_mode: absolute)")
    if warm_start and meta.get("kind") == "prior_distill":
        skills, clips = _check_dataset(env["dataset_starts"], where)
        return NavigatePolicy(folder, meta, "prior_distill", env["dataset_starts"], skills, clips,
                              _action_scale(env, meta, where))
    adv = meta.get("adversarial") or {}
    adv_cfg = run.get("adversarial") or {}
    if adv.get("kind") not in ("amp", "app") or not adv_cfg:
        raise NavigateError(f"{where}: its policy.json names no adversarial prior (adversarial.kind amp or app); "
                            "a navigate policy is trained with one (run.adversarial)")
    if adv.get("dataset") != env["dataset_starts"]:
        raise NavigateError(f"{where}: its discriminator's dataset {adv.get('dataset')!r} is not the dataset its "
                            f"episodes started from {env['dataset_starts']!r}")
    _check_discriminator(folder, adv, adv_cfg, where)
    skills, clips = _check_dataset(env["dataset_starts"], where)
    return NavigatePolicy(folder, meta, adv["kind"], env["dataset_starts"], skills, clips,
                          _action_scale(env, meta, where))


def _action_scale(env: dict, meta: dict, where: str) -> float:
    scale = float(env.get("action_scale", meta.get("action", {}).get("action_scale", 0.0)))
    if not (math.isfinite(scale) and scale > 0):
        raise NavigateError(f"{where}: action_scale {scale!r} is not a positive number")
    return scale


def _check_discriminator(folder: Path, adv: dict, cfg: dict, where: str) -> None:
    from bob_description.model import load_bob
    from bob_sim.core.config import from_mapping

    from ..adversarial.discriminator import Discriminator, DiscriminatorConfig
    from ..adversarial.features import state_size

    name = adv.get("discriminator") or DISCRIMINATOR
    if Path(name).name != name:
        raise NavigateError(f"{where}: its discriminator file {name!r} is not a file in the policy's folder")
    if not (folder / name).exists():
        raise NavigateError(f"{where}: its discriminator file {name} is missing (a navigate policy's folder holds "
                            "the discriminator it was trained with)")
    try:
        disc_cfg = from_mapping(DiscriminatorConfig, dict(cfg.get("discriminator") or {}),
                                "config.run.adversarial.discriminator")
    except (TypeError, ValueError) as exc:
        raise NavigateError(f"{where}: {exc}") from None
    j = load_bob()[1].num_joints
    inputs = 2 * state_size(j) if adv["kind"] == "amp" else state_size(j) + j
    try:
        load_module(Discriminator(inputs, disc_cfg), folder, name)
    except CheckpointError as exc:
        raise NavigateError(f"{where}: discriminator: {exc}") from None


def _check_dataset(dataset: str, where: str) -> tuple[tuple, tuple]:
    from bob_description.model import load_bob
    from bob_retarget.clip import ClipError, load_clip
    from bob_retarget.library import resolve_clip
    from bob_sim.envs.multi_clip import SkillSet

    try:
        skill_set = SkillSet.load(dataset)
    except (ValueError, OSError) as exc:
        raise NavigateError(f"{where}: its dataset: {exc}") from None
    layout = load_bob()[1]
    for skill, clip in zip(skill_set.skills, skill_set.clips):
        try:
            load_clip(resolve_clip(clip), layout)
        except (ClipError, ValueError, OSError) as exc:
            raise NavigateError(f"{where}: its dataset {skill_set.name!r}, skill {skill}: clip {clip!r}: "
                                f"{exc}") from None
    return skill_set.skills, skill_set.clips


class NavigateController:
    """A checked navigate policy as a controller: Observation (bob_policy.skills.controllers)
    and a goal (world x, y) in, PD targets out."""

    def __init__(self, policy: NavigatePolicy):
        from bob_description.model import load_bob
        from bob_sim.envs.observations import ObservationBuilder

        from ..checkpoints.policy import LoadedPolicy

        self.policy = policy
        _, layout, _ = load_bob()
        self.builder = ObservationBuilder(layout, None, None, reference=False)
        self.size = self.builder.size + GOAL_OBS
        try:
            self.network = LoadedPolicy(policy.folder, self.size, list(layout.joint_names), threads=1)
        except CheckpointError as exc:
            raise NavigateError(f"navigate policy {policy.folder}: {exc}") from None
        self.scale = policy.action_scale
        self.lo, self.hi = layout.joint_range.T
        self.name = f"navigate:{policy.meta.get('name', policy.folder.name)} ({policy.kind})"

    def reset(self) -> None:
        pass

    def observe(self, o, goal) -> np.ndarray:
        """The training env's observation: Bob's own state (ObservationBuilder, no reference),
        then the navigate task's goal_observation."""
        from bob_sim.envs.tasks.navigate import goal_observation

        own = self.builder.from_targets(o.root_pos[None], o.root_quat[None], o.root_lin_vel[None],
                                        o.root_ang_vel[None], o.joint_pos[None], o.joint_vel[None], o.body_pos[None],
                                        None)
        goal = np.asarray(goal, dtype=float)[None, :2]
        return np.concatenate([own, goal_observation(goal, o.root_pos[None], o.root_quat[None])], axis=1)[0]

    def targets(self, action: np.ndarray) -> np.ndarray:
        """The training env's absolute PD targets for an action: scaled, clipped to the ranges."""
        return np.clip(self.scale * np.asarray(action, dtype=float), self.lo, self.hi)

    def act(self, o, goal) -> np.ndarray:
        return self.targets(self.network.act(self.observe(o, goal)[None])[0])


class GoalInView:
    """The goal the policy is shown on each state (see the module's docstring)."""

    def __init__(self):
        self.placed: dict[str, np.ndarray] = {}      # goal id -> where the simulator placed it (x, y)
        self.idle: Optional[np.ndarray] = None
        self.episode: Optional[int] = None
        self.named = ""                               # the goal the last state named

    def place(self, goal_id: str, position) -> None:
        """The simulator set a navigate goal (GOAL_SET) at `position` (world)."""
        self.placed[goal_id] = np.asarray(position, dtype=float)[:2].copy()

    def goal(self, episode: int, goal_id: str, pelvis) -> np.ndarray:
        """The goal (x, y) for a state of `episode` that names `goal_id`, Bob's pelvis at `pelvis`."""
        if episode != self.episode:
            self.episode, self.idle, self.named = episode, None, ""
        if goal_id in self.placed:
            self.named = goal_id
            return self.placed[goal_id]
        if self.idle is None or self.named:         # none yet this episode, or the last one just ended
            self.idle, self.named = np.asarray(pelvis, dtype=float)[:2].copy(), ""
        return self.idle


class FallRecovery:
    """When Bob, fallen, is put back on his feet: after `after_s` simulated seconds down
    (0: never), once per state (a state sent again after a respawn that did not come is
    answered as it is)."""

    def __init__(self, after_s: float):
        if not (math.isfinite(after_s) and after_s >= 0):
            raise NavigateError(f"recover_after_fall must be a number of seconds >= 0, got {after_s!r}")
        self.after_s = after_s
        self.since: Optional[float] = None
        self.asked: Optional[tuple] = None

    def due(self, episode: int, step: int, t: float, fallen: bool) -> bool:
        if not fallen or self.after_s <= 0:
            self.since = None
            return False
        if self.since is None or t < self.since:
            self.since = t
        if t - self.since < self.after_s - 1e-9 or self.asked == (episode, step):
            return False
        self.asked, self.since = (episode, step), None
        return True


def respawn_placement(clip, root_pos, root_quat, t: float):
    """Where the start clip's first frame goes to put Bob back on his feet: on his pelvis,
    his heading (bob_sim.core.placement.Placement.aligning)."""
    from bob_sim.core.placement import Placement
    return Placement.aligning(clip.root_pos[0], clip.root_quat[0], root_pos, root_quat, 0.0, t)
