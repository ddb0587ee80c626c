"""A warm start for the adversarial priors: the specialists distilled into a prior policy's form.

A prior policy (navigate_amp, navigate_app) follows no clip: it sees Bob's own state
and its goal (direction in the heading frame, distance) and acts with absolute PD
targets. Trained from scratch it falls within two seconds for a long time. The
specialists already walk, turn and stand; this run teaches their motion to a
student of exactly the prior's observation and action form (DAgger, as
bob_policy.training.distill does for the multi-skill policy, whose expert labelling and
beta mixing it reuses):

- The env runs the skill set's clips with a reference (`env.selector`), so each
  world's expert sees its own imitation observation and acts (its mean).
- The student sees what the prior will see: the prior's own env (built from its
  config, never stepped) is given this env's physics state and a goal made in
  hindsight from the reference, and computes the observation with its own code
  (ObservationBuilder without reference, the navigate task's `observe`). The goal
  is the placed reference root's ground position `goal_ahead_s` (U[a, b]) ahead: for a
  standing clip that is where Bob stands (distance ~0: at the goal, stand). With
  `goal_distance: [a, b]` a goal that lies beyond the task's success radius is
  moved out along the same direction to a distance drawn in U[a, b] per world
  (each episode and selection), never nearer than the reference's own: the prior
  trains on goals up to 15 m away, which a 2 s look-ahead (2.4 m) never shows, and
  a walk toward a point 10 m ahead is the same walk.
- Actions: the expert's residual a_e means PD targets q = clip(ref_next + s_e a_e)
  (s_e its action scale, 0.2); the student's absolute action for them is
  q / s_p (s_p the prior's action_scale). A world executes the expert's action
  with probability beta (annealed from beta[0] to beta[1] over `beta_samples`),
  else the student's sample (the prior's init_std of noise). The student's mean
  is regressed onto the experts' targets; its std stays the prior's init_std.
- The student's own state does not show the reference's phase, so once Bob drifts
  from his reference the expert's labels (its next pose and the correction toward
  it) are not a function of what the student sees. Every `resync_s` each world's
  reference is taken up again on the frame nearest Bob's pose and placed on him
  (the multi-clip source's matcher, as at a skill switch): the expert then shows
  how to go on from where Bob is. Labelled samples are kept in a buffer of the
  latest `buffer_samples` (DAgger aggregates its data) that the updates draw from
  (not saved with a checkpoint: a resumed run refills it).
- With `expert_noise` the experts act with the student's exploration noise (the
  prior's init_std; Laskey et al. 2017, DART): the student, which PPO will run with
  that noise, then learns how the experts recover from it, not only their clean path.
- The critic is not trained (it keeps its initial weights): the prior's reward
  (task + style) is not the imitation reward this env pays, so values learned
  here would be wrong there.
A skill whose expert is null is left out: the run's env draws only the skills
that have one (a skill set with those written into the run folder).

A walk-and-strike prior (strike_amp, strike_app: task `walk_strike`) sees a target
where navigate's sees a goal (bob_sim.envs.tasks.walk_strike: the same direction and
distance first, then its height and a hit flag). Its hindsight targets
(`StrikeTargets`): while a walk or turn is selected, the navigate goal above at a
height drawn from the expert strike's range; while a strike skill is selected (one
whose expert trained with a strike target: the punch, punch_strike), the target that
expert trained on, drawn when its clip is taken up as its training drew it (from the
reference pelvis at the strike frame, at the expert config's distance, bearing and
height), hit once the clip is past its strike frame. That expert sees its target
too (its 4 task inputs, `Distiller.task_inputs`), and a strike's reference is not
re-placed mid-strike (`resync_s`: a one-shot clip would start over in its guard).
The student so learns to walk to a target far off and to strike one in reach; PPO
then learns the approach between the two.

The product is a checkpoint of the prior's layout (observation size, joints,
absolute actions at its scale, network; normaliser included) that
`./bob train PRIOR_CONFIG --init FOLDER` accepts. Its `config.env` is the prior's
env (what its inputs and outputs mean); the distillation's own env and settings
are under `prior_distill`. Config: `run.prior_distill` (docs/training.md,
"Warm start for the priors"); `./bob train` runs it, checkpointing and resuming
as any run.
"""
from __future__ import annotations

