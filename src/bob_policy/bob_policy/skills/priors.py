"""Prior policies (AMP, APP) a policy node runs: which folder, what it must hold, and
Bob's own observation. ROS-free.

A prior policy follows no clip: it sees Bob's own state, exactly as its training env
builds it (bob_sim.envs: `ObservationBuilder(reference=False)`), then its task's goal
numbers, and acts with absolute PD targets (`env.action_mode: absolute`: action_scale
x action, clipped to the joint ranges). Each kind of prior (`PriorKind`: the navigate
app's, bob_policy.skills.navigate; the strike app's walk-and-strike prior,
bob_policy.skills.strike_prior) is one task and its goal's observation size; the
checks are the same for all.

What is checked when a policy folder loads (`check_prior`), each refused with the
reason (the kind's error, a PriorError):
- policy.json is readable and says it is a prior of that kind: its training env has
  `dataset_starts` (no reference), `action_mode: absolute`, the one task of the kind,
  and it was trained with an adversarial prior (`adversarial`: kind amp or app, its
  dataset the env's, its discriminator file named);
- policy.safetensors loads and fits the network and observation (Bob's own state plus
  the goal's numbers) this code builds, for Bob's joints (`PriorController`);
- the discriminator file is there and fits the discriminator its config describes
  (the app does not run it, but a folder without it is not the policy that was
  trained and evaluated, and could not be trained on);
- the dataset: its skill set loads, and each of its clips loads and fits Bob (Bob
  starts on one, and a fall's recovery puts him on one). APP's specialists are not run
  or checked: the apps never need them.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..checkpoints.checkpoint import DISCRIMINATOR, CheckpointError, load_module, read_meta


class PriorError(ValueError):
    """A prior policy an app cannot run: the message says why."""


@dataclass(frozen=True)
class PriorKind:
    """One kind of prior policy: the task it was trained on and how it is named."""
    task: str                   # the training env's one task (bob_sim.envs.tasks)
    goal_obs: int               # the task's observation size (its part's obs_size), after Bob's own state
    what: str                   # how messages name it: "navigate policy"
    shipped: tuple              # the shipped policies an app takes by default, the better first
    train_configs: str          # how to train one, for the message that none is shipped
    error: type = PriorError    # what its checks raise
    how: str = "policy:=PATH"   # how an app is given a folder


@dataclass(frozen=True)
class PriorPolicy:
    """A checked prior policy folder."""
    folder: Path
    meta: dict
    kind: str                   # amp | app (| prior_distill: the warm start, evaluation only)
    dataset: str                # the skill set (bob_sim config/skill_sets/ name or a YAML path)
    skills: tuple               # the dataset's skills ...
    clips: tuple                # ... and their clips
    action_scale: float
    prior: PriorKind = None     # what it was checked as
    task: object = None         # its training task's settings, parsed (e.g. NavigateConfig)

    def start_clip(self, skill: str = "") -> str:
        """The clip Bob starts on (and is put back on after a fall): the dataset skill
        `skill`, by default `stand` where the dataset has one, else its first."""
        if skill:
            if skill not in self.skills:
                raise self.prior.error(f"start skill {skill!r} is not one of the policy's dataset {self.dataset!r} "
                                       f"skills {list(self.skills)}")
            return self.clips[self.skills.index(skill)]
        return self.clips[self.skills.index("stand")] if "stand" in self.skills else self.clips[0]



def resolve_prior(policy: str, kind: PriorKind) -> Path:
    """A prior policy folder: `policy` (a shipped policy's name or a checkpoint folder),
    or for "" the kind's shipped default (the first of `kind.shipped` there is); the
    kind's error says what is missing and how to pass a folder."""
    from ..checkpoints.library import available_policies, resolve_policy

    shipped = available_policies()
    if not policy:
        for name in kind.shipped:
            if name in shipped:
                return shipped[name]
        raise kind.error(f"no {kind.what} is shipped yet (looked for {' or '.join(kind.shipped)} in "
                         f"src/bob_policy/policies/); train one (./bob train {kind.train_configs}) and pass its "
                         f"checkpoint folder: {kind.how}")
    try:
        return resolve_policy(policy)
    except CheckpointError:
        raise kind.error(f"no {kind.what} {policy!r}: not a checkpoint folder (no policy.json in it), and "
                         f"no shipped policy of that name (shipped of this kind: "
                         f"{[n for n in kind.shipped if n in shipped] or 'none yet'}); pass {kind.how}") from None


def check_prior(folder: Path, kind: PriorKind, warm_start: bool = False) -> PriorPolicy:
    """The metadata, discriminator and dataset checks above (the weights are checked by
    PriorController when it loads them); the kind's error says what is wrong.
    `warm_start`: also accept the priors' warm start (`kind: prior_distill`, distilled
    from the specialists into the prior's observation and action form, no discriminator
    yet), which an evaluation judges like a prior; the apps do not run it."""
    folder = Path(folder)
    what, fail = kind.what, kind.error
    where = f"{what} {folder}"
    try:
        meta = read_meta(folder)
    except CheckpointError as exc:
        raise fail(f"{where}: {exc}") from None
    env = (meta.get("config") or {}).get("env") or {}
    run = (meta.get("config") or {}).get("run") or {}
    tasks = env.get("tasks") or []
    kinds = [t.get("kind") for t in tasks if isinstance(t, dict)]
    if not env.get("dataset_starts") or kinds != [kind.task] or env.get("strike") or env.get("selector"):
        raise fail(f"{where}: not a {what} (its training env has dataset_starts "
                   f"{env.get('dataset_starts')!r}, tasks {kinds}; a {what} is trained with "
                   f"dataset_starts and the one task {kind.task}, e.g. {kind.train_configs})")
    if env.get("action_mode") != "absolute":
        raise fail(f"{where}: its actions are {env.get('action_mode')!r}, a {what}'s are absolute "
                   "PD targets (env.action_mode: absolute)")
    task = _parse_task(tasks[0], where, fail)
    if warm_start and meta.get("kind") == "prior_distill":
        skills, clips = _check_dataset(env["dataset_starts"], where, fail)
        return PriorPolicy(folder, meta, "prior_distill", env["dataset_starts"], skills, clips,
                           _action_scale(env, meta, where, fail), kind, task)
    adv = meta.get("adversarial") or {}
    adv_cfg = run.get("adversarial") or {}
    if adv.get("kind") not in ("amp", "app") or not adv_cfg:
        raise fail(f"{where}: its policy.json names no adversarial prior (adversarial.kind amp or app); "
                   f"a {what} is trained with one (run.adversarial)")
    if adv.get("dataset") != env["dataset_starts"]:
        raise fail(f"{where}: its discriminator's dataset {adv.get('dataset')!r} is not the dataset its "
                   f"episodes started from {env['dataset_starts']!r}")
    _check_discriminator(folder, adv, adv_cfg, where, what, fail)
    skills, clips = _check_dataset(env["dataset_starts"], where, fail)
    return PriorPolicy(folder, meta, adv["kind"], env["dataset_starts"], skills, clips,
                       _action_scale(env, meta, where, fail), kind, task)


def _parse_task(entry: dict, where: str, fail: type):
    """The training task's settings as training read them (its part's parse)."""
    from bob_sim.envs.tasks import parse_task

    try:
        return parse_task(entry, "config.env.tasks[0]")[1]
    except (KeyError, TypeError, ValueError) as exc:
        raise fail(f"{where}: its task: {exc}") from None


def _action_scale(env: dict, meta: dict, where: str, fail: type) -> float:
    scale = float(env.get("action_scale", meta.get("action", {}).get("action_scale", 0.0)))
    if not (math.isfinite(scale) and scale > 0):
        raise fail(f"{where}: action_scale {scale!r} is not a positive number")
    return scale


def _check_discriminator(folder: Path, adv: dict, cfg: dict, where: str, what: str, fail: type) -> None:
    from bob_description.model import load_bob
    from bob_sim.core.config import from_mapping

    from ..adversarial.discriminator import Discriminator, DiscriminatorConfig
    from ..adversarial.features import state_size

    name = adv.get("discriminator") or DISCRIMINATOR
    if Path(name).name != name:
        raise fail(f"{where}: its discriminator file {name!r} is not a file in the policy's folder")
    if not (folder / name).exists():
        raise fail(f"{where}: its discriminator file {name} is missing (a {what}'s folder holds "
                   "the discriminator it was trained with)")
    try:
        disc_cfg = from_mapping(DiscriminatorConfig, dict(cfg.get("discriminator") or {}),
                                "config.run.adversarial.discriminator")
    except (TypeError, ValueError) as exc:
        raise fail(f"{where}: {exc}") from None
    j = load_bob()[1].num_joints
    inputs = 2 * state_size(j) if adv["kind"] == "amp" else state_size(j) + j
    try:
        load_module(Discriminator(inputs, disc_cfg), folder, name)
    except CheckpointError as exc:
        raise fail(f"{where}: discriminator: {exc}") from None


def _check_dataset(dataset: str, where: str, fail: type) -> tuple[tuple, tuple]:
    from bob_description.model import load_bob
    from bob_retarget.clip import ClipError, load_clip
    from bob_retarget.library import resolve_clip
    from bob_sim.envs.multi_clip import SkillSet

    try:
        skill_set = SkillSet.load(dataset)
    except (ValueError, OSError) as exc:
        raise fail(f"{where}: its dataset: {exc}") from None
    layout = load_bob()[1]
    for skill, clip in zip(skill_set.skills, skill_set.clips):
        try:
            load_clip(resolve_clip(clip), layout)
        except (ClipError, ValueError, OSError) as exc:
            raise fail(f"{where}: its dataset {skill_set.name!r}, skill {skill}: clip {clip!r}: {exc}") from None
    return skill_set.skills, skill_set.clips


class PriorController:
    """A checked prior policy's network: Bob's own observation (the training env's), the
    goal's numbers after it (the subclass's `observe`), absolute PD targets out."""

    def __init__(self, policy: PriorPolicy, label: str):
        from bob_description.model import load_bob
        from bob_sim.envs.observations import ObservationBuilder

        from ..checkpoints.policy import LoadedPolicy

        kind = policy.prior
        self.policy = policy
        _, layout, _ = load_bob()
        self.builder = ObservationBuilder(layout, None, None, reference=False)
        self.size = self.builder.size + kind.goal_obs
        try:
            self.network = LoadedPolicy(policy.folder, self.size, list(layout.joint_names), threads=1)
        except CheckpointError as exc:
            raise kind.error(f"{kind.what} {policy.folder}: {exc}") from None
        self.scale = policy.action_scale
        self.cap = policy.task.cap          # the goal distance it sees at most (the task's seen_distance)
        self.lo, self.hi = layout.joint_range.T
        self.name = f"{label}:{policy.meta.get('name', policy.folder.name)} ({policy.kind})"

    def own(self, o) -> np.ndarray:
        """(1, n): Bob's own state as the training env observes it (ObservationBuilder, no
        reference), from anything with the state's fields (an Observation, a SkillState)."""
        return self.builder.from_targets(o.root_pos[None], o.root_quat[None], o.root_lin_vel[None],
                                         o.root_ang_vel[None], o.joint_pos[None], o.joint_vel[None], o.body_pos[None],
                                         None)

    def targets(self, action: np.ndarray) -> np.ndarray:
        """The training env's absolute PD targets for an action: scaled, clipped to the ranges."""
        return np.clip(self.scale * np.asarray(action, dtype=float), self.lo, self.hi)
