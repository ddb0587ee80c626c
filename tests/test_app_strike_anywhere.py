"""The strike app with the policy set `strike_anywhere`, headless in lock-step, short: a
scripted right-hand goal 5 m off in the `bob` frame goes to the walk-and-strike prior
(no ghost while it runs), times out, and Bob goes back to the walk; a `reference`-frame
right-hand goal then goes to the punch. The bag is recorded and evaluated.

The prior is a strike_amp checkpoint trained for two tiny iterations (its weights are
all but random: the test is about the plumbing, not about striking)."""
from pathlib import Path

import pytest
import yaml

from bob_description.ros.tf import stamp_to_sec
from bob_sim.apps.runner import run_app
from bob_sim.bags.bag import read_bag
from bob_sim.core.tasks import EventType
from bob_sim.evaluation.evaluate import evaluate_bag
from bob_sim.nodes import topics

ROOT = Path(__file__).resolve().parents[1]
DURATION = 5.5
SCRIPT = {"actions": [
    {"at": 0.5, "strike": {"id": "far", "limb": "right_hand", "frame": "bob", "position": [5.0, 2.0, 1.3],
                           "timeout": 1.2}},
    {"at": 3.6, "strike": {"id": "near", "limb": "right_hand", "frame": "reference", "skill": "walk",
                           "timeout": 1.5}}]}
TINY = ["--threads", "1", "--set", "env.num_envs=4", "--set", "ppo.steps_per_env=8", "--set", "run.max_samples=64",
        "--set", "ppo.actor_hidden=[32, 32]", "--set", "ppo.critic_hidden=[32, 32]",
        "--set", "run.adversarial.discriminator={hidden: [32, 32], minibatch: 64}"]


@pytest.fixture(scope="module")
def bag(tmp_path_factory):
    from bob_policy.training.train import main as train
    root = tmp_path_factory.mktemp("strike_anywhere")
    assert train([str(ROOT / "src/bob_policy/config/train/strike_amp.yaml"), "--out", str(root / "prior"),
                  *TINY]) == 0
    script = root / "script.yaml"
    script.write_text(yaml.safe_dump(SCRIPT))
    assert run_app("strike", {"duration": str(DURATION), "record": str(root / "bag"), "script": str(script),
                              "policy_set": "strike_anywhere", "prior": str(root / "prior" / "latest")}) == 0
    return root / "bag"


def _messages(bag, topic):
    return [(round(stamp_to_sec(m.header.stamp), 6), m) for _, _, _, m in read_bag(bag, [topic])]


def test_a_goal_anywhere_goes_to_the_prior_and_bob_walks_again_once_it_ends(bag):
    names = [(EventType(e.type).name, e.goal_id or e.detail) for _, e in _messages(bag, topics.EVENTS.name)
             if EventType(e.type).name in ("GOAL_SET", "SKILL_CHANGED", "TIMEOUT", "HIT", "FAILED")]
    i = names.index(("GOAL_SET", "far"))
    assert names[i + 1:i + 4] == [("SKILL_CHANGED", "strike_prior"), ("TIMEOUT", "far"), ("SKILL_CHANGED", "walk")]
    # The `reference` goal (on the walk's hand path) is the punch's, not the prior's.
    j = names.index(("GOAL_SET", "near"))
    assert ("SKILL_CHANGED", "punch") in names[j:] and ("SKILL_CHANGED", "strike_prior") not in names[j:]
    # The prior's reference names no clip; the simulator drew no ghost while it ran.
    refs = _messages(bag, topics.REFERENCE.name)
    (t_on, prior), = [(t, r) for t, r in refs if r.skill == "strike_prior"]
    t_off = min(t for t, r in refs if t > t_on)
    assert prior.clip == "" and not prior.hold_root
    ghost = {t: any(tr.child_frame_id.startswith(topics.REFERENCE_PREFIX) for tr in m.transforms)
             for t, m in ((round(stamp_to_sec(m.transforms[0].header.stamp), 6), m)
                          for _, _, _, m in read_bag(bag, [topics.TF.name]) if m.transforms)}
    assert not any(shown for t, shown in ghost.items() if t_on < t < t_off) and ghost[max(ghost)]
    report = evaluate_bag(bag)
    timeline = report.skills["timeline"]
    assert [s["skill"] for s in timeline][:3] == ["walk", "strike_prior", "walk"]
    # Nothing to track against while it runs (the one sample at its start is of the state it took over on).
    start, end = timeline[1]["start"], timeline[1]["end"]
    assert not [t for t in report.series["time"] if start + 1e-6 < t < end - 1e-6]
    assert {a["id"]: a["outcome"] for a in report.strike["list"]}["far"] == "timeout"
