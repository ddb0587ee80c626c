"""The walk-and-strike priors' warm start (strike_init.yaml): the strike specialists
distilled into the strike prior's form, with targets made in hindsight: far ahead
while walking, the punch's own target while punching, its expert seeing that target."""
from pathlib import Path

import numpy as np
import pytest
import torch

from bob_policy.checkpoints.checkpoint import read_meta
from bob_policy.training.prior_distill import PriorDistillRun, StrikeTargets
from bob_policy.training.train import TrainConfig, main
from bob_sim.envs.imitation import ImitationEnv
from bob_sim.envs.rotations import heading
from bob_sim.envs.strike import target_observation
from bob_sim.envs.tasks.walk_strike import strike_goal_observation

CONFIGS = Path(__file__).resolve().parents[1] / "config" / "train"
CONFIG = CONFIGS / "strike_init.yaml"
SMALL = ("env.num_envs=16", "run.torch_threads=1", "run.physics_threads=1", "run.seed=3")


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    r = PriorDistillRun(TrainConfig.load(CONFIG, SMALL), tmp_path_factory.mktemp("strike_init") / "run")
    yield r
    r.close()


def _punch(run):
    (c,), skills = list(run.goals.strikes), run.env.reference.skill_set.skills
    assert skills[c] == "punch" and "stand" not in skills       # the stand has no expert: left out
    return c


def test_the_config_distils_into_the_strike_priors_form(run):
    assert isinstance(run.goals, StrikeTargets)
    prior = run.view.env
    assert prior.num_obs == prior.obs_builder.size + 5 and [t.name for t in prior.tasks] == ["walk_strike"]
    punch = _punch(run)
    # The punch expert sees its target after the imitation observation; the walks see none.
    assert run.distiller.task_sizes[punch] == 4 and sum(run.distiller.task_sizes) == 4


def test_a_punch_target_is_drawn_where_its_expert_trained_and_hit_after_the_strike_frame(run):
    env, ref = run.env, run.env.reference
    punch = _punch(run)
    env.reset()
    idx = np.arange(env.num_envs)
    ref.take_up(idx, np.where(idx % 2 == 0, punch, 0), env.bob_state())      # even worlds punch, odd walk
    run.goals.draw(idx)
    targets, hit = run.goals.targets(), run.goals.hit()
    cfg = run.goals.strikes[punch]
    k = run.goals.strike_frame[punch]
    at = ref.placed(np.full(env.num_envs, k))["root_pos"]
    start = ref.placed(np.zeros(env.num_envs, dtype=np.int64))["root_quat"]
    p = idx % 2 == 0
    d = np.linalg.norm(targets[:, :2] - at[:, :2], axis=1)
    assert np.all((d[p] >= cfg.distance[0] - 1e-9) & (d[p] <= cfg.distance[1] + 1e-9)), d[p]
    bearing = np.arctan2(*(targets[:, :2] - at[:, :2])[:, ::-1].T) - heading(start) - cfg.bearing
    assert np.all(np.abs(np.angle(np.exp(1j * bearing[p]))) <= cfg.angle + 1e-9)
    assert np.all((targets[:, 2] >= 1.2) & (targets[:, 2] <= 1.4))
    # The walking worlds' targets lie far ahead (2-15 m), as navigate's goals.
    a = env.layout.root_qpos
    walk_d = np.linalg.norm(targets[~p, :2] - env.world.qpos[~p, a:a + 2], axis=1)
    assert np.all(walk_d >= 2.0 - 1e-6), walk_d
    assert not hit.any() and np.all(ref.frame[p] < k)                       # taken up in the guard
    ref.frame[p] = k + 1
    assert np.array_equal(run.goals.hit(), p)
    # The target stays put while the punch runs (drawn once per selection), and the punch's
    # expert sees it as its training did: in the pelvis heading frame, with the hit flag.
    np.testing.assert_allclose(run.goals.targets()[p], targets[p])
    rows = np.flatnonzero(p)
    q = env.world.qpos[rows]
    np.testing.assert_allclose(run.goals.expert_inputs(punch, rows),
                               target_observation(targets[rows], p[rows], q[:, a:a + 3], q[:, a + 3:a + 7]))


def test_the_student_sees_the_hindsight_target_as_the_strike_prior_does(run):
    env = run.env
    env.reset()
    run.goals.draw(np.arange(env.num_envs))
    s_obs = run.student_obs().numpy()
    a = env.layout.root_qpos
    q = env.world.qpos
    want = strike_goal_observation(run.goals.targets(), run.goals.hit(), q[:, a:a + 3], q[:, a + 3:a + 7])
    np.testing.assert_allclose(s_obs[:, -5:], want, atol=1e-6)


def test_a_punch_is_not_taken_up_again_mid_strike(run):
    """resync_s re-places references on Bob; a one-shot punch taken up again would start
    over in its guard, so punching worlds are left alone."""
    env, ref = run.env, run.env.reference
    punch = _punch(run)
    env.reset()
    idx = np.arange(env.num_envs)
    ref.take_up(idx, np.where(idx % 2 == 0, punch, 0), env.bob_state())
    ref.frame[idx % 2 == 0] += 20
    before = ref.frame.copy()
    run.sync_left[:] = 1
    assert run.resync(np.zeros(env.num_envs, dtype=bool))
    assert np.array_equal(ref.frame[idx % 2 == 0], before[idx % 2 == 0])


def test_a_short_distillation_checkpoints_a_strike_prior_warm_start(tmp_path):
    out = tmp_path / "run"
    assert main([str(CONFIG), "--out", str(out), "--set", "env.num_envs=8", "--set", "run.max_samples=512",
                 "--set", "run.seed=2", "--threads", "1"]) == 0
    meta = read_meta(out / "latest")
    assert meta["kind"] == "prior_distill" and meta["config"]["env"]["tasks"][0]["kind"] == "walk_strike"
    cfg = TrainConfig.load(CONFIGS / "strike_app.yaml", ("env.num_envs=1",))
    env = ImitationEnv(cfg.env, nthread=1)
    try:   # what ./bob train strike_app.yaml --init accepts: its observation, its network
        assert meta["observation"]["size"] == env.num_obs
    finally:
        env.close()
    assert meta["network"]["actor_hidden"] == list(cfg.ppo.actor_hidden)
    with pytest.raises(ValueError, match="no expert .* trained with a strike target"):
        PriorDistillRun(TrainConfig.load(CONFIG, SMALL + ("run.prior_distill.experts={walk: walk, walk_turn_left: "
                                                           "walk_turn_left, walk_turn_right: walk_turn_right, "
                                                           "stand: null, punch: walk}",)), tmp_path / "bad")
