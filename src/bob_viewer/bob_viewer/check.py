"""`./bob check-viewer`: the viewer as a user meets it, in a real browser.

Runs the strike app with `viewer:=true` as `./bob launch` does and opens its page in
headless Chromium (Debian's chromium; missing, the set-up installs it:
`BOB_BROWSER=1 tools/setup.sh`). Beside the page, a ROS node of its own logs /tf and
/robot_description as they arrive.

Lock-step (`lockstep_check`, also the whole-system test's):
- Bob is drawn: the view frozen (the page's `freeze`), one screenshot with Bob and one
  with him hidden; the pixels that differ must cover where his links' visuals project
  (his /tf at the frozen frame, through the page's camera), and lie around them;
- a click on a skill's button puts a /skill_select of that skill in the bag, and the
  page shows the SKILL_CHANGED that follows;
- bad input typed into the page (an unknown skill, a NaN target) is refused by the
  graph as from any client: REJECTED events, with their reasons, in the page and the bag.
Real time (`realtime_check`, the script only): how soon the page shows Bob after the
app's start, how often it updates, and how many frames (1/30 s) it paints behind the /tf
the app publishes. `--screenshot PATH` keeps the picture of Bob drawn (the docs' one).

Prints a JSON summary (also `--out`) and exits 1 when a check fails.
"""
from __future__ import annotations

import argparse
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
from collections import deque
from pathlib import Path
from typing import Optional

import numpy as np
from selenium.common.exceptions import WebDriverException

from .browser import Browser, PageReader, drawn_mask, project, sample, wait_for_http
from .config import load_config
from .scene import TfTree, place, robot_batches

PAGE_TIMEOUT = 120.0        # s: a loaded 2-core machine renders WebGL in software, slowly
FRAME = 1.0 / 30.0


class CheckFailed(AssertionError):
    pass


def _expect(ok: bool, what: str) -> None:
    if not ok:
        raise CheckFailed(what)


class GraphLog:
    """A node of the checker's own: /tf (raw, with its arrival time) and /robot_description."""

    def __init__(self, keep: int = 10000):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        from std_msgs.msg import String
        from tf2_msgs.msg import TFMessage

        from bob_sim.nodes import topics

        self._rclpy = rclpy
        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node("bob_viewer_check", context=self.context)
        self.tf: deque[tuple[float, bytes]] = deque(maxlen=keep)      # (arrival, epoch s; CDR)
        self.description: Optional[str] = None
        self.node.create_subscription(TFMessage, topics.TF.name, lambda raw: self.tf.append((time.time(), raw)),
                                      topics.qos(topics.TF, depth=100), raw=True)
        self.node.create_subscription(String, topics.ROBOT_DESCRIPTION.name,
                                      lambda m: setattr(self, "description", m.data), topics.qos(topics.ROBOT_DESCRIPTION))
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self._stop = False
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self) -> None:
        while not self._stop and self.context.ok():
            self.executor.spin_once(timeout_sec=0.05)

    @staticmethod
    def _message(raw: bytes):
        from rclpy.serialization import deserialize_message
        from tf2_msgs.msg import TFMessage
        return deserialize_message(raw, TFMessage)

    def arrivals(self) -> dict[float, float]:
        """Sim time of each /tf message kept -> when it arrived (epoch s)."""
        from bob_description.ros.tf import stamp_to_sec
        out = {}
        for wall, raw in list(self.tf):
            msg = self._message(raw)
            if msg.transforms:
                out.setdefault(round(stamp_to_sec(msg.transforms[0].header.stamp), 6), wall)
        return out

    def poses_at(self, t: float) -> dict:
        """World poses of every frame in the /tf message of sim time `t`."""
        from bob_description.ros.tf import stamp_to_sec
        for _, raw in reversed(list(self.tf)):
            msg = self._message(raw)
            if msg.transforms and abs(stamp_to_sec(msg.transforms[0].header.stamp) - t) < 1e-6:
                tree = TfTree()
                tree.update(msg.transforms)
                return tree.poses()
        raise CheckFailed(f"no /tf message of t={t:.3f} s among the {len(self.tf)} kept")

    def close(self) -> None:
        self._stop = True
        self._thread.join(timeout=2)
        self.executor.shutdown()
        self.node.destroy_node()
        self._rclpy.shutdown(context=self.context)


