"""How a Bob node stops on a signal: between callbacks, never inside one.

rclpy's own handlers shut the ROS context down from a thread of their own as the
signal comes: a timer callback running at that moment then publishes into a
dead context (`RCLError: ... publisher's context is invalid`, once in 7 SIGINTs
to the simulator). `StopRequest` replaces them for SIGINT, SIGTERM (`kill PID`,
what a process manager sends) and SIGHUP (a closed terminal): Python runs the
handler in the main thread, which only notes the signal; the node's spin loop
(`run_node`'s `until`) ends after the callback in hand, and the node shuts down
as after Ctrl-C (its last messages go out, the recorder closes its bag). A second
signal while it does raises KeyboardInterrupt, stop now (`repeat_raises`; the
recorder, whose callbacks write the bag, counts it instead and closes at once).
"""
from __future__ import annotations

import signal
import time
from typing import Optional

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


class StopRequest:
    def __init__(self, repeat_raises: bool = True):
        self.signal: Optional[str] = None       # the name of the signal that asked, once one did
        self.at: Optional[float] = None         # when (time.monotonic())
        self.count = 0                          # signals so far
        self.repeat_raises = repeat_raises

    def install(self) -> "StopRequest":
        """Take over the stop signals; call after rclpy.init, which installs its own."""
        for s in STOP_SIGNALS:
            signal.signal(s, self._on_signal)
        return self

    def _on_signal(self, signum, _frame) -> None:
        self.count += 1
        if self.signal is not None:
            if self.repeat_raises:
                raise KeyboardInterrupt
            return
        self.signal, self.at = signal.Signals(signum).name, time.monotonic()

    @property
    def requested(self) -> bool:
        return self.signal is not None
