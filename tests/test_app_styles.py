"""The styles app headless in lock-step (`./bob demo --app styles`, short): one
multi-skill policy, skills selected by a script by one-hot, index and name, bad
selections among them; the bag recorded, evaluated (style timeline, per-skill error,
falls, switches) and drawn. Each change's /bob/reference is the training env's own
change (bob_sim.envs.multi_clip.MultiClipReference.after_step) from the state Bob was
in, and the ghost in /tf shows that reference. A policy of another skill set is refused
at start-up, with the reason.

The policy is warm-started from the shipped walk specialist with no training, so the
test does not depend on which multi-skill policy is shipped."""
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from bob_description.model import load_bob
from bob_description.ros.tf import stamp_to_sec
from bob_policy.checkpoints.library import policies_dir
from bob_sim.apps import demo
from bob_sim.apps.runner import run_app
from bob_sim.bags.bag import read_bag
from bob_sim.bags.bag_view import _compose, _tf_matrix
from bob_sim.envs.multi_clip import MultiClipReference, SelectorConfig
from bob_sim.envs.rotations import heading
from bob_sim.nodes import topics
from bob_sim.nodes.ros_convert import body_rows

ROOT = Path(__file__).resolve().parents[1]
DT = 1.0 / 30.0
SKILLS = ["walk", "zombie_walk", "stealthy_walk"]
BAD = [({"one_hot": [1, 0]}, "one_hot has 2 entries"), ({"one_hot": [1, 1, 0]}, "not one-hot"),
       ({"one_hot": [math.nan, 1, 0]}, "NaN"), ({"name": "moonwalk"}, "unknown skill 'moonwalk'"),
       ({"index": 3}, "out of range")]
SCRIPT = {"actions": [{"at": 1.0, "select": {"one_hot": [0, 0, 1]}},      # stealthy_walk
                      {"at": 1.6, "select": {"index": 0}}]                  # walk
          + [{"at": 2.0 + 0.2 * i, "select": sel} for i, (sel, _) in enumerate(BAD)]
          + [{"at": 3.2, "select": "zombie_walk"}, {"at": 3.8, "select": "walk"}]}
DURATION = 5.0


@pytest.fixture(scope="module")
def styles_policy(tmp_path_factory):
    from bob_policy.training.train import main as train
    out = tmp_path_factory.mktemp("styles_policy")
    assert train([str(ROOT / "src/bob_policy/config/train/walk_styles.yaml"), "--init", str(policies_dir() / "walk"),
                  "--max-samples", "0", "--num-envs", "1", "--out", str(out)]) in (0, None)
    return out / "latest"


@pytest.fixture(scope="module")
def demo_run(styles_policy, tmp_path_factory):
    root = tmp_path_factory.mktemp("styles_demo")
    script = root / "script.yaml"
    script.write_text(yaml.safe_dump(SCRIPT))
    out = root / "run"
    assert demo.main(["--app", "styles", "--policy", str(styles_policy), "--script", str(script),
                      "--duration", str(DURATION), "--out", str(out), "--fps", "10"]) == 0
    return out


def choosing(offset: int, skills: int = 3) -> np.random.Generator:
    """A generator whose first draw in MultiClipReference.after_step (the skill after the
    change: the one before plus 1..n-1) is `offset`: training's change, to a skill chosen here."""
    seed = next(s for s in range(100) if np.random.default_rng(s).integers(1, skills, 1)[0] == offset)
    return np.random.default_rng(seed)


def _bob(msg) -> dict:
    p, q, v = msg.root_pose.position, msg.root_pose.orientation, msg.root_twist.linear
    return {"root_pos": np.array([[p.x, p.y, p.z]]), "root_quat": np.array([[q.w, q.x, q.y, q.z]]),
            "root_lin_vel": np.array([[v.x, v.y, v.z]]),
            "body_pos": body_rows(msg.body_positions, 3)[None]}


def test_the_demo_writes_its_bag_report_timeline_and_video(demo_run):
    for rel in ("bag/metadata.yaml", "report.json", "timeline.png", "tracking_error.png", "view/run.mp4"):
        assert (demo_run / rel).stat().st_size > 0, rel
    assert (demo_run / "timeline.png").stat().st_size > 10_000


