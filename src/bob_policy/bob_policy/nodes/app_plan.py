"""What an app asks bob_policy before it starts a node: `app_plan APP JSON`. ROS-free.

The apps (bob_sim.apps.definitions) start the simulator on the clip the policy node will start
with, and refuse what the policy node would refuse (an unknown policy or policy set,
a multi-skill policy of another skill set) before any node runs. That takes
bob_policy's own code, which bob_sim does not import: the apps run this executable
by package name (as they run the policy node), hand it the app's arguments as JSON
and read one JSON line back:

    app_plan imitation '{"policy": "walk"}'               -> {"reference_clip": "deepmimic/walk"}
    app_plan strike '{"policy_set": "strike", "initial_skill": "", "prior": ""}'
    app_plan styles '{"policy": "walk_styles", "skill_set": "walk_styles", "initial_skill": ""}'
    app_plan shipped-styles '{"name": "walk_styles"}'     -> {"folder": PATH or null}

Refused input exits 2 with the reason alone on stderr (what the app raises).
"""
from __future__ import annotations

import json
import sys


def policy_clip(policy: str) -> str:
    """The clip a shipped policy (or checkpoint folder) imitates (its metadata says)."""
    from ..checkpoints.checkpoint import read_meta
    from ..checkpoints.library import resolve_policy
    return read_meta(resolve_policy(policy))["config"]["env"]["clip"]


def strike_clip(policy_set: str, initial: str, prior: str = "") -> str:
    """The initial skill's reference clip, resolved as the policy node will resolve it;
    a set's prior (`prior:`, or `prior` in its place) checked as the policy node will
    check it, a StrikePriorError saying why it cannot run."""
    from ..skills.policy_sets import PolicySetError, load_policy_set, resolve_skill
    from ..skills.strike_prior import check_strike_prior, resolve_strike_prior
    pset = load_policy_set(policy_set)
    if pset.prior is not None:
        check_strike_prior(resolve_strike_prior(prior or pset.prior.policy))
    elif prior:
        raise PolicySetError(f"policy set {pset.name!r} has no prior (`prior:`); prior:={prior!r} is for a set "
                             "with one, e.g. strike_anywhere")
    resolved = {}
    for spec in pset.skills:
        try:
            resolved[spec.name] = resolve_skill(spec)
        except PolicySetError:
            pass            # the node leaves it out and says why
    if not resolved:
        raise ValueError(f"policy set {pset.name!r}: no skill has anything to run")
    first = initial if initial in resolved else pset.initial if pset.initial in resolved else next(iter(resolved))
    return resolved[first].clip


def styles_clip(policy: str, skill_set: str, initial: str, recover_after_fall: float = 2.0) -> str:
    """The initial skill's clip, once the policy and the app's skill set agree."""
    from ..skills.styles import StylesConfig, start_clip
    return start_clip(StylesConfig(policy=policy, skill_set=skill_set, initial=initial,
                                   recover_after_fall=float(recover_after_fall)))


def shipped_styles(name: str):
    from ..skills.styles import shipped_styles_policy
    return shipped_styles_policy(name)


def navigate_plan(policy: str, initial: str) -> dict:
    """The clip Bob starts on and the checked navigate policy's folder."""
    from ..skills.navigate import check_navigate_policy, resolve_navigate
    checked = check_navigate_policy(resolve_navigate(policy))
    return {"reference_clip": checked.start_clip(initial), "folder": str(checked.folder)}


PLANS = {
    "imitation": lambda a: {"reference_clip": policy_clip(a["policy"])},
    "strike": lambda a: {"reference_clip": strike_clip(a["policy_set"], a.get("initial_skill", ""),
                                                       a.get("prior", ""))},
    "styles": lambda a: {"reference_clip": styles_clip(a["policy"], a["skill_set"], a.get("initial_skill", ""),
                                                       a.get("recover_after_fall", 2.0))},
    "shipped-styles": lambda a: {"folder": shipped_styles(a["name"])},
    "navigate": lambda a: navigate_plan(a.get("policy", ""), a.get("initial_skill", "")),
}


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 2 or argv[0] not in PLANS:
        print(f"usage: app_plan {{{','.join(PLANS)}}} JSON", file=sys.stderr)
        return 64
    try:
        answer = PLANS[argv[0]](json.loads(argv[1]))
    except ValueError as exc:        # refused input (CheckpointError, PolicySetError, StylesError ...)
        print(exc, file=sys.stderr)
        return 2
    print(json.dumps(answer))
    return 0


if __name__ == "__main__":
    sys.exit(main())