class App:
    """`./bob launch strike ...` as a process of its own, stopped with Ctrl-C's signal."""

    def __init__(self, args: dict[str, str], log: Path):
        self.log = log
        self._out = open(log, "w")
        cmd = [sys.executable, "-m", "bob_sim.apps.runner", "strike", *(f"{k}:={v}" for k, v in args.items())]
        self.started = time.time()
        self.proc = subprocess.Popen(cmd, stdout=self._out, stderr=subprocess.STDOUT,
                                     env=dict(os.environ, PYTHONUNBUFFERED="1"))

    def alive(self) -> bool:
        return self.proc.poll() is None

    def stop(self, timeout: float = 60.0) -> int:
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
            try:
                self.proc.wait(timeout)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        self._out.close()
        return self.proc.returncode

    def output(self) -> str:
        if not self._out.closed:
            self._out.flush()
        return self.log.read_text()


def bob_is_drawn(browser: Browser, graph: GraphLog, config, keep: Optional[Path] = None) -> dict:
    """Freeze the view, screenshot it with and without Bob, and check that what differs
    is where his links project. Returns the figures; raises CheckFailed.

    A loaded machine's page (WebGL drawn in software, a few frames a second) can
    still be drawing updates sent before the freeze landed: a picture that stays the
    same for 0.3 s is not proof the view has settled. So the picture with Bob shown
    again must be the first one; if the view moved in between (the whole floor
    differs), the three pictures are taken again, up to `tries` times."""
    browser.set_checkbox("freeze", True)
    tries = 4
    for attempt in range(tries):
        shown = _still(browser)                         # the last frame sent before the freeze landed
        before = browser.status()
        poses = graph.poses_at(before["t"]) if before["t"] is not None else {}   # now: the app runs on
        browser.set_checkbox("Bob", False)
        browser.set_checkbox("ghost", False)
        hidden = _still(browser, unlike=shown)
        after = browser.status()
        browser.set_checkbox("Bob", True)
        browser.set_checkbox("ghost", True)
        again = _still(browser, unlike=hidden)
        moved = float(drawn_mask(again, shown).mean())
        if moved < 1e-3:
            break
    else:
        raise CheckFailed(f"the frozen view kept moving: {moved:.1%} of the page differed between two pictures "
                          f"of the same frame, {tries} times")
    _expect(before["t"] is not None and before["t"] == after["t"], f"the view moved while frozen: {before} {after}")
    _expect(before["shift"] is not None, f"the status line does not say how the view follows Bob: {before}")
    mask = drawn_mask(shown, hidden)
    if keep is not None:        # the screenshots compared, for a look when it fails
        import imageio.v3 as iio
        for name, image in (("shown", shown), ("hidden", hidden), ("drawn", mask.astype(np.uint8) * 255)):
            iio.imwrite(keep / f"bob_{name}.png", image)
    _expect(graph.description is not None, "no /robot_description reached the checker")
    centres = np.concatenate([positions for positions, _ in place(robot_batches(graph.description), poses)])
    # The page's camera is its initial one (nobody orbited it); the world is shifted under it.
    centres = centres - np.array([*before["shift"], 0.0])
    pixels = project(centres, config.camera_position, config.camera_look_at, config.camera_fov_deg,
                     browser.width, browser.height)
    on_bob = sample(mask, pixels, radius=2)
    rows, cols = np.nonzero(mask)
    finite = pixels[np.isfinite(pixels).all(axis=1)]
    lo, hi = finite.min(axis=0) - 20, finite.max(axis=0) + 20
    inside = ((cols >= lo[0]) & (cols <= hi[0]) & (rows >= lo[1]) & (rows <= hi[1])).mean() if len(rows) else 0.0
    result = {"t": before["t"], "tries": attempt + 1, "visual_centres": len(pixels), "centres_on_drawn_pixels": float(on_bob.mean()),
              "drawn_pixels": int(mask.sum()), "drawn_pixels_around_bob": float(inside),
              "bob_box_px": [float(v) for v in (*lo, *hi)]}
    _expect(result["centres_on_drawn_pixels"] >= 0.8,
            f"Bob is not drawn where his links are: {result['centres_on_drawn_pixels']:.0%} of his visuals' centres "
            f"fall on drawn pixels ({result})")
    _expect(result["drawn_pixels_around_bob"] >= 0.8, f"what was drawn is not around Bob ({result})")
    browser.set_checkbox("freeze", False)
    return result