import time
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Optional

import numpy as np
import torch
import yaml

from bob_sim.core.config import from_mapping
from bob_sim.envs.imitation import ImitationEnv
from bob_sim.envs.multi_clip import SkillSet
from bob_sim.envs.rotations import heading

from ..checkpoints.checkpoint import (CheckpointError, check_compatible, load_into, load_optimizer, read_history, read_meta,
                         save_checkpoint, warm_start)
from ..ppo.networks import ActorCritic, grad_dtype
from .distill import DistillConfig, Distiller

KIND = "prior_distill"


@dataclass
class PriorDistillConfig:
    prior: str = "navigate_amp.yaml"      # the prior's train config (relative: to this config's folder)
    experts: dict = field(default_factory=dict)   # skill -> specialist (shipped name or folder); null: left out
    beta: tuple = (1.0, 0.0)              # P(execute the expert's action), annealed ...
    beta_samples: float = 5e5             # ... over this many samples, then held at beta[1]
    goal_ahead_s: tuple = (2.0, 2.0)      # the hindsight goal: the reference's root U[a, b] s ahead (or one number)
    goal_distance: Optional[tuple] = None  # [a, b] m: a goal beyond the success radius moved out to U[a, b]
    resync_s: Optional[float] = 0.5       # each world's reference re-placed on Bob this often (null: never)
    expert_noise: bool = True             # the experts act with the student's exploration noise (DART)
    buffer_samples: float = 65536         # the labelled samples kept (DAgger's aggregate), the latest
    learning_rate: float = 1e-3

    @classmethod
    def from_dict(cls, d: dict) -> "PriorDistillConfig":
        d = dict(d)
        if isinstance(d.get("goal_ahead_s"), (int, float)):
            d["goal_ahead_s"] = [d["goal_ahead_s"]] * 2
        cfg = from_mapping(cls, d, "run.prior_distill")
        try:
            cfg.distill_config()
        except ValueError as exc:
            raise ValueError(str(exc).replace("run.distill", "run.prior_distill")) from None
        for name in ("buffer_samples",) + (("resync_s",) if cfg.resync_s is not None else ()):
            if not float(getattr(cfg, name)) > 0:
                raise ValueError(f"run.prior_distill.{name}: {getattr(cfg, name)}; expected > 0")
        cfg.goal_ahead_s = _range(cfg.goal_ahead_s, "goal_ahead_s", 1e-9)
        if cfg.goal_distance is not None:
            cfg.goal_distance = _range(cfg.goal_distance, "goal_distance", 0.0)
        return cfg

    def distill_config(self) -> DistillConfig:
        """The expert labelling and beta mixing of bob_policy.training.distill, for the skills with an expert."""
        return DistillConfig.from_dict({"experts": {k: v for k, v in self.experts.items() if v is not None},
                                        "samples": self.beta_samples, "beta": list(self.beta)})


def _range(value, name: str, low: float) -> tuple:
    try:
        a, b = (float(v) for v in value)
    except (TypeError, ValueError):
        a = b = float("nan")
    if not low <= a <= b:
        raise ValueError(f"run.prior_distill.{name}: {value!r}; expected [a, b] with {low:g} <= a <= b")
    return a, b


def expert_targets(env: ImitationEnv, residual: np.ndarray) -> np.ndarray:
    """(N, J): the PD targets an imitation env applies for residual actions now (its
    reference's next pose plus its action scale times the action, within the joints' range)."""
    return np.clip(env.reference.next_joint_pos() + env.cfg.action_scale * residual, env.lo, env.hi)


def residual_for(env: ImitationEnv, targets: np.ndarray) -> np.ndarray:
    """The residual action for which `env` applies the PD targets `targets` (within range)."""
    return (targets - env.reference.next_joint_pos()) / env.cfg.action_scale