def test_each_change_is_trainings_change_and_the_ghost_shows_it(demo_run):
    bag = demo_run / "bag"
    states, refs, tfs = {}, [], {}
    for topic, _, _, msg in read_bag(bag, [topics.STATE.name, topics.REFERENCE.name, topics.TF.name]):
        if topic == topics.STATE.name:
            states[round(stamp_to_sec(msg.header.stamp), 6)] = msg      # a re-sent state is the same state
        elif topic == topics.REFERENCE.name:
            refs.append(msg)
        elif msg.transforms:
            tfs[round(stamp_to_sec(msg.transforms[0].header.stamp), 6)] = msg
    # The selections in order (a recovery after a fall would restart the walk in between).
    order = [r.skill for i, r in enumerate(refs) if i == 0 or r.skill != refs[i - 1].skill]
    assert order[:2] == ["walk", "stealthy_walk"]
    assert "zombie_walk" in order and order[-1] == "walk"
    model, layout, _ = load_bob()
    mc = MultiClipReference(SelectorConfig(skill_set="walk_styles"), model, layout, DT, 1)
    changes = 0
    for before, ref in zip(refs, refs[1:]):
        if ref.respawn or ref.skill == before.skill:
            continue
        changes += 1
        t = round(stamp_to_sec(ref.header.stamp), 6)
        assert ref.clip == mc.skill_set.clips[SKILLS.index(ref.skill)]
        # Training's change, from the state the policy node answered with it.
        bob = _bob(states[t])
        mc.skill[0], mc.frame[0], mc.hold[0] = SKILLS.index(before.skill), 0, 1
        mc.after_step(choosing((SKILLS.index(ref.skill) - SKILLS.index(before.skill)) % 3), bob)
        assert mc.skill[0] == SKILLS.index(ref.skill)
        assert ref.clip_time == pytest.approx(mc.frame[0] * DT, abs=1e-9)
        assert math.cos(ref.yaw - mc.turn[0]) == pytest.approx(1.0, abs=1e-12)
        np.testing.assert_allclose([ref.offset.x, ref.offset.y], mc.shift[0, :2], atol=1e-6)
        # The ghost one step on: training's reference one frame on, placed on Bob.
        after = tfs.get(round(t + DT, 6))
        if after is None:
            continue                    # the run's last step
        poses = _compose({tr.child_frame_id: (tr.header.frame_id, _tf_matrix(tr)) for tr in after.transforms})
        ghost = poses[topics.REFERENCE_PREFIX + "pelvis"]
        mc.frame[0] += 1
        placed = mc.state()
        np.testing.assert_allclose(ghost[:3, 3], placed["root_pos"][0], atol=2e-3)
        ghost_heading = math.atan2(ghost[1, 0], ghost[0, 0])
        assert math.cos(ghost_heading - heading(placed["root_quat"][0])) == pytest.approx(1.0, abs=1e-4)
    assert changes >= 3


def test_bad_selections_are_refused_with_their_reasons_and_the_skill_kept(demo_run):
    import json
    report = json.loads((demo_run / "report.json").read_text())
    for _, reason in BAD:
        assert any(reason in r for r in report["rejected"]), reason
    assert len(report["rejected"]) == len(BAD)
    # No change while the bad selections came (2.0-2.8 s): the walk selected at 1.6 s ran on.
    changed = [s["start"] for s in report["skills"]["timeline"]]
    assert not any(1.9 < t < 3.1 for t in changed)


def test_the_evaluation_reports_the_style_timeline_errors_falls_and_switches(demo_run):
    import json
    report = json.loads((demo_run / "report.json").read_text())
    styles = report["styles"]
    assert styles["controller"].startswith("policy:")
    assert set(styles["per_skill"]) == set(SKILLS)
    changes = [m for m in styles["selections"] if m["previous"] is not None]
    assert styles["switches"]["changes"] == len(changes) >= 2
    assert ("walk", "stealthy_walk") in {(m["previous"], m["skill"]) for m in changes}
    assert styles["switches"]["falls_within_window"] == sum(m["fell"] and m["fell_after_s"] <= 2.0 for m in changes)
    # The walk (the warm-started specialist's own skill) tracks its clip from 1 s after its start.
    assert styles["per_skill"]["walk"]["tracking_error_cm"]["root_relative"] < 5.0
    assert report["falls"] == len(report["falls_at"])


def test_a_policy_of_another_skill_set_is_refused_at_start_up(styles_policy, tmp_path, start_node):
    swapped = tmp_path / "swapped.yaml"
    clips = ["deepmimic/zombie_walk", "deepmimic/walk", "deepmimic/stealthy_walk"]
    swapped.write_text(yaml.safe_dump({"name": "swapped", "skills": [
        {"name": s, "clip": c} for s, c in zip(["zombie_walk", "walk", "stealthy_walk"], clips)]}))
    with pytest.raises(ValueError, match="does not match the app's 'swapped'"):
        run_app("styles", {"policy": str(styles_policy), "skill_set": str(swapped), "duration": "1"})
    with pytest.raises(ValueError, match="not a multi-skill policy"):
        run_app("styles", {"policy": "walk", "duration": "1"})
    # The policy node started on its own (as another launcher might) refuses it too.
    node = start_node("bob_policy", "policy_node", "bob_policy", controller="styles", policy=str(styles_policy),
                      skill_set=str(swapped))
    assert node.proc.wait(60) == 2
    assert "does not match the app's 'swapped'" in node.output()


def test_the_demo_says_so_when_no_multi_skill_policy_is_shipped(monkeypatch, tmp_path, capsys):
    monkeypatch.setattr(demo, "STYLES_POLICY", "no_such_styles_policy")
    assert demo.main(["--app", "styles", "--out", str(tmp_path / "run")]) == 2
    assert "no multi-skill policy 'no_such_styles_policy' is shipped yet" in capsys.readouterr().err
    assert not (tmp_path / "run").exists()
