"""The strike app headless in lock-step: a script and this test send skill selections
and strike goals (good and bad) while it runs; its bag is recorded and evaluated. And
the policy node resyncs when the simulation node restarts under it.

The policy set here has clip-tracking stand-ins only (its walk names a policy that does
not exist), so the test does not depend on which policies are trained. With the root
carried on the reference, a stand-in hits a target put on its reference's limb path."""
import functools
import math
import threading

import numpy as np
import pytest
import yaml
from bob_interfaces.msg import BobState, ReferenceMotion, SkillSelect, TaskEvent, TaskGoal

from bob_description.model import load_bob
from bob_description.ros.tf import stamp_to_sec
from bob_retarget.clip import load_clip
from bob_retarget.library import resolve_clip
from bob_sim.apps.runner import run_app
from bob_sim.bags.bag import bag_summary, read_bag
from bob_sim.core.placement import Placement
from bob_sim.core.strike_points import next_strike
from bob_sim.envs.reference import ReferenceTrack
from bob_sim.evaluation.evaluate import evaluate_bag, write_report
from bob_sim.nodes import topics

DURATION = 14.0

POLICY_SET = {
    "name": "stand_ins", "initial": "walk",
    "skills": [
        {"name": "walk", "use": ["no_such_walk_policy", "clip_tracking:deepmimic/walk"]},
        {"name": "spinkick", "use": ["clip_tracking:deepmimic/spinkick"], "strike": "right_foot"},
        {"name": "step", "use": ["clip_tracking:deepmimic/walk"], "strike": "left_foot"},
    ]}

WALK_CLIP = "deepmimic/walk"         # the walk stand-in's reference (the test places a target on it)

SCRIPT = {"actions": [
    {"at": 1.0, "select": "spinkick"},
    {"at": 1.0, "strike": {"id": "kick1", "limb": "right_foot", "frame": "reference", "skill": "spinkick",
                           "lead": 0.3, "timeout": 3.0}}]}


class Watch:
    """What the test sees of the running graph, and what it sends into it."""

    def __init__(self, ros):
        self.ros, n = ros, ros.node
        self.states, self.events, self.references = [], [], []
        n.create_subscription(BobState, topics.STATE.name, self.states.append, topics.qos(topics.STATE))
        n.create_subscription(TaskEvent, topics.EVENTS.name, self.events.append, topics.qos(topics.EVENTS))
        n.create_subscription(ReferenceMotion, topics.REFERENCE.name, self.references.append,
                              topics.qos(topics.REFERENCE))
        self.select_pub = n.create_publisher(SkillSelect, topics.SKILL_SELECT.name, topics.qos(topics.SKILL_SELECT))
        self.goal_pub = n.create_publisher(TaskGoal, topics.TASK_GOAL.name, topics.qos(topics.TASK_GOAL))

    def now(self) -> float:
        return stamp_to_sec(self.states[-1].header.stamp) if self.states else 0.0

    def skill(self, since: float = -1.0) -> str:
        """The running skill, from the latest reference (latched: there however late this
        node matched) if it started after `since`."""
        if not self.references or stamp_to_sec(self.references[-1].header.stamp) <= since:
            return ""
        return self.references[-1].skill

    def rejected(self, text: str, source: str = "") -> bool:
        return any(e.type == TaskEvent.REJECTED and text in e.detail and (not source or e.source == source)
                   for e in self.events)

    def select(self, name="", index=-1, one_hot=()):
        self.select_pub.publish(SkillSelect(name=name, index=index, one_hot=list(one_hot)))

    def goal(self, goal_id, limb, position, min_speed=0.0, timeout=0.0):
        g = TaskGoal(id=goal_id, type=TaskGoal.STRIKE, radius=0.2, limb=limb, min_speed=min_speed, timeout=timeout)
        g.position.x, g.position.y, g.position.z = (float(v) for v in position)
        self.goal_pub.publish(g)

    def wait(self, condition, timeout=30.0, what=""):
        assert self.ros.spin_until(condition, timeout), f"timed out waiting for {what}"


@functools.cache
def reference_track(clip: str):
    """A clip's reference track and Bob's layout. Built before the run for the walk: building
    it (about a wall second on a loaded machine) while lock-step ran on cost the live part
    that much simulated time, in a run of fixed length."""
    model, layout = load_bob()[:2]
    return ReferenceTrack.build(load_clip(resolve_clip(clip), layout), model, layout, 1 / 30), layout


