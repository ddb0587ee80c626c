"""The recorder node ends a run cleanly on SIGTERM (what process managers send),
not only on Ctrl-C: the bag is closed and holds what it was sent."""
import signal

from bob_interfaces.msg import TaskEvent

from bob_sim.bags.bag import read_bag
from bob_sim.nodes import topics


def test_sigterm_closes_the_bag_with_every_message_in_it(ros, start_node, tmp_path):
    bag = tmp_path / "bag"
    rec = start_node("bob_sim", "recorder_node", "bob_recorder", output=str(bag),
                     topics=[topics.EVENTS.name])
    pub = ros.node.create_publisher(TaskEvent, topics.EVENTS.name, topics.qos(topics.EVENTS))
    assert ros.spin_until(lambda: pub.get_subscription_count() > 0), "the recorder never subscribed"
    for i in range(20):
        pub.publish(TaskEvent(type=TaskEvent.HIT, detail=f"m{i}"))
        ros.executor.spin_once(timeout_sec=0.01)
    ros.spin_until(lambda: False, timeout=1.0)
    rec.proc.send_signal(signal.SIGTERM)
    assert rec.proc.wait(10) == 0, rec.output()
    out = rec.output()
    assert "bag closed: 20 messages" in out and "Traceback" not in out, out
    got = [m.detail for topic, _, _, m in read_bag(bag) if topic == topics.EVENTS.name]
    assert got == [f"m{i}" for i in range(20)]
