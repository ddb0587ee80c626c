"""The live viewer (bob_viewer) as a user meets it.

- `viewer:=true` starts it with an app: its page is served while the app runs and
  takes Bob's frames (a page connected over viser's websocket, drawing nothing), and it
  ends with the app; without the argument there is no viewer;
- `./bob view BAG --live` plays a bag in the same page, the time slider picking the frame;
- in headless Chromium (the short version of `./bob check-viewer`, lock-step only): Bob
  is drawn where his links project, a click on a skill's button puts that /skill_select
  in the bag, and bad input typed into the page (an unknown skill, a NaN target) comes
  back as the graph's REJECTED events, in the page and in the bag.
"""
import socket
import subprocess
import time

import pytest

from bob_sim.apps.definitions import APPS
from bob_sim.apps.runner import run_app
from bob_viewer.browser import PageReader, wait_for_http


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def run_with_viewer(tmp_path_factory):
    bag = tmp_path_factory.mktemp("viewer") / "bag"
    port = _free_port()
    # Real time: a lock-step run this short could end before the viewer is up.
    with PageReader(f"http://127.0.0.1:{port}/") as page:
        status = run_app("playback", {"duration": "8", "mode": "realtime", "record": str(bag), "viewer": "true",
                                      "viewer_port": str(port)})
        got = page.messages, list(page.updates), page.connected_at
    return status, bag, port, got


def test_viewer_true_serves_the_page_while_the_app_runs_and_ends_with_it(run_with_viewer):
    status, bag, port, (messages, updates, connected) = run_with_viewer
    assert status == 0                              # the viewer, stopped with the app, exited cleanly
    assert connected is not None, "no page could connect to the viewer"
    # Bob's frames came, one after another: a status line with a later sim time in each.
    times = [t for _, t in updates]
    assert len(times) >= 30 and times == sorted(times) and len(set(times)) == len(times), times[:40]
    with pytest.raises(TimeoutError):               # and it is gone with the app
        wait_for_http(f"http://127.0.0.1:{port}/", timeout=1.0)
    names = [n.name for n in APPS["playback"].nodes({"viewer": "true"})]
    assert "bob_viewer" in names and "bob_viewer" not in [n.name for n in APPS["playback"].nodes({})]
    with pytest.raises(ValueError, match="viewer_port"):
        APPS["playback"].nodes({"viewer": "true", "viewer_port": "http"})


def test_a_bag_plays_in_the_page_with_a_time_slider(run_with_viewer):
    from bob_viewer.playback import Playback

    _, bag, _, _ = run_with_viewer
    playback = Playback(bag, port=_free_port())
    try:
        with PageReader(playback.page.url) as page:
            start, end = playback.times[0], playback.times[-1]
            assert playback.slider.min == start and end - start > 7.0
            drawn = playback.page.frames_drawn
            middle = playback.times[len(playback.times) // 2]
            playback.slider.value = middle          # what dragging the slider does
            assert playback.page.frames_drawn == drawn + 1
            assert f"t {middle:.3f} s" in playback.page._status.content
            assert playback._shown_events == sum(t <= middle + 1e-9 for t, _, _ in playback.events)
            end_wait = time.monotonic() + 30
            while page.messages == 0 and time.monotonic() < end_wait:
                time.sleep(0.2)
            assert page.messages > 0
    finally:
        playback.close()


def test_view_live_says_why_a_bag_cannot_be_played(tmp_path):
    out = subprocess.run(["python", "-m", "bob_sim.bags.bag_view", str(tmp_path / "nothing"), "--live"],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 1 and "no bag at" in out.stderr


@pytest.fixture(scope="module")
def browser():
    from bob_viewer.browser import Browser, BrowserMissing, find_chromium
    from bob_viewer.check import _ensure_browser
    try:
        find_chromium()
    except BrowserMissing:
        try:
            _ensure_browser()           # the set-up's browser step: installs Chromium where it can
        except (subprocess.CalledProcessError, BrowserMissing) as exc:
            pytest.skip(f"no Chromium here and it cannot be installed: {exc}")
    b = Browser(1280, 720)
    yield b
    b.close()


@pytest.mark.timeout(900)
def test_in_chromium_bob_is_drawn_a_click_selects_a_skill_and_bad_input_is_refused(browser, tmp_path):
    from bob_viewer.check import lockstep_check

    result = lockstep_check(tmp_path, _free_port(), browser)
    drawn = result["bob_drawn"]
    assert drawn["centres_on_drawn_pixels"] >= 0.8 and drawn["drawn_pixels_around_bob"] >= 0.8
    assert "punch" in result["bag"]["skill_select"]
    assert any("moonwalk" in r for r in result["bag"]["rejected"]) and any("NaN" in r for r in result["bag"]["rejected"])
