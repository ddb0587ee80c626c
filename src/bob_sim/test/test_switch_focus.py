"""Sampling the changes a multi-skill policy falls after more often (envs/switch_focus.py)."""
import numpy as np
import pytest

from bob_sim.envs.imitation import ImitationConfig, ImitationEnv
from bob_sim.envs.switch_focus import SwitchFocus, SwitchFocusConfig

DT = 1 / 30


def test_a_pair_that_falls_is_drawn_more_often_and_one_learned_is_still_drawn():
    focus = SwitchFocus(SwitchFocusConfig(window_s=0.1, decay=1.0, floor=0.2), 3, 6, DT)
    never = np.zeros(6, bool)
    # From skill 0: the change to 1 always falls at once, the change to 2 never does.
    for _ in range(30):
        focus.changed(np.arange(6), np.zeros(6, int), np.array([1, 1, 1, 2, 2, 2]))
        focus.step(np.array([True] * 3 + [False] * 3), never)       # 0 -> 1 fell within the window
        for _ in range(focus.window):
            focus.step(never, never)                                 # 0 -> 2 got through it
    rates = focus.rates()
    assert rates[0, 1] > 0.95 and rates[0, 2] < 0.05
    w = focus.weights(np.array([0]))[0]
    assert w[0] == 0.0 and w[1] > w[2] and w[2] == pytest.approx(0.2 / 1.2)      # the floor keeps 0 -> 2
    draws = focus.choose(np.random.default_rng(0), np.zeros(6000, int))
    assert not np.any(draws == 0)
    assert np.mean(draws == 1) == pytest.approx(1 / 1.2, abs=0.02)
    assert focus.summary()["change_fall_worst"] > 0.95 and 0.2 < focus.summary()["change_fall_rate"] < 0.8
    # Untouched pairs keep their prior (one fall in two): from 1, both are drawn alike.
    assert focus.weights(np.array([1]))[0].tolist() == [0.5, 0.0, 0.5]


def test_a_change_whose_episode_ends_otherwise_is_not_judged():
    focus = SwitchFocus(SwitchFocusConfig(window_s=1.0), 2, 2, DT)
    before = focus.rates().copy()
    focus.changed(np.array([0, 1]), np.array([0, 1]), np.array([1, 0]))
    focus.step(np.zeros(2, bool), np.array([True, True]))             # time up, no fall
    np.testing.assert_array_equal(focus.rates(), before)
    assert np.all(focus.pair == -1)


def test_the_env_draws_its_changes_through_the_focus_when_set():
    cfg = ImitationConfig.from_dict({"num_envs": 8, "episode_start_s": 20.0, "seed": 3,
                                     "selector": {"skill_set": "walk_styles", "hold_s": [0.2, 0.3],
                                                  "focus": {"window_s": 0.5, "floor": 0.01}}})
    env = ImitationEnv(cfg, nthread=1)
    try:
        focus = env.reference.focus
        focus.falls[:] = 0.0
        focus.falls[:, 2] = focus.changes[:, 2]          # every change into stealthy_walk falls
        env.reset()
        into = []
        for _ in range(60):
            before = env.reference.skill.copy()
            _, _, _, info = env.step(np.zeros((8, env.num_actions)))
            ch = info["selection_changed"]
            into += env.reference.skill[ch & (before != 2)].tolist()
        assert len(into) >= 10 and np.mean(np.array(into) == 2) > 0.9
    finally:
        env.close()
    with pytest.raises(ValueError, match="env.selector.focus: window_s 0.0"):
        ImitationConfig.from_dict({"selector": {"skill_set": "walk_styles", "focus": {"window_s": 0.0}}})
