"""Lock-step runs of the strike app repeat exactly. The shipped `strike` set (the trained
walk, kick and punch in full physics) runs twice on a script with selections by name and
one-hot, goals on the reference and one for now (Bob falls once and is put back on his
feet on the way: a respawn and the switch it brings share a stamp);
the two bags hold the same run, message for message on every topic (bob_sim.bags.bag_diff).
Each pair of messages whose order topics do not keep (a skill change's reference and the
command after it, a goal and the script's StepDone, a selection and the state it was
sent on, a goal and the first state the simulator watches it in) once made such runs
part, under some timings only: a pass here is a sample, and
tests/test_sim_node_loop.py and the EarlyInputs test in bob_policy pin each fix."""
import yaml
from bob_interfaces.msg import TaskEvent

from bob_sim.apps.runner import run_app
from bob_sim.bags.bag import read_bag
from bob_sim.bags.bag_diff import compare

SCRIPT = {"actions": [
    {"at": 1.0, "select": "spinkick"},
    {"at": 1.5, "strike": {"id": "kick1", "limb": "right_foot", "frame": "reference", "skill": "spinkick",
                           "lead": 0.3, "timeout": 3.0}},
    {"at": 5.0, "select": {"one_hot": [0, 0, 1]}},
    {"at": 5.0, "strike": {"id": "punch1", "limb": "right_hand", "frame": "reference", "skill": "punch",
                           "lead": 0.2, "timeout": 3.0}},
    {"at": 8.0, "strike": {"id": "kick2", "limb": "right_foot", "frame": "bob", "position": [1.0, 0.5, 1.35],
                           "timeout": 2.0}}]}


def test_two_lockstep_runs_of_the_strike_app_record_the_same_run(tmp_path):
    script = tmp_path / "script.yaml"
    script.write_text(yaml.safe_dump(SCRIPT))
    bags = []
    for run in ("first", "second"):
        bag = tmp_path / run / "bag"
        assert run_app("strike", {"duration": "10.0", "record": str(bag), "policy_set": "strike",
                                  "script": str(script)}) == 0
        bags.append(bag)
    diff = compare(*bags)
    assert all(d is None for d in diff.values()), {t: d for t, d in diff.items() if d is not None}
    # A run worth comparing: Bob switched skills and went for the targets.
    events = [m for _, _, _, m in read_bag(bags[0], ["/bob/events"])]
    assert sum(e.type == TaskEvent.SKILL_CHANGED for e in events) >= 4
    assert {e.goal_id for e in events if e.type == TaskEvent.GOAL_SET} >= {"kick1", "punch1", "kick2"}