class HindsightGoals:
    """Per world, the navigate goal the reference implies: its placed root's ground position
    U[`ahead_s`] ahead in the selected clip (a one-shot clip's last frame past its end),
    optionally moved out along the same direction (`distance`). A turning clip's goal
    lies at a bearing of half the turn it makes in that time (47 deg/s: 164 deg in 7 s),
    so a range of look-aheads shows goals to the side and behind."""

    def __init__(self, env: ImitationEnv, ahead_s: tuple, radius: float, distance: Optional[tuple],
                 rng: np.random.Generator):
        self.env, self.radius, self.distance, self.rng = env, radius, distance, rng
        self.steps = tuple(max(1, int(round(s / env.world.control_dt))) for s in ahead_s)
        self.ahead = np.full(env.num_envs, self.steps[0])
        self.far = np.zeros(env.num_envs)

    def draw(self, idx: np.ndarray) -> None:
        """New look-aheads and stretch distances for worlds that began an episode or a selection."""
        if idx.size:
            self.ahead[idx] = self.rng.integers(self.steps[0], self.steps[1] + 1, size=idx.size)
        if self.distance is not None and idx.size:
            self.far[idx] = self.rng.uniform(*self.distance, size=idx.size)

    def targets(self) -> np.ndarray:
        return self.goals()

    def hit(self) -> None:
        return None

    def goals(self) -> np.ndarray:
        ref, lay = self.env.reference, self.env.layout
        ahead = ref.placed(ref.frame + self.ahead)["root_pos"][:, :2]
        if self.distance is None:
            return ahead
        root = self.env.world.qpos[:, lay.root_qpos:lay.root_qpos + 2]
        delta = ahead - root
        d = np.linalg.norm(delta, axis=1)
        scale = np.where(d > self.radius, np.maximum(d, self.far) / np.maximum(d, 1e-9), 1.0)
        return root + delta * scale[:, None]


class StrikeTargets:
    """Per world, the walk-and-strike target the reference implies (the module's
    docstring): `targets()` (N, 3, world) and `hit()` (N,). `strikes`: skill index ->
    the strike expert's StrikeConfig (distance, bearing, angle, height, limb)."""

    def __init__(self, env: ImitationEnv, goals: HindsightGoals, strikes: dict, rng: np.random.Generator):
        from bob_sim.envs.strike import limb_strike_frame

        self.env, self.goals, self.strikes, self.rng = env, goals, strikes, rng
        n = env.num_envs
        self.strike_frame = np.full(env.reference.num_skills, np.iinfo(np.int64).max)
        for c, cfg in strikes.items():
            self.strike_frame[c] = limb_strike_frame(cfg, env.reference.tracks[c], env.layout)
        heights = [tuple(cfg.height) for cfg in strikes.values()]
        self.height_range = (min(h[0] for h in heights), max(h[1] for h in heights))
        self.height = np.full(n, float(np.mean(self.height_range)))
        self.target = np.zeros((n, 3))

    def striking(self) -> np.ndarray:
        return np.isin(self.env.reference.skill, list(self.strikes))

    def draw(self, idx: np.ndarray) -> None:
        """New targets for worlds that began an episode or a selection (after the take-up)."""
        self.goals.draw(idx)
        if not idx.size:
            return
        self.height[idx] = self.rng.uniform(*self.height_range, size=idx.size)
        ref = self.env.reference
        for c, cfg in self.strikes.items():
            rows = idx[ref.skill[idx] == c]
            if not rows.size:
                continue
            at = ref.placed(np.full(rows.size, self.strike_frame[c]), rows)["root_pos"]
            start = ref.placed(np.zeros(rows.size, dtype=np.int64), rows)["root_quat"]
            yaw = heading(start) + cfg.bearing + self.rng.uniform(-cfg.angle, cfg.angle, size=rows.size)
            d = self.rng.uniform(*cfg.distance, size=rows.size)
            self.target[rows] = np.stack([at[:, 0] + d * np.cos(yaw), at[:, 1] + d * np.sin(yaw),
                                          self.rng.uniform(*cfg.height, size=rows.size)], axis=1)

    def targets(self) -> np.ndarray:
        out = np.concatenate([self.goals.goals(), self.height[:, None]], axis=1)
        striking = self.striking()
        out[striking] = self.target[striking]
        return out

    def hit(self) -> np.ndarray:
        ref = self.env.reference
        return self.striking() & (ref.frame > self.strike_frame[ref.skill])

    def expert_inputs(self, skill: int, rows: np.ndarray) -> np.ndarray:
        """A strike expert's 4 task inputs (bob_sim.envs.strike.target_observation) for worlds `rows`."""
        from bob_sim.envs.strike import target_observation

        a = self.env.layout.root_qpos
        q = self.env.world.qpos[rows]
        return target_observation(self.targets()[rows], self.hit()[rows], q[:, a:a + 3], q[:, a + 3:a + 7])