@pytest.fixture(scope="module")
def policy_set(tmp_path_factory):
    path = tmp_path_factory.mktemp("strike_app") / "stand_ins.yaml"
    path.write_text(yaml.safe_dump(POLICY_SET))
    return path


@pytest.fixture(scope="module")
def run(policy_set, tmp_path_factory):
    """The app runs on a thread; this test node drives it live and keeps what it saw."""
    from conftest import TestNode
    root = policy_set.parent
    script = root / "script.yaml"
    script.write_text(yaml.safe_dump(SCRIPT))
    bag = root / "bag"
    reference_track(WALK_CLIP)
    ros = TestNode()
    watch = Watch(ros)
    status = {}
    app = threading.Thread(target=lambda: status.update(code=run_app("strike", {
        "duration": str(DURATION), "record": str(bag), "policy_set": str(policy_set), "script": str(script)})))
    app.start()
    try:
        drive(watch)
        app.join(120)
    finally:
        ros.close()
    assert status.get("code") == 0
    return bag, watch


def drive(w: Watch) -> None:
    # The script's kick: switch to spinkick, a target on its reference's kick, a hit, back to walking.
    w.wait(lambda: w.skill(since=1.0) == "walk", what="the scripted kick and the return")
    # Bad input, each refused with its reason while Bob walks on. /skill_select and /task_goal
    # keep only their latest message (latched, depth 1): one at a time.
    for send, reason, source in (
            (lambda: w.select(name="fly"), "unknown skill", "bob_policy"),
            (lambda: w.select(one_hot=[1.0, 1.0, 0.0]), "not one-hot", "bob_policy"),
            (lambda: w.select(name="walk", index=1), "exactly one", "bob_policy"),
            (lambda: w.select(index=7), "out of range", "bob_policy"),
            (lambda: w.goal("nan", "right_foot", (math.nan, 0.0, 1.3)), "NaN", "bob_sim"),
            # The simulator takes this one; no skill of the set strikes with a hand.
            (lambda: w.goal("far_hand", "right_hand", (20.0, 20.0, 1.2)), "strikes with", "bob_policy")):
        send()
        w.wait(lambda: w.rejected(reason, source), what=reason)
    assert w.skill() == "walk"
    # A goal alone selects the skill for its limb: a left-foot target on the walk's foot path,
    # two seconds ahead (the `step` skill runs the same clip, so the path goes on unchanged).
    ref = w.references[-1]
    assert ref.skill == "walk" and ref.clip == WALK_CLIP
    track, layout = reference_track(ref.clip)
    placement = Placement(ref.clip_time, stamp_to_sec(ref.header.stamp), ref.yaw,
                          np.array([ref.offset.x, ref.offset.y, ref.offset.z]))
    _, position = next_strike(track, placement, layout.body_names.index("left_foot"), w.now(), lead=2.0)
    w.goal("step1", "left_foot", position, min_speed=0.5, timeout=5.0)
    w.wait(lambda: any(e.type == TaskEvent.HIT and e.goal_id == "step1" for e in w.events), what="the step hit")
    hit_at = next(stamp_to_sec(e.header.stamp) for e in w.events if e.type == TaskEvent.HIT and e.goal_id == "step1")
    w.wait(lambda: w.skill(since=hit_at - 1e-6) == "walk", what="the return after the step")
    # Selections by one-hot and by index.
    w.select(one_hot=[0.0, 1.0, 0.0])
    w.wait(lambda: w.skill() == "spinkick", what="spinkick by one-hot")
    w.select(index=0)
    w.wait(lambda: w.skill() == "walk", what="walk by index")
    print(f"\nthe live part ended at {w.now():.2f} s of the {DURATION:g} s run")


def test_the_bag_holds_the_run_and_its_skill_references(run):
    bag, watch = run
    counts = {t: n for t, (_type, n) in bag_summary(bag).topics.items()}
    steps = int(DURATION * 30)
    assert counts["/bob/state"] == counts["/bob/command"] == steps + 1      # lock-step: nothing lost
    assert counts["/bob/reference"] == 7
    assert counts["/skill_select"] >= 7 and counts["/task_goal"] >= 3
    # The walk and the `step` skill share a clip: the reference goes on, no jump in its time.
    refs = [m for _, _, _, m in read_bag(bag, ["/bob/reference"])]
    i = next(n for n, r in enumerate(refs) if r.skill == "step")
    walk, step = refs[i - 1], refs[i]
    assert step.clip == walk.clip and (step.yaw, step.offset) == (walk.yaw, walk.offset)
    assert step.clip_time - walk.clip_time == pytest.approx(stamp_to_sec(step.header.stamp)
                                                            - stamp_to_sec(walk.header.stamp))


