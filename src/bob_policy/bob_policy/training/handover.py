"""Handover states recorded from a trained policy: where a skill switch finds Bob.

A policy trained with transition starts from another *clip* still falls when the
app hands it Bob from another *policy*: policies run lower and faster than their
clips (bob_sim.envs.transitions). This runs the source policy as the app does
(deterministic actions, in its own training env with its task) and keeps Bob's
state on the reference frames the switch leaves it from.

How the source's episodes start matters as much. A looping skill (the walk) runs
long enough in the app to forget how it began, so its episodes start on its own
reference states. A one-shot skill (the punch) always begins with a switch, so
its episodes all start as its own transition starts say, from its sources'
recorded states in turn (one level deep: those are started on their reference);
so does a looping skill the app leaves soon after it began (the source's
`switched_in`: the kick, one cycle after the walk handed over).
Started on its own reference instead, the punch's states on its leave frames
(50-53) were narrower than the app's (pelvis height, sideways speed), and a walk
trained on them fell after 5 of 96 of them but after 7 of 29 of the app's
(`./bob eval-switches`); of the states recorded as here, after 13 of 96.

States from the first `WARMUP_S` of an episode are dropped (they are still the
clip's, from the reference state start), and so are those in the
`FALL_MARGIN_S` before a fall: a switch there would hand over a fall.
"""
from __future__ import annotations

import numpy as np

from bob_sim.envs.imitation import ImitationEnv
from bob_sim.envs.transitions import HandoverStates, TransitionSource, frame_window

from ..checkpoints.checkpoint import read_meta
from ..checkpoints.library import resolve_policy
from ..checkpoints.policy import LoadedPolicy, policy_env_config

WARMUP_S = 0.3
FALL_MARGIN_S = 1.0
KEYS = ("root_pos", "root_quat", "joint_pos", "root_lin_vel", "root_ang_vel", "joint_vel", "body_pos")


def record_handover_states(source: TransitionSource, episodes: int = 64, seed: int = 0,
                           nthread: int | None = None, depth: int = 1) -> HandoverStates:
    if source.policy is None:
        raise ValueError(f"not a policy source: {source}")
    folder = resolve_policy(source.policy)
    meta = read_meta(folder)
    has_starts = bool(meta["config"]["env"].get("transitions"))
    begins_with_switch = source.switched_in if source.switched_in is not None else not meta["clip"]["loop"]
    if source.switched_in and not has_starts:
        raise ValueError(f"transition source {source.policy!r}: switched_in, but the policy was trained "
                         "without transition starts to start it from")
    switched_in = depth > 0 and begins_with_switch and has_starts
    # Episodes of `seconds`: a state in the last FALL_MARGIN_S is kept unchecked. Running a
    # margin past the end to check those too drops the kick's states it would fall from a
    # cycle later, which the walk, taking over there, still has to learn. Tried once: the
    # walk trained on 2.4 M samples more with it fell after 50 of 65 kick handovers, 34
    # of 64 before (./bob eval-switches, the set with the trained kick, seeds 0-2; not separated from
    # the extra training).
    overrides = dict(num_envs=episodes, seed=seed, episode_start_s=source.seconds, episode_end_s=source.seconds)
    if switched_in:
        cfg = policy_env_config(meta, keep_transitions=True, **overrides)
        cfg.transitions.fraction = 1.0
    else:
        cfg = policy_env_config(meta, **overrides)
    env = ImitationEnv(cfg, nthread=nthread, record_policy=lambda s: record_handover_states(
        s, episodes, seed, nthread, depth - 1))
    try:
        policy = LoadedPolicy(folder, env.num_obs, list(env.layout.joint_names))
        window = np.zeros(env.ref.num_frames, dtype=bool)
        window[list(frame_window(source.frames, env.ref, False))] = True
        dt = env.world.control_dt
        warmup, margin = int(round(WARMUP_S / dt)), int(round(FALL_MARGIN_S / dt))
        kept: dict[str, list] = {k: [] for k in KEYS}
        episode_of, step_of = [], []             # per kept state: (world, episode) and its step
        episode = np.zeros(episodes, dtype=np.int64)
        falls = {}                               # (world, episode) -> the step it fell on
        obs = env.reset()
        last_steps = np.zeros(episodes, dtype=np.int64)
        for _ in range(int(round(source.seconds / dt))):
            obs, _, done, info = env.step(policy.act(obs))     # ended worlds restart on a random frame
            steps = env.steps.copy()
            i, _ = env.ref.index(env.frame)
            keep = window[i] & (steps >= warmup) & ~done
            if keep.any():
                state = env.bob_state()
                for k in KEYS:
                    kept[k].append(state[k][keep])
                episode_of.extend(zip(np.flatnonzero(keep), episode[keep]))
                step_of.extend(steps[keep])
            for w in np.flatnonzero(info["fell"] | info["nan"]):
                falls[(int(w), int(episode[w]))] = int(last_steps[w]) + 1
            episode[done] += 1
            last_steps = steps
    finally:
        env.close()
    if not step_of:
        return HandoverStates(*(np.zeros((0,)) for _ in KEYS))
    ok = np.array([falls.get((int(w), int(e)), np.inf) - s > margin
                   for (w, e), s in zip(episode_of, step_of)])
    return HandoverStates(*(np.concatenate(kept[k])[ok] for k in KEYS))