def _still(browser: Browser, unlike: Optional[np.ndarray] = None, timeout: float = 60.0) -> np.ndarray:
    """A screenshot once the page has stopped changing (two in a row the same), and is
    not `unlike` any more: a loaded machine paints a change late."""
    end = time.monotonic() + timeout
    last = browser.screenshot()
    while time.monotonic() < end:
        time.sleep(0.3)
        shot = browser.screenshot()
        if np.array_equal(shot, last) and (unlike is None or drawn_mask(shot, unlike).any()):
            return shot
        last = shot
    raise CheckFailed(f"the page did not settle within {timeout:g} s")


def lockstep_check(work: Path, port: int, browser: Browser, screenshot: Optional[Path] = None) -> dict:
    """The lock-step part (see the module doc); the bag is `work`/bag. `screenshot`: where
    to put the picture of Bob drawn (the frozen frame the check compares)."""
    from bob_sim.bags.bag import read_bag

    config = load_config()
    bag = work / "bag"
    graph = GraphLog()
    app = App({"mode": "lockstep", "viewer": "true", "viewer_port": str(port), "record": str(bag)}, work / "app.log")
    url = f"http://127.0.0.1:{port}/"
    out: dict = {"step_s": {}}
    clock = [time.monotonic()]

    def step(name: str) -> None:        # how long each part took (a loaded machine is slow)
        now = time.monotonic()
        out["step_s"][name] = round(now - clock[0], 1)
        clock[0] = now

    try:
        try:
            out["viewer_up_s"] = round(wait_for_http(url, PAGE_TIMEOUT, app.alive), 2)
            browser.open(url)
            browser.wait(lambda: browser.status()["t"] is not None, PAGE_TIMEOUT, "Bob (a frame drawn)")
            out["page_shows_bob_s"] = round(time.time() - app.started, 2)
            step("page shows Bob")
            browser.dismiss_notifications()
            browser.wait(lambda: "punch" in browser.driver.page_source, 60, "the policy set's skills")
            out["bob_drawn"] = bob_is_drawn(browser, graph, config, keep=work)
            step("Bob drawn (freeze, two screenshots)")
            if screenshot is not None:
                screenshot.parent.mkdir(parents=True, exist_ok=True)
                shutil.copyfile(work / "bob_shown.png", screenshot)
            # Frozen, the page takes clicks and typing in at once (this machine draws WebGL in
            # software); its events still come.
            browser.set_checkbox("freeze", True)
            browser.click_button("punch")
            browser.wait(lambda: "SKILL_CHANGED punch" in browser.events(), 60, "SKILL_CHANGED punch")
            step("skill clicked")
            browser.type_into("by name", "moonwalk")
            browser.click_button("select by name")
            browser.wait(lambda: "unknown skill 'moonwalk'" in browser.events(), 60, "the unknown skill refused")
            browser.type_into("position", "nan 0 1.2")
            browser.click_button("send goal")
            browser.wait(lambda: "NaN" in browser.events(), 60, "the NaN target refused")
            step("bad input refused")
            browser.set_checkbox("freeze", False)
            out["page_events"] = browser.events().splitlines()[:8]
        finally:
            status = app.stop()
            graph.close()
        _expect(status == 128 + signal.SIGINT, f"the app ended with {status}:\n{app.output()[-3000:]}")
        selects = [m.name for topic, _, _, m in read_bag(bag, ["/skill_select"])]
        goals = [(m.id, m.position.x) for topic, _, _, m in read_bag(bag, ["/task_goal"])]
        rejected = [m.detail for _, _, _, m in read_bag(bag, ["/bob/events"]) if m.type == 5]
        out["bag"] = {"skill_select": selects, "task_goal": [g[0] for g in goals], "rejected": rejected}
        _expect("punch" in selects, f"no /skill_select 'punch' in the bag: {selects}")
        _expect(any("moonwalk" in r for r in rejected) and any("NaN" in r for r in rejected),
                f"the bag lacks the REJECTED events of the page's bad input: {rejected}")
    except (CheckFailed, TimeoutError, WebDriverException) as exc:
        raise CheckFailed(f"{exc}\n--- app log (tail) ---\n{app.output()[-4000:]}") from exc
    return out