def test_the_evaluation_shows_the_hits_events_and_skill_timeline(run, tmp_path):
    bag, _ = run
    report = evaluate_bag(bag)
    timeline = [s["skill"] for s in report.skills["timeline"]]
    assert timeline == ["walk", "spinkick", "walk", "step", "walk", "spinkick", "walk"]
    assert report.skills["per_skill"]["walk"]["stand_in"] and report.skills["per_skill"]["walk"]["controller"] \
        == "clip_tracking:deepmimic/walk"
    assert any("walk" in n and "stand-in" in n for n in report.notes)
    strike = report.strike
    outcomes = {a["id"]: a["outcome"] for a in strike["list"]}
    assert outcomes == {"kick1": "hit", "far_hand": "replaced", "step1": "hit"}
    assert strike["hits"] == 2 and strike["hit_rate"] == pytest.approx(2 / 3)
    kick = next(a for a in strike["list"] if a["id"] == "kick1")
    # Stamped 0.3 s before the reference's next kick: hit about 0.3 s after it is set. The
    # script node is in the lock-step (StepDone), so however loaded the machine, its goal
    # lands on its stamp (before it was, one loaded run had it 0.9 s late).
    assert kick["skill"] == "spinkick" and 0 < kick["time_to_hit"] < 0.5 and kick["speed"] >= 1.5
    step = next(a for a in strike["list"] if a["id"] == "step1")
    # Placed 2 s ahead of the test's latest state; the goal is not stamped, so it takes
    # effect when it arrives, and on a loaded machine that is later: up to 2 s less.
    assert step["skill"] == "step" and 0 < step["time_to_hit"] < 3.5 and step["speed"] >= 0.5
    assert report.falls == 0 and report.events["HIT"] == 2
    for reason in ("no_such_walk_policy", "unknown skill 'fly'", "not one-hot", "exactly one", "out of range",
                   "NaN", "strikes with"):
        assert any(reason in r for r in report.rejected), reason
    assert report.tracking_error_cm["root_relative"]["mean"] < 15.0
    paths = write_report(report, tmp_path)
    assert paths["timeline"].stat().st_size > 10_000 and (tmp_path / "report.json").exists()


def test_the_policy_node_resyncs_when_the_simulator_restarts(ros, start_node, policy_set):
    sim_params = dict(mode="lockstep", reference_clip="deepmimic/walk", root_mode="reference", reset_mode="clip",
                      min_subscribers=2, wait_for="bob_policy", lockstep_resend=0.2)
    w = Watch(ros)                      # listening before the nodes say anything
    sim = start_node("bob_sim", "sim_node", "bob_sim", **sim_params)
    policy = start_node("bob_policy", "policy_node", "bob_policy", controller="skills",
                        policy_set=str(policy_set), initial_skill="fly")
    # /bob/reference is latched: it reaches this node once discovery has matched the two,
    # which on a loaded machine can take longer than 30 lock-step steps.
    w.wait(lambda: w.states and w.states[-1].step >= 30 and w.references, what="30 steps and a reference")
    assert "initial skill 'fly' is not available" in policy.output() and w.references[0].skill == "walk"
    w.select(name="spinkick")
    w.wait(lambda: w.skill() == "spinkick", what="spinkick")
    sim.stop()
    ros.spin_until(lambda: False, timeout=0.5)        # take in what the old simulator sent last
    before, references = len(w.states), len(w.references)
    sim = start_node("bob_sim", "sim_node", "bob_sim_2", **sim_params)
    # A new simulator: steps from 0 again, the policy node answers them (lock-step resumes) and
    # starts the episode on its initial skill, with a reference for the new episode.
    # (On a loaded machine a last state of the stopped simulator can still come in first.)

    def new_episode():
        steps = [m.step for m in w.states[before:]]
        return steps[steps.index(0):] if 0 in steps else []
    w.wait(lambda: len(new_episode()) and new_episode()[-1] >= 30, what="lock-step after the restart")
    episode = new_episode()
    assert episode == sorted(episode) and set(range(31)) <= set(episode)     # every step answered in turn
    assert any(r.step == 0 and r.skill == "walk" for r in w.references[references:])
    assert policy.proc.poll() is None
    assert "from step 0" in policy.output()