def resync(env: ImitationEnv, idx: np.ndarray) -> None:
    """Worlds `idx` take up their selected clip again on the frame nearest Bob's pose, the
    reference turned and shifted onto him (what a skill switch does, without the switch)."""
    env.reference.take_up(idx, env.reference.skill[idx], env.bob_state())


class LabelBuffer:
    """The latest `size` (student observation, label) pairs, a ring."""

    def __init__(self, size: int, num_obs: int, num_actions: int):
        self.obs, self.labels = torch.zeros(size, num_obs), torch.zeros(size, num_actions)
        self.count = self.next = 0

    def add(self, obs: torch.Tensor, labels: torch.Tensor) -> None:
        keep = ~torch.isnan(labels[:, 0])         # a world whose skill has no expert has no label
        obs, labels = obs[keep][-len(self.obs):], labels[keep][-len(self.obs):]
        idx = (self.next + torch.arange(len(obs))) % len(self.obs)
        self.obs[idx], self.labels[idx] = obs, labels
        self.next = int((self.next + len(obs)) % len(self.obs))
        self.count = min(len(self.obs), self.count + len(obs))

    def sample(self, n: int) -> tuple[torch.Tensor, torch.Tensor]:
        idx = torch.randint(0, self.count, (n,))
        return self.obs[idx], self.labels[idx]


def check_prior(env_cfg, where: str) -> None:
    """Refuse a prior whose form this run cannot make: no reference, absolute actions, one navigate task."""
    kinds = [kind for kind, _ in env_cfg.task_entries()]
    if env_cfg.dataset_starts is None or env_cfg.action_mode != "absolute" or kinds not in (["navigate"],
                                                                                           ["walk_strike"]):
        raise ValueError(f"run.prior_distill.prior: {where} is not an adversarial prior's (env.dataset_starts "
                         f"{env_cfg.dataset_starts!r}, env.action_mode {env_cfg.action_mode!r}, tasks {kinds}; "
                         "expected dataset starts, absolute actions and the one task navigate or walk_strike)")


class StudentView:
    """The prior's own env (never stepped) as the student's eyes: given an imitation env's
    physics state and goals, its `observe()` is what the prior policy would see."""

    def __init__(self, prior_env: ImitationEnv):
        check_prior(prior_env.cfg, "the prior's env")
        self.env, self.task = prior_env, prior_env.tasks[0]

    @property
    def radius(self) -> float:
        return float(self.task.cfg.radius)

    @property
    def strikes(self) -> bool:
        """A walk-and-strike prior (its goals are targets: x, y, z and a hit flag)."""
        return self.task.name == "walk_strike"

    @property
    def distance_column(self) -> int:
        """Where the goal's distance is in the observation (navigate: last; walk_strike: before height, hit)."""
        return -3 if self.strikes else -1

    def observe(self, world, goals: np.ndarray, hit: Optional[np.ndarray] = None) -> np.ndarray:
        w = self.env.world
        w.state[:], w.sensors[:] = world.state, world.sensors
        if self.strikes:
            self.task.target[:], self.task.hit[:] = goals, hit
        else:
            self.task.goal[:] = goals[:, :2]
        return self.env.observe()


