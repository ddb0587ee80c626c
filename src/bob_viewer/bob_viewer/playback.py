"""`./bob view BAG --live`: a recorded run in the viewer's page, with a time slider.

The frames are what `./bob view` draws (bob_sim.bags.bag_view.bag_frames: /robot_description,
/tf and /markers, `fps` a simulated second); the run's /bob/events fill the page's event
list up to the time shown. The page has no controls (nothing runs to send them to): a
time slider, play/pause and the speed instead. Works without ROS.
"""
from __future__ import annotations

import bisect
import sys
import threading
import time
from pathlib import Path

from bob_sim.bags.bag import BagError, bag_summary, read_bag
from bob_sim.bags.bag_view import bag_frames

from .config import load_config
from .page import EVENT_NAMES, Page
from .scene import Frame

SPEEDS = ("0.25", "0.5", "1", "2", "4")


def bag_events(bag: Path) -> list[tuple[float, str, str]]:
    """(sim time, type name, goal id and detail) of each /bob/events message; [] if none recorded."""
    if "/bob/events" not in bag_summary(bag).topics:
        return []
    out = []
    for _, _, _, m in read_bag(bag, ["/bob/events"]):
        text = " ".join(x for x in (m.goal_id, m.detail) if x)
        out.append((m.header.stamp.sec + m.header.stamp.nanosec * 1e-9, EVENT_NAMES.get(m.type, str(m.type)), text))
    return sorted(out, key=lambda e: e[0])


class Playback:
    def __init__(self, bag: Path, host: str = "127.0.0.1", port: int = 8080, fps: float = 30.0):
        description, frames = bag_frames(bag, fps)
        self.frames = [Frame(t, poses, markers) for t, poses, markers in frames]
        self.times = [f.t for f in self.frames]
        self.events = bag_events(bag)
        self.page = Page(load_config(), host=host, port=port, controls=None, title=f"Bob: {bag.name}")
        self.page.set_robot(description)
        gui = self.page.server.gui
        start, end = self.times[0], self.times[-1]
        with gui.add_folder("Playback", order=-1):
            self.slider = gui.add_slider("time", min=start, max=max(end, start + 1e-3), step=1.0 / fps,
                                         initial_value=start)
            self.playing = gui.add_checkbox("play", True)
            self.speed = gui.add_dropdown("speed", SPEEDS, initial_value="1")
        self._shown_events = 0
        self._index = -1
        self.slider.on_update(lambda _: self.seek(self.slider.value))
        self._stop = threading.Event()
        self.seek(start)

    def seek(self, t: float) -> None:
        """Show the frame at or before sim time t, and the events up to it."""
        i = max(bisect.bisect_right(self.times, t + 1e-9) - 1, 0)
        if i == self._index:
            return
        self._index = i
        frame = self.frames[i]
        upto = bisect.bisect_right([e[0] for e in self.events], frame.t + 1e-9)
        if upto < self._shown_events:       # back in time: the list again from the start
            self.page.clear_events()
            self._shown_events = 0
        for t_e, kind, text in self.events[self._shown_events:upto]:
            self.page.add_event(t_e, kind, text)
        self._shown_events = upto
        self.page.show(frame)

    def run(self) -> None:
        """Play until stopped (Ctrl-C): the slider moves with the frames, looping at the end."""
        last = time.monotonic()
        while not self._stop.is_set():
            time.sleep(1.0 / 60)
            now = time.monotonic()
            if self.playing.value:
                t = self.slider.value + (now - last) * float(self.speed.value)
                if t > self.times[-1]:
                    t = self.times[0]
                self.slider.value = t       # its on_update shows the frame
            last = now

    def close(self) -> None:
        self._stop.set()
        self.page.close()


def serve(bag: Path, host: str, port: int, fps: float) -> int:
    try:
        playback = Playback(bag, host, port, fps)
    except (BagError, ValueError, OSError) as exc:
        print(f"bob view --live: {exc}", file=sys.stderr)
        return 1
    print(f"bob view --live: {bag} in the browser at {playback.page.url} "
          f"({playback.times[-1] - playback.times[0]:.1f} s, {len(playback.frames)} frames); Ctrl-C ends it", flush=True)
    try:
        playback.run()
    except KeyboardInterrupt:
        pass
    finally:
        playback.close()
    return 0
