"""Issue 19's measures: `./bob eval-strike` (a walk-and-strike prior on a fixed target set)
and `./bob bench priors` on walk-and-strike runs. The rules are tested in constructed
states (a punch's fast right hand in front of a target, a target on the torso, Bob lying
on the floor, Bob standing still) with the targets held; the commands on a tiny strike
run the trainer writes here (AMP, 2 iterations of 32 samples), whose weights are all but
random: those tests are about the measuring, not about striking."""
import json
from pathlib import Path

import numpy as np
import pytest

from bob_policy.evaluation.bench_priors import main as bench_main
from bob_policy.evaluation.strike_eval import (OUTCOMES, Outcomes, StrikeEvalError, TargetSet, check_strike_prior,
                                               main as eval_main, play)
from bob_policy.training.train import main as train
from bob_sim.envs.imitation import ImitationConfig, ImitationEnv
from test_strike_prior import CONFIGS, TINY      # the tiny-run settings of the adversarial priors' tests

POLICIES = Path(__file__).resolve().parents[1] / "policies"
PUNCH = 4                       # skill set strike: walk, walk_turn_left, walk_turn_right, stand, punch


class _Track:
    def __init__(self, num_frames, loop):
        self.num_frames, self.loop = num_frames, loop


def test_the_target_set_is_drawn_from_its_seed_alone_within_its_ranges():
    tracks = [_Track(40, True), _Track(30, False)]
    a, b = TargetSet(targets=300, seed=3).draw(tracks), TargetSet(targets=300, seed=3).draw(tracks)
    assert all(np.array_equal(a[k], b[k]) for k in a)
    other = TargetSet(targets=300, seed=4).draw(tracks)
    assert all(not np.array_equal(a[k], other[k]) for k in ("distance", "bearing", "height", "frame"))
    assert (a["distance"] >= 1).all() and (a["distance"] <= 15).all() and np.ptp(a["distance"]) > 12
    assert (a["height"] >= 1.2).all() and (a["height"] <= 1.4).all() and np.ptp(a["height"]) > 0.15
    assert (a["bearing"] >= -np.pi).all() and (a["bearing"] < np.pi).all() and np.ptp(a["bearing"]) > 6
    assert (a["frame"][a["skill"] == 1] < 29).all() and set(a["skill"].tolist()) == {0, 1}
    far = TargetSet.named("far", 100, seed=3).draw(tracks)
    assert (far["distance"] >= 25).all() and (far["distance"] <= 30).all()
    assert (far["height"] >= 1.2).all() and (far["height"] <= 1.4).all()
    # The same distances, bearings and heights as ./bob eval-approach's for the seed.
    from bob_policy.evaluation.approach_eval import draw_targets
    theirs = draw_targets(300, (1.0, 15.0), seed=3)
    assert all(np.array_equal(a[k], theirs[k]) for k in ("distance", "bearing", "height"))
    with pytest.raises(ValueError, match="target set 'middle'"):
        TargetSet.named("middle")
    with pytest.raises(ValueError, match="targets >= 1"):
        TargetSet(targets=0)


def _env(num_envs, **settings):
    cfg = ImitationConfig.from_dict({
        "dataset_starts": "strike", "action_mode": "absolute", "action_scale": 1.0, "reward": {"weights": {}},
        "num_envs": num_envs, "seed": 0, "episode_start_s": 1e6, "episode_end_s": 1e6,
        "tasks": [{"kind": "walk_strike", **settings}]})
    env = ImitationEnv(cfg, nthread=1)
    return env, env.tasks[0]


def _put(env, i, state=None, lying=False):
    """World i in `state` (a start state's row) or the stand keyframe at rest (on his
    back on the floor where `lying`)."""
    m, lay = env.world.model, env.layout
    a, v = lay.root_qpos, lay.root_qvel
    qpos, qvel = m.key("stand").qpos.copy(), np.zeros(m.nv)
    if state is not None:
        qpos[a:a + 3], qpos[a + 3:a + 7], qpos[lay.qpos_idx] = state["root_pos"], state["root_quat"], state["joint_pos"]
        qvel[v:v + 3], qvel[v + 3:v + 6] = state["root_lin_vel"], state["root_ang_vel"]
        qvel[lay.qvel_idx] = state["joint_vel"]
    if lying:
        qpos[a + 2] = 0.05
        qpos[a + 3:a + 7] = [np.cos(np.pi / 4), 0.0, np.sin(np.pi / 4), 0.0]
    env.world.set_pose(i, qpos, qvel)