def absolute_labels(env: ImitationEnv, residual: torch.Tensor, prior_scale: float) -> torch.Tensor:
    """Experts' residual actions (NaN rows: no expert) as the student's absolute actions."""
    return torch.from_numpy(expert_targets(env, residual.numpy()) / prior_scale).float()


class PriorDistillRun:
    """`./bob train CONFIG` for a config with `run.prior_distill`: the same folder layout,
    checkpoints, `--resume`, TensorBoard and progress lines as a PPO run."""

    def __init__(self, cfg, out: Path, resume: bool | Path = False, init: Optional[Path] = None):
        from .train import TrainConfig       # here: training imports this module
        self.cfg, self.out = cfg, Path(out)
        pd: PriorDistillConfig = cfg.run.prior_distill
        torch.manual_seed(cfg.run.seed)
        torch.set_num_threads(cfg.run.torch_threads)
        nthread = cfg.run.physics_threads or None
        self.prior_path = self._prior_path(pd.prior, cfg.source)
        self.prior = TrainConfig.load(self.prior_path)
        check_prior(self.prior.env, str(self.prior_path))
        if cfg.env.selector is None:
            raise ValueError("run.prior_distill needs env.selector: the skill set's clips, with a reference each, "
                             "whose specialists are the experts")
        env_cfg = replace(cfg.env, selector=replace(cfg.env.selector, skill_set=self._skill_set(pd)))
        self.env = ImitationEnv(env_cfg, nthread=nthread)
        self.view = StudentView(ImitationEnv(replace(self.prior.env, num_envs=cfg.env.num_envs, seed=cfg.run.seed),
                                             nthread=1))
        prior_env = self.view.env
        self.prior_scale = float(self.prior.env.action_scale)
        self.distiller = Distiller(pd.distill_config(), self.env, np.random.default_rng(cfg.run.seed + 1))
        self.goals = HindsightGoals(self.env, pd.goal_ahead_s, self.view.radius, pd.goal_distance,
                                    np.random.default_rng(cfg.run.seed + 2))
        if self.view.strikes:
            self.goals = StrikeTargets(self.env, self.goals, self._strike_experts(pd),
                                       np.random.default_rng(cfg.run.seed + 3))
            self.distiller.task_inputs = self.goals.expert_inputs
        p = self.prior.ppo      # the student is the prior's network, exploring with its init_std
        self.model = ActorCritic(prior_env.num_obs, prior_env.num_actions, p.actor_hidden, p.critic_hidden,
                                 p.init_std)
        self.model.set_grad_dtype(grad_dtype(cfg.ppo.backward_precision))
        self.optimizer = torch.optim.Adam(self.model.actor.parameters(), lr=pd.learning_rate)
        self.buffer = LabelBuffer(int(pd.buffer_samples), prior_env.num_obs, prior_env.num_actions)
        self.resync_steps = (max(1, int(round(pd.resync_s / self.env.world.control_dt)))
                             if pd.resync_s is not None else None)
        self.sync_left = np.zeros(self.env.num_envs, dtype=np.int64)
        self.samples, self.iterations, self.wall = 0, 0, 0.0
        self.history: list[dict] = []
        self.init = str(init) if init else None
        if resume:
            self._resume(self.out / "latest" if resume is True else Path(resume))
        elif init is not None:
            warm_start(self.model, init, prior_env.num_obs, list(prior_env.layout.joint_names),
                       {"mode": self.prior.env.action_mode, "action_scale": self.prior.env.action_scale})
            self.model.log_std.data.fill_(float(np.log(p.init_std)))
            print(f"[prior_distill] student starts from {init}", flush=True)
        from torch.utils.tensorboard import SummaryWriter
        self.tb = SummaryWriter(str(self.out / "tb"))

    @staticmethod
    def _prior_path(prior: str, source: str) -> Path:
        path = Path(prior)
        if not path.is_absolute() and source and (Path(source).parent / path).exists():
            path = Path(source).parent / path
        if not path.exists():
            raise ValueError(f"run.prior_distill.prior: no config {prior!r} (relative to {Path(source).parent} "
                             "or the working directory)")
        return path

    def _strike_experts(self, pd: PriorDistillConfig) -> dict:
        """Skill index -> StrikeConfig, for the skills whose expert trained with a strike target."""
        from bob_sim.envs.strike import StrikeConfig

        from ..checkpoints.library import resolve_policy
        skills = self.env.reference.skill_set.skills
        found = {}
        for c, name in enumerate(skills):
            strike = (read_meta(resolve_policy(str(pd.experts[name]))).get("config", {}).get("env", {})
                      .get("strike"))
            if strike:
                found[c] = StrikeConfig.from_dict({k: v for k, v in strike.items() if k != "curriculum"})
        if not found:
            raise ValueError(f"run.prior_distill.experts: the prior {self.prior_path.name} strikes (task walk_strike), "
                             f"and no expert of {list(skills)} was trained with a strike target (env.strike), "
                             "e.g. punch: punch_strike")
        return found

    def _skill_set(self, pd: PriorDistillConfig) -> str:
        """The env's skill set: the selector's, less the skills whose expert is null (a copy
        written into the run folder)."""
        name = self.cfg.env.selector.skill_set
        skills = SkillSet.load(name)
        unknown = sorted(set(pd.experts) - set(skills.skills))
        missing = sorted(set(skills.skills) - set(pd.experts))
        if unknown or missing:
            raise ValueError(f"run.prior_distill.experts: skill set {skills.name} has {list(skills.skills)}; "
                             + (f"not skills of it: {unknown}" if unknown else f"say an expert (or null) for {missing}"))
        kept = [i for i, s in enumerate(skills.skills) if pd.experts[s] is not None]
        if len(kept) == len(skills.skills):
            return name
        if len(kept) < 2:
            raise ValueError(f"run.prior_distill.experts: {len(kept)} skill(s) with an expert; the multi-clip env "
                             "needs two or more")
        entry = lambda i: {"name": skills.skills[i], "clip": skills.clips[i],  # noqa: E731
                           **({"frames": list(skills.frames[i])} if skills.entry_frames(i) else {}),
                           "leave": skills.leave_rule(i)}
        path = self.out / "skill_set.yaml"
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(yaml.safe_dump({"name": f"{skills.name}_with_experts",
                                        "skills": [entry(i) for i in kept]}, sort_keys=False))
        print(f"[prior_distill] left out (no expert): {[s for s in skills.skills if pd.experts[s] is None]}",
              flush=True)
        return str(path)

    # -- one step's pieces -------------------------------------------------------------
    def student_obs(self) -> torch.Tensor:
        return torch.as_tensor(self.view.observe(self.env.world, self.goals.targets(), self.goals.hit()),
                               dtype=torch.float32)

    def step(self, obs: torch.Tensor, student_obs: torch.Tensor):
        """Act once: the student samples its absolute action, the experts label, beta picks
        what is executed. Returns (the env's step, the student's labels)."""
        action, _, _ = self.model.act(student_obs)
        targets = np.clip(self.prior_scale * action.numpy(), self.env.lo, self.env.hi)
        student = torch.from_numpy(residual_for(self.env, targets)).float()
        executed = self.distiller.act(obs, student, self.samples)
        labels = absolute_labels(self.env, self.distiller.labels.pop(), self.prior_scale)
        by_expert = (executed != student).any(1)
        if self.cfg.run.prior_distill.expert_noise:
            # The student's exploration noise (rad, at the prior's scale) in the expert's residual units.
            std = self.model.log_std.exp() * self.prior_scale / self.env.cfg.action_scale
            executed = torch.where(by_expert[:, None], executed + std * torch.randn_like(executed), executed)
        return self.env.step(executed.numpy()), labels, float(by_expert.float().mean())

    def update(self, new: int) -> float:
        """Regress the student's mean onto the experts' targets: `epochs` x `num_minibatches`
        minibatches of new / num_minibatches samples from the buffer."""
        p = self.cfg.ppo
        if self.buffer.count == 0:
            return float("nan")
        size = max(1, new // p.num_minibatches)
        total, count = 0.0, 0
        for _ in range(p.epochs * p.num_minibatches):
            obs, labels = self.buffer.sample(size)
            loss = (self.model.actor(self.model.normalizer(obs)) - labels).square().mean()
            self.optimizer.zero_grad()
            loss.backward()
            torch.nn.utils.clip_grad_norm_(self.model.actor.parameters(), p.max_grad_norm)
            self.optimizer.step()
            total, count = total + float(loss.detach()), count + 1
        return total / max(count, 1)

    def resync(self, fresh: np.ndarray) -> bool:
        """Re-place the references that are due (`resync_s`); True if any was."""
        if self.resync_steps is None:
            return False
        self.sync_left -= 1
        self.sync_left[fresh] = self.resync_steps
        due = np.flatnonzero(self.sync_left <= 0)
        if isinstance(self.goals, StrikeTargets):
            due = due[~self.goals.striking()[due]]     # mid-strike: a one-shot clip is not taken up again
        if due.size:
            resync(self.env, due)
            self.sync_left[due] = self.resync_steps
        return bool(due.size)

    # -- the run -------------------------------------------------------------------------
    def train(self, command: str, close: bool = True) -> Path:
        cfg, env, model = self.cfg, self.env, self.model
        obs = torch.as_tensor(env.reset(), dtype=torch.float32)
        self.goals.draw(np.arange(env.num_envs))
        s_obs = self.student_obs()
        if self.samples == 0 and self.init is None:
            model.normalizer.update(s_obs)
        ep_len = np.zeros(env.num_envs)
        start = time.monotonic() - self.wall
        last_print = 0.0
        while self.samples < cfg.run.max_samples and self.wall < cfg.run.max_wall_s:
            t0 = time.monotonic()
            torch.set_num_threads(max(1, min(cfg.run.act_threads, cfg.run.torch_threads)))
            beta = self.distiller.beta(self.samples)
            rows_obs, rows_label, shares, track, dist, ended, falls = [], [], [], [], [], [], 0
            with torch.no_grad():
                for _ in range(cfg.ppo.steps_per_env):
                    (next_obs, _, done, info), labels, share = self.step(obs, s_obs)
                    rows_obs.append(s_obs)
                    rows_label.append(labels)
                    shares.append(share)
                    dist.append(float(s_obs[:, self.view.distance_column].mean()))
                    track.append(info["tracking_error"]["root_relative"].mean())
                    falls += int(info["fell"].sum())
                    ep_len += 1
                    ended += ep_len[done].tolist()
                    ep_len[done] = 0
                    fresh = done | info["selection_changed"]       # placed on Bob already
                    self.goals.draw(np.flatnonzero(fresh))
                    if self.resync(fresh):
                        next_obs = env.observe()
                    obs = torch.as_tensor(next_obs, dtype=torch.float32)
                    s_obs = self.student_obs()
            collect = time.monotonic() - t0
            torch.set_num_threads(cfg.run.torch_threads)
            batch = torch.cat(rows_obs)
            self.buffer.add(batch, torch.cat(rows_label))
            bc = self.update(len(batch))
            model.normalizer.update(batch)
            n = cfg.ppo.steps_per_env * env.num_envs
            self.iterations += 1
            self.samples += n
            self.wall = time.monotonic() - start
            row = {"iteration": self.iterations, "samples": self.samples, "wall_s": round(self.wall, 1),
                   "samples_per_s": round(n / (time.monotonic() - t0), 1), "bc_loss": round(bc, 5),
                   "beta": round(beta, 4), "expert_share": round(float(np.mean(shares)), 4),
                   "episode_len_s": round(float(np.mean(ended)) * env.world.control_dt, 3) if ended else None,
                   "falls": falls, "tracking_error_cm": round(float(np.mean(track)) * 100, 2),
                   "goal_distance_m": round(float(np.mean(dist)), 3), "collect_s": round(collect, 2)}
            self.history.append(row)
            for k, v in row.items():
                if isinstance(v, (int, float)) and k != "iteration":
                    self.tb.add_scalar(f"prior_distill/{k}", v, self.samples)
            if time.monotonic() - last_print > 10 or self.iterations == 1:
                last_print = time.monotonic()
                frac = max(self.samples / cfg.run.max_samples, self.wall / cfg.run.max_wall_s)
                print(f"[prior_distill {cfg.name}] it {self.iterations:5d}  {self.samples / 1e6:7.2f} M  "
                      f"{frac * 100:5.1f} %  {row['samples_per_s']:7.0f} samples/s  bc {bc:.4f}  beta {beta:.2f}  "
                      f"falls {falls:4d}  ep {row['episode_len_s'] or 0:5.2f} s  track {row['tracking_error_cm']:5.2f} cm"
                      f"  goal {row['goal_distance_m']:.2f} m", flush=True)
            if self.iterations % cfg.run.checkpoint_every == 0:
                self.save(command)
        path = self.save(command)
        if close:
            self.tb.close()
            self.close()
        print(f"[prior_distill {cfg.name}] done: {self.samples / 1e6:.2f} M samples in {self.wall / 60:.1f} min "
              f"-> {path}; warm-start the prior with ./bob train {self.prior_path} --init {path}", flush=True)
        return path

    def close(self) -> None:
        self.env.close()
        self.view.env.close()

    # -- checkpoints ---------------------------------------------------------------------
    def metadata(self, command: str) -> dict:
        """The prior's layout and config (what --init checks and what its inputs mean), this
        run's own under `prior_distill`."""
        from .train import policy_metadata
        meta = policy_metadata(self.prior, self.view.env)
        pd = self.cfg.run.prior_distill
        meta.update(name=self.cfg.name, kind=KIND)
        meta["config"] = {"env": asdict(self.prior.env), "ppo": asdict(self.prior.ppo)}
        meta[KIND] = {"prior": str(self.prior_path), "source": self.cfg.source,
                      "skills": list(self.env.reference.skill_set.skills),
                      "experts": {k: (str(v) if v is not None else None) for k, v in pd.experts.items()},
                      "env": asdict(self.cfg.env), "ppo": asdict(self.cfg.ppo), "run": asdict(self.cfg.run),
                      "critic": "untrained (initial weights): the prior's rewards are not this env's"}
        meta["training"] = {"samples": self.samples, "iterations": self.iterations, "wall_s": round(self.wall, 1),
                            "seed": self.cfg.run.seed, "command": command, "init": self.init,
                            "machine": f"{torch.get_num_threads()} torch threads, "
                                       f"{self.env.world.nthread} physics threads",
                            "history": self.history[-200:]}
        meta["metrics"] = {"training": self.history[-1] if self.history else {}}
        return meta

    def save(self, command: str) -> Path:
        return save_checkpoint(self.out / "latest", self.model, self.metadata(command), self.optimizer)

    def _resume(self, folder: Path) -> None:
        meta = read_meta(folder)
        if meta.get("kind") != KIND:
            raise CheckpointError(f"{folder}: not a prior distillation's checkpoint (kind {meta.get('kind')!r}); "
                                  "start one with --init, or resume a run of this config")
        env = self.view.env
        check_compatible(meta, env.num_obs, list(env.layout.joint_names), str(folder))
        load_into(self.model, folder)
        if not load_optimizer(self.optimizer, folder):
            raise CheckpointError(f"{folder}: no optimizer state, so the run cannot go on from it")
        t = meta["training"]
        self.samples, self.iterations, self.wall = int(t["samples"]), int(t["iterations"]), float(t["wall_s"])
        self.init = t.get("init")
        self.history = read_history(folder)
        for g in self.optimizer.param_groups:
            g["lr"] = self.cfg.run.prior_distill.learning_rate
        print(f"[prior_distill] resumed {folder}: {self.samples / 1e6:.2f} M samples, {self.wall / 60:.1f} min",
              flush=True)