def realtime_check(work: Path, port: int, browser: Browser, seconds: float = 8.0) -> dict:
    """The real-time figures: page shows Bob after the start, updates a second, frames behind /tf."""
    graph = GraphLog(keep=int(seconds * 40) + 300)
    app = App({"mode": "realtime", "viewer": "true", "viewer_port": str(port), "duration": "0"}, work / "realtime.log")
    url = f"http://127.0.0.1:{port}/"
    out: dict = {}
    try:
        out["viewer_up_s"] = round(wait_for_http(url, PAGE_TIMEOUT, app.alive), 2)
        browser.open(url)
        browser.wait(lambda: browser.status()["t"] is not None, PAGE_TIMEOUT, "Bob (a frame drawn)")
        out["page_shows_bob_s"] = round(time.time() - app.started, 2)
        browser.dismiss_notifications()
        # Beside the browser, a page that only takes the stream: the viewer's part of the
        # delay, without this machine's software WebGL.
        with PageReader(url) as stream:
            updates, fps = browser.watch_updates(seconds)
        arrivals = graph.arrivals()
    finally:
        app.stop()
        graph.close()
    out["browser"] = _timeliness(updates, arrivals)
    out["browser"]["animation_frames_per_s"] = round(fps, 1)
    start = updates[0][0] if updates else 0.0
    out["stream"] = _timeliness([u for u in stream.updates if u[0] >= start], arrivals)
    return out


def _timeliness(updates: list[tuple[float, float]], arrivals: dict[float, float]) -> dict:
    """Updates a second, sim time per update, and frames (1/30 s) behind the /tf of the
    same sim time as it reached the checker's node."""
    lags = [(wall - arrivals[round(t, 6)]) / FRAME for wall, t in updates if round(t, 6) in arrivals]
    _expect(len(updates) > 2 and lags, f"too few page updates to measure ({len(updates)}; matched {len(lags)})")
    span = updates[-1][0] - updates[0][0]
    return {"updates_per_s": round((len(updates) - 1) / span, 1) if span > 0 else 0.0,
            "sim_s_per_update_p50": round(float(np.median(np.diff([u[1] for u in updates]))), 4),
            "frames_behind_tf": {q: round(float(np.percentile(lags, p)), 2)
                                 for q, p in (("p50", 50), ("p95", 95), ("max", 100))},
            "updates_measured": len(lags)}


def main(argv: Optional[list[str]] = None) -> int:
    parser = argparse.ArgumentParser(prog="bob check-viewer", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--port", type=int, default=8765)
    parser.add_argument("--realtime-seconds", type=float, default=8.0, help="how long to watch the page in real time")
    parser.add_argument("--no-realtime", action="store_true", help="the lock-step part only")
    parser.add_argument("--screenshot", type=Path, default=None, help="write the page's picture here (docs/img/...)")
    parser.add_argument("--out", type=Path, default=Path("results") / "check_viewer.json")
    args = parser.parse_args(argv)
    _ensure_browser()
    results = {"date": time.strftime("%Y-%m-%d %H:%M:%S"), "cpus": os.cpu_count(),
               "load_average_1min_before": os.getloadavg()[0]}
    status = 0
    browser = Browser(1280, 720)
    try:
        with tempfile.TemporaryDirectory(prefix="bob-check-viewer-") as tmp:
            try:
                print("[check-viewer] lock-step: Bob drawn, a skill clicked, bad input refused ...", flush=True)
                results["lockstep"] = lockstep_check(Path(tmp), args.port, browser, args.screenshot)
                if not args.no_realtime:
                    print("[check-viewer] real time: how soon, how often, how far behind /tf ...", flush=True)
                    results["realtime"] = realtime_check(Path(tmp), args.port + 1, browser, args.realtime_seconds)
            except CheckFailed as exc:
                results["failed"] = str(exc)
                status = 1
    finally:
        browser.close()
    results["load_average_1min_after"] = os.getloadavg()[0]
    text = json.dumps(results, indent=2)
    print(text)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(text + "\n")
    print(f"[check-viewer] {'FAILED' if status else 'passed'}; {args.out}")
    return status


def _ensure_browser() -> None:
    """Chromium where it is missing: the set-up's browser step (BOB_BROWSER=1)."""
    from .browser import BrowserMissing, find_chromium
    try:
        find_chromium()
        return
    except BrowserMissing:
        pass
    root = Path(os.environ.get("BOB_ROOT", Path(__file__).resolve().parents[3]))
    print("[check-viewer] no Chromium here: installing it (BOB_BROWSER=1 tools/setup.sh)", flush=True)
    subprocess.run([str(root / "tools" / "setup.sh")], check=True, env=dict(os.environ, BOB_BROWSER="1"))
    find_chromium()


if __name__ == "__main__":
    sys.exit(main())