def _sensed(env, name, what="body_pos"):
    b = env.layout.body_names.index(name)
    return env.world.sensors[:, getattr(env.world.sensor_layout, what)[b]]


def test_held_targets_end_as_hit_failed_fall_and_timeout_and_are_not_replaced():
    """Five worlds: 0 a punch's fast right hand 12 cm before its target (hit), 1 its target
    on the torso (failed), 2 standing still 3 m from it (timeout), 3 lying on the floor
    (fall); 4 the same as 2 but its target not held, replaced at its time limit as in
    training. A hit's target would be replaced after 0.1 s (respawn_s) were it not held."""
    env, part = _env(5, respawn_s=[0.1, 0.1], time_limit_speed=10.0, time_limit_s=0.5)
    try:
        env.reset()
        track = env.reference.tracks[PUNCH]
        hand_i = env.layout.body_names.index("right_hand")
        k = int(np.argmax(np.linalg.norm(np.diff(track.body_pos[:, hand_i], axis=0), axis=1)))
        punch = {key: v[0] for key, v in env.reference.start_state({"frame": np.array([k]),
                                                                   "skill": np.array([PUNCH])}).items()}
        for i in (0, 1):
            _put(env, i, punch)
        for i in (2, 4):
            _put(env, i)
        _put(env, 3, lying=True)
        hand, v = _sensed(env, "right_hand"), _sensed(env, "right_hand", "body_linvel")
        pelvis = env.world.qpos[:, env.layout.root_qpos:env.layout.root_qpos + 3].copy()
        target = pelvis + [3.0, 0.0, 0.0]
        target[:, 2] = 1.3
        target[0] = hand[0] + 0.12 * v[0] / np.linalg.norm(v[0])
        target[1] = _sensed(env, "torso")[1]
        limit = part.hold_targets(env, np.arange(4), target[:4])
        part.target[4] = target[4]
        part.left[4] = part.left[2]
        d = np.linalg.norm(target[:4, :2] - pelvis[:4, :2], axis=1)
        np.testing.assert_allclose(limit, np.maximum(1, np.round((d / 10.0 + 0.5) * 30)) / 30, atol=1e-9)
        outcomes = Outcomes(np.append(limit, limit[2]), after_s=0.5)     # world 4: judged as world 2
        hold = lambda obs: env.world.qpos[:, env.layout.qpos_idx].copy()     # noqa: E731
        steps = play(env, hold, outcomes, target)
        assert outcomes.outcome.tolist() == ["hit", "failed", "timeout", "fall", "timeout"]
        dt = env.world.control_dt
        np.testing.assert_allclose(outcomes.t_end[:4], [dt, dt, limit[2], dt], atol=1e-9)
        assert steps * dt >= max(dt + 0.5, limit[2]) - 1e-9          # on 0.5 s after the hit
        np.testing.assert_array_equal(part.target[:4], target[:4])    # held: the same targets all along
        assert part.hit[0] and not part.hit[1:4].any()
        assert np.linalg.norm(part.target[4] - target[4]) > 1e-6      # not held: replaced as in training
        assert outcomes.closest[2] == pytest.approx(3.0, abs=0.05)
    finally:
        env.close()


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("strike") / "strike_amp_s1"
    assert train([str(CONFIGS / "strike_amp.yaml"), "--out", str(out), *TINY]) == 0
    return out


