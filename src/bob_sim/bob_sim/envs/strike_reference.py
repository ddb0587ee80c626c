"""How a clip's own motion fares against a strike task's targets.

A strike policy is paid for imitating its clip and for hitting its targets. Where
the clip itself would hit a target the two agree; where the clip's pelvis, torso or
head would touch it first (which fails it), or its limb would pass wide or slow,
the policy has to leave the clip to hit, against most of its reward. This plays
the clip kinematically (no physics, no policy) against targets drawn exactly as
training draws them (`StrikeTask`, Bob on the reference) and judges each by the
task's rule, finely sampled in time as the simulator's physics steps are: how
much of a target distribution imitation alone would hit, and how much asks for
another motion.
"""
from __future__ import annotations

from dataclasses import replace

import mujoco
import numpy as np

from bob_retarget.sampler import ClipSampler

from .strike import StrikeTask

OUTCOMES = ("hit", "wide", "slow", "touched")


def reference_outcomes(env_cfg, targets: int = 600, seed: int = 0, substeps: int = 8,
                       chunk: int = 200) -> tuple[np.ndarray, list[str]]:
    """(drawn distance per target, its outcome: one of OUTCOMES) for `targets` targets
    of `env_cfg.strike` (an ImitationConfig), against the clip's motion sampled
    `substeps` times per control step."""
    from .imitation import ImitationEnv
    if env_cfg.strike is None:
        raise ValueError(f"{env_cfg.clip}: the config has no strike task (env.strike)")
    env = ImitationEnv(replace(env_cfg, num_envs=1, transitions=None))     # its model, layout and reference
    env.close()
    model, layout, ref, clip, control_dt = env.world.model, env.layout, env.ref, env.clip, env.world.control_dt
    stated = replace(env_cfg.strike, curriculum=None)                        # the distribution `bob eval` uses
    task = StrikeTask(stated, model, layout, targets, np.random.default_rng(seed), ref)
    c, k = task.cfg, task.strike_frame
    # The target a training episode kicks at: a loop's second strike, drawn when its
    # first one is `respawn_after_s` past; a one-shot clip's, drawn at its start.
    strike, appear = (k + ref.num_frames, k + task.respawn_frames + 1) if ref.loop else (k, 0)   # as advance()
    now = np.full(targets, appear)
    i, _ = ref.index(now)
    task.reset(np.arange(targets), now, ref.root_pos[i] + ref.offset(now), ref.root_quat[i])
    # Judged from its appearance until it is replaced (a hit after its moment still counts).
    dt = control_dt / substeps
    times = np.arange(appear * control_dt, (strike + task.respawn_frames) * control_dt, dt)
    pos, quat = _bodies(model, layout, ClipSampler(clip), times)
    outcomes = []
    for lo in range(0, targets, chunk):
        part = slice(lo, min(lo + chunk, targets))
        outcomes += _judge(task, part, pos, quat, dt)
    return task.drawn.copy(), outcomes


def _bodies(model, layout, sampler: ClipSampler, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(T, B, 3) body positions and (T, B, 4) orientations of the clip at `times`."""
    data = mujoco.MjData(model)
    a = layout.root_qpos
    pos = np.empty((len(times), len(layout.body_ids), 3))
    quat = np.empty((len(times), len(layout.body_ids), 4))
    for n, t in enumerate(times):
        p = sampler.sample(float(t))
        data.qpos[a:a + 3], data.qpos[a + 3:a + 7] = p.root_pos, p.root_quat
        data.qpos[layout.qpos_idx] = p.joint_pos
        mujoco.mj_kinematics(model, data)
        pos[n], quat[n] = data.xpos[layout.body_ids], data.xquat[layout.body_ids]
    return pos, quat


def _judge(task: StrikeTask, part: slice, pos: np.ndarray, quat: np.ndarray, dt: float) -> list[str]:
    """The task's rule (StrikeTask.update) over time for the targets in `part`."""
    target = task.target[part]
    body_pos = np.broadcast_to(pos, (len(target),) + pos.shape)
    body_quat = np.broadcast_to(quat, (len(target),) + quat.shape)
    near, _, _ = task._distances(body_pos, body_quat, task.forbidden_body, task.forbidden_local, target)
    touch = np.any(near <= task.cfg.radius + task.forbidden_thick, axis=-1)            # (n, T)
    dist, to_target, arm = task._distances(body_pos, body_quat, task.point_body, task.point_local, target)
    points = np.broadcast_to(pos[:, task.point_body], dist.shape + (3,)) + arm
    vel = np.gradient(points, dt, axis=1)
    speed = (vel * to_target).sum(-1) / np.maximum(dist, 1e-6)
    inside = dist - task.point_thick <= task.cfg.radius          # the limb's surface, as the hit rule judges it
    strikes = np.any(inside & (speed >= task.min_speed), axis=-1)
    never = touch.shape[1]
    first_touch = np.where(touch.any(1), touch.argmax(1), never)
    first_hit = np.where(strikes.any(1), strikes.argmax(1), never)
    reached = np.any(inside, axis=-1)
    first_inside = np.where(reached.any(1), reached.argmax(1), never)
    out = []
    for h, t, r in zip(first_hit, first_touch, first_inside):
        out.append("hit" if h < t else "touched" if t < never else "slow" if r < never else "wide")
    return out
