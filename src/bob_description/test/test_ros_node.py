"""The executor Bob's nodes spin in."""
import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor

from bob_description.ros.node import make_executor


@pytest.fixture
def context():
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    yield ctx
    rclpy.try_shutdown(context=ctx)


def test_the_events_executor_is_the_default_where_rclpy_has_it(monkeypatch, context):
    monkeypatch.delenv("BOB_EXECUTOR", raising=False)
    pytest.importorskip("rclpy.experimental")
    ex = make_executor(context=context)
    try:
        assert type(ex).__name__ == "EventsExecutor" and ex.context is context
    finally:
        ex.shutdown()


def test_single_can_be_chosen_and_a_typo_is_refused(monkeypatch, context):
    monkeypatch.setenv("BOB_EXECUTOR", "single")
    assert isinstance(make_executor(context=context), SingleThreadedExecutor)
    monkeypatch.setenv("BOB_EXECUTOR", "event")
    with pytest.raises(ValueError, match="BOB_EXECUTOR='event'"):
        make_executor(context=context)


def test_events_asked_for_where_rclpy_has_none_is_an_error_not_a_quiet_fallback(monkeypatch, context):
    import sys
    monkeypatch.setitem(sys.modules, "rclpy.experimental", None)      # an rclpy before Kilted
    monkeypatch.setenv("BOB_EXECUTOR", "events")
    with pytest.raises(ValueError, match="no EventsExecutor"):
        make_executor(context=context)
    monkeypatch.delenv("BOB_EXECUTOR")
    assert isinstance(make_executor(context=context), SingleThreadedExecutor)