def test_eval_strike_writes_the_json_with_its_fields_and_the_picture(run, tmp_path):
    out = tmp_path / "close"
    assert eval_main([str(run / "latest"), "--targets", "3", "--worlds", "3", "--threads", "1", "-o", str(out)]) == 0
    result = json.loads((out / "strike_eval.json").read_text())
    assert (result["kind"], result["dataset"], result["name"]) == ("amp", "strike", "strike_amp")
    assert result["set"]["name"] == "close" and result["set"]["distance"] == [1.0, 15.0]
    assert result["set"]["radius_m"] == 0.2 and result["set"]["time_limit"] == "d / 0.7 m/s + 5 s"
    s = result["summary"]
    assert s["targets"] == 3 and sum(s[k]["count"] for k in ("hit", "fall")) + s["failed"] + s["timeout"] + \
        s["nan"] == 3
    for key in ("hit", "fall"):
        assert set(s[key]) == {"count", "rate", "wilson95"} and len(s[key]["wilson95"]) == 2
    assert set(s["time_to_hit_s"]) == {"median", "p90"} and "fell_after_hit" in s
    assert sum(b["targets"] for b in s["by_distance"].values()) == 3
    drawn = TargetSet("close", 3, seed=0).draw([_Track(1, True)] * 5)
    for row, dist, h in zip(result["targets"], drawn["distance"], drawn["height"]):
        assert row["outcome"] in OUTCOMES and 0 < row["time_s"] <= row["time_limit_s"]
        assert row["distance_m"] == pytest.approx(dist, abs=1e-3) and row["height_m"] == pytest.approx(h, abs=1e-3)
        assert row["time_limit_s"] == pytest.approx(round((dist / 0.7 + 5.0) * 30) / 30, abs=2e-3)
        yaw = np.radians(row["start_heading_deg"] + row["bearing_deg"])
        np.testing.assert_allclose(row["target_xyz"], [*(np.array(row["start_xy"]) + dist * np.array(
            [np.cos(yaw), np.sin(yaw)])), h], atol=3e-3)
    # The untrained policy falls from its starts: a fall ends the target as a fall.
    falls = [r for r in result["targets"] if r["outcome"] == "fall"]
    assert falls and s["fall"]["count"] == len(falls) and s["hit"]["count"] == 0
    assert (out / "strike_eval.png").stat().st_size > 10_000
    # Deterministic: the same again, the far set elsewhere.
    again = tmp_path / "again"
    assert eval_main([str(run / "latest"), "--targets", "3", "--worlds", "2", "--threads", "1", "-o", str(again)]) == 0
    assert json.loads((again / "strike_eval.json").read_text())["targets"] == result["targets"]


def test_a_folder_that_is_not_a_walk_strike_prior_is_refused_with_the_reason(tmp_path, capsys):
    with pytest.raises(StrikeEvalError, match=r"not a walk-and-strike prior .*tasks \['navigate'\].*eval-navigate"):
        check_strike_prior(POLICIES / "navigate_amp")
    assert eval_main([str(POLICIES / "walk"), "--targets", "1"]) == 2
    err = capsys.readouterr().err
    assert "not a walk-and-strike prior" in err and "strike_amp.yaml" in err
    assert eval_main([str(tmp_path)]) == 2
    assert "not a checkpoint folder" in capsys.readouterr().err


def test_bench_priors_takes_walk_strike_runs_and_refuses_a_mix(run, tmp_path, capsys):
    out = tmp_path / "bench_priors.json"
    args = [str(run), "--curve-goals", "2", "--final-goals", "2", "--worlds", "2", "--threads", "1",
            "--out", str(out)]
    assert bench_main(args) == 0
    result = json.loads(out.read_text())
    assert result["task"] == "walk_strike" and set(result["table"]) == {"amp"} and result["missing"] == ["app"]
    r, = result["runs"]
    assert r["task"] == "walk_strike" and [p["samples"] for p in r["curve"]] == [64]
    assert set(r["final"]) == {"close", "far"} and r["final"]["far"]["targets"] == 2
    assert result["table"]["amp"]["original"] is None and result["sets"]["far"]["distance"] == [25.0, 30.0]
    cached = json.loads((run / "latest" / "eval_strike_far_2_seed0.json").read_text())["result"]
    assert all(25 <= t["distance_m"] <= 30 for t in cached["targets"])
    assert r["final"]["far"]["success"] == cached["summary"]["hit"]["rate"]
    md = out.with_suffix(".md").read_text()
    assert "AMP (ours)" in md and "(original)" not in md and "hit rate, close targets (1-15 m, 2)" in md
    assert "evaluations: 2 computed, 1 cached" in capsys.readouterr().out      # the curve's set is the close one
    (tmp_path / "navigate_run").mkdir()
    (tmp_path / "navigate_run" / "latest").symlink_to(POLICIES / "navigate_amp")
    assert bench_main([str(run), str(tmp_path / "navigate_run"), "--out", str(tmp_path / "mix.json")]) == 2
    assert "runs of several tasks" in capsys.readouterr().err
