"""The short soak (tests/soak.py; `python tests/soak.py` runs the 10-minute one): the
strike app in lock-step under a scripted flood of 60 selections and 10 goals every
simulated second, bad ones among them. No node's memory grows past a bound after
its warm-up, no step is lost, and the bag replays whole, with a state for every step.

The recorder's queues are cut to QUEUE messages a topic (its `record_queue`): a recorder
outside the lock-step loop, slower than the simulator under this flood (it commits each
selection and goal to disk), falls that far behind within seconds and the bag loses
states, as the 10-minute soak's did with queues of 1000 (12,020 of 18,000). At the
default depth, 40 s is too short to show it: such a recorder ended a 40 s run about
740 states behind."""
from soak import run_soak

SECONDS = 40.0
QUEUE = 50


def test_the_app_holds_up_under_a_flood_of_selections_and_goals(tmp_path):
    result = run_soak(SECONDS, tmp_path, rss_bound_mib=30.0, record_queue=QUEUE)
    assert not result["problems"], result
    assert set(result["memory"]) == {"bob_sim", "bob_recorder", "bob_policy", "bob_script"}
    assert result["steps"] == round(SECONDS * 30) and result["bag"]["read_back"] == result["bag"]["messages"]
    # A state in the bag for every step the simulator took (steps 0..n of each episode),
    # and the recorder, which counts the states that never reached it, missed none.
    bag, taken = result["bag"], result["run"]["steps_taken"]
    assert taken == round(SECONDS * 30) and bag["distinct_states"] == taken + result["episodes"], result
    assert bag["recorder_missed"] == 0, result
    # Each state waits for the goal it names at most 0.5 s; a goal replaced without an end
    # event no longer stalls one (that was 20 such waits in 40 s of this flood).
    assert result["policy_late_answers"] <= 2, result
    # The flood did reach the graph: selections and goals recorded, the bad ones refused.
    assert result["flood"]["selections_recorded"] > 500 and result["flood"]["goals_recorded"] > 100
    assert result["events"].get("REJECTED", 0) > 100 and result["events"].get("SKILL_CHANGED", 0) > 5
